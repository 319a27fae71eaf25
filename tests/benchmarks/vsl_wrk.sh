#!/bin/sh
# The VSL feed's HTTP speed: wrk against `sail-vsl serve` (GET /vsl/current.json) and,
# in the same run, against nginx serving the same snapshot bytes as a static file from
# another loopback port. Prints requests/s, p50/p99 latency and the ratio, and checks the
# targets: at least half of nginx's requests/s, p99 under 10 ms at 64 connections.
#
# Usage: tests/benchmarks/vsl_wrk.sh [BUILD_DIR]     (default: build)
# Environment: DURATION (wrk seconds, default 10), CONNECTIONS (64), THREADS (2),
#              NGINX_WORKERS (auto), GZIP (1: both asked for gzip; default 0).
# Needs wrk, nginx, curl and python3 (Debian packages). Exit 0 when both targets hold,
# 1 when one does not, 2 on a setup problem.
set -eu
build=${1:-build}
duration=${DURATION:-10}
conns=${CONNECTIONS:-64}
threads=${THREADS:-2}
workers=${NGINX_WORKERS:-auto}
vsl=$build/bin/sail-vsl
for tool in wrk nginx curl python3; do
  command -v $tool >/dev/null 2>&1 || { echo "vsl_wrk: $tool is not installed" >&2; exit 2; }
done
[ -x "$vsl" ] || { echo "vsl_wrk: $vsl not built (cmake --build $build --target sail-vsl)" >&2; exit 2; }

work=$(mktemp -d /tmp/sail-vsl-wrk-XXXXXX)
vsl_pid='' nginx_pid=''
cleanup() {
  # Only the processes this script started, by their pid.
  [ -n "$vsl_pid" ] && kill "$vsl_pid" 2>/dev/null && wait "$vsl_pid" 2>/dev/null
  [ -n "$nginx_pid" ] && kill -QUIT "$nginx_pid" 2>/dev/null && wait "$nginx_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT INT TERM

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# 1. The feed, with a few postings so the snapshot is not all defaults.
"$vsl" init --db "$work/vsl.db" 2>/dev/null
for g in 60 61 62 63 64; do "$vsl" post --db "$work/vsl.db" --gantry $g --mph 45 >/dev/null 2>&1; done
"$vsl" serve --db "$work/vsl.db" --listen 127.0.0.1:0 2>"$work/vsl.err" &
vsl_pid=$!
i=0
until grep -q 'serving http://' "$work/vsl.err" 2>/dev/null; do
  i=$((i + 1)); [ $i -gt 200 ] && { cat "$work/vsl.err" >&2; exit 2; }; sleep 0.05
done
vsl_port=$(sed -n 's|.*serving http://127\.0\.0\.1:\([0-9]*\)/.*|\1|p' "$work/vsl.err" | head -n 1)
vsl_url=http://127.0.0.1:$vsl_port/vsl/current.json

# 2. nginx, unprivileged and in the foreground, with its own prefix, serving the bytes.
nginx_port=$(free_port)
mkdir -p "$work/nginx/logs" "$work/nginx/www/vsl" "$work/nginx/tmp"
curl -sf "$vsl_url" -o "$work/nginx/www/vsl/current.json"
# Started as root, nginx's workers drop to an unprivileged user: let it read the bytes.
chmod 755 "$work" "$work/nginx" "$work/nginx/www" "$work/nginx/www/vsl"
chmod 644 "$work/nginx/www/vsl/current.json"
cat > "$work/nginx/nginx.conf" <<CONF
worker_processes $workers;
daemon off;
pid $work/nginx/nginx.pid;
error_log $work/nginx/logs/error.log warn;
events { worker_connections 1024; }
http {
  access_log off;
  sendfile on;
  tcp_nodelay on;
  keepalive_requests 100000;
  gzip_static off;
  client_body_temp_path $work/nginx/tmp/body;
  proxy_temp_path $work/nginx/tmp/proxy;
  fastcgi_temp_path $work/nginx/tmp/fastcgi;
  uwsgi_temp_path $work/nginx/tmp/uwsgi;
  scgi_temp_path $work/nginx/tmp/scgi;
  types { application/json json; }
  server {
    listen 127.0.0.1:$nginx_port;
    root $work/nginx/www;
    location = /vsl/current.json { add_header Cache-Control no-cache; }
  }
}
CONF
nginx -p "$work/nginx" -c "$work/nginx/nginx.conf" -e "$work/nginx/logs/error.log" &
nginx_pid=$!
nginx_url=http://127.0.0.1:$nginx_port/vsl/current.json
i=0
until curl -sf "$nginx_url" -o /dev/null; do
  i=$((i + 1)); [ $i -gt 200 ] && { tail -n 5 "$work/nginx/logs/error.log" >&2; exit 2; }; sleep 0.05
done
bytes=$(wc -c < "$work/nginx/www/vsl/current.json")

header=''
[ "${GZIP:-0}" = 1 ] && header='-H Accept-Encoding:gzip'

# 3. wrk against each, one after the other in the same run (they share the 2 cores).
bench() {
  # shellcheck disable=SC2086
  wrk -t"$threads" -c"$conns" -d"${duration}s" --latency $header "$1" > "$2"
}
bench "$vsl_url" "$work/wrk.vsl"
bench "$nginx_url" "$work/wrk.nginx"

# wrk prints "Requests/sec: N" and, with --latency, "50%  1.23ms" lines (us/ms/s units).
rps() { awk '/^Requests\/sec:/ {print $2}' "$1"; }
pct() { awk -v p="$2%" '$1 == p {v = $2; if (v ~ /us$/) {sub(/us$/, "", v); v /= 1000} else if (v ~ /ms$/) {sub(/ms$/, "", v)} else if (v ~ /s$/) {sub(/s$/, "", v); v *= 1000} printf "%.3f", v}' "$1"; }
errors() { awk '/Non-2xx|Socket errors/ {print}' "$1"; }

v_rps=$(rps "$work/wrk.vsl"); n_rps=$(rps "$work/wrk.nginx")
v50=$(pct "$work/wrk.vsl" 50); v99=$(pct "$work/wrk.vsl" 99)
n50=$(pct "$work/wrk.nginx" 50); n99=$(pct "$work/wrk.nginx" 99)
echo "GET /vsl/current.json, $bytes bytes${header:+ (gzip asked)}; wrk -t$threads -c$conns -d${duration}s; nginx worker_processes $workers"
printf '%-10s %12s %10s %10s\n' server 'requests/s' 'p50 ms' 'p99 ms'
printf '%-10s %12s %10s %10s\n' sail-vsl "$v_rps" "$v50" "$v99"
printf '%-10s %12s %10s %10s\n' nginx "$n_rps" "$n50" "$n99"
errors "$work/wrk.vsl" | sed 's/^/sail-vsl: /'
errors "$work/wrk.nginx" | sed 's/^/nginx: /'
python3 - "$v_rps" "$n_rps" "$v99" <<'PY'
import sys
v, n, p99 = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
ratio = v / n
ok_ratio, ok_p99 = ratio >= 0.5, p99 < 10
print(f"ratio sail-vsl/nginx: {ratio:.2f} (target >= 0.50: {'ok' if ok_ratio else 'MISSED'})")
print(f"sail-vsl p99: {p99:.3f} ms (target < 10 ms: {'ok' if ok_p99 else 'MISSED'})")
sys.exit(0 if ok_ratio and ok_p99 else 1)
PY

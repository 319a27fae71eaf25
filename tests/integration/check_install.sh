#!/usr/bin/env bash
# The install rules: `cmake --install` of this build tree into a scratch root (DESTDIR, prefix
# /usr) puts every program in bin/, the data the programs and their users read (DBCs,
# scenarios, params, bands, firmware configs, the corridor table) in share/sail/, the Pi
# package's files (/etc/sail/firmware.json, the service) in place, and the programs run.
#   usage: check_install.sh BUILD_DIR
set -euo pipefail
build=$1
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
# Into a scratch root: the package's files under /etc stay inside it too.
DESTDIR="$root" "${CMAKE:-cmake}" --install "$build" --prefix /usr >/dev/null
prefix=$root/usr
fail=0
want=(bin/sail-can bin/sail-plant bin/sail-firmware bin/sail-vsl bin/sail-bench bin/sail-calibrate
      share/sail/dbc/toyota_rav4_tss2.dbc share/sail/dbc/sail_firmware.dbc
      share/sail/corridor/i24_corridor.json share/sail/scenarios/i24_morning.json
      share/sail/params/rav4_2020_default.json share/sail/bands/bands.json
      share/sail/firmware/paper_deployment.json lib/systemd/system/sail-firmware.service)
for f in etc/sail/firmware.json etc/default/sail-firmware; do
  [ -e "$root/$f" ] || { echo "missing after install: /$f"; fail=1; }
done
for f in "${want[@]}"; do
  [ -e "$prefix/$f" ] || { echo "missing after install: $f"; fail=1; }
done
# Nothing of the tests or benchmarks is installed.
extra=$(cd "$root" && find . -type f | grep -E 'test|bench-|fuzz' | grep -v 'sail-bench$' || true)
[ -z "$extra" ] || { echo "installed but not a product file: $extra"; fail=1; }
for p in sail-can sail-plant sail-firmware sail-vsl sail-bench sail-calibrate; do
  "$prefix/bin/$p" --version >/dev/null || { echo "$p --version failed after install"; fail=1; }
done
[ $fail = 0 ] && echo "install: $(cd "$root" && find . -type f | wc -l) files under $root, every program runs"
exit $fail

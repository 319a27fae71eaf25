#!/usr/bin/env bash
# The Pi's Debian package: cpack -G DEB in the cross build tree makes
# sail-firmware_<version>_<arch>.deb; unpacked into a scratch root (dpkg -x) every file is in
# place and the programs are the target's; systemd-analyze verify accepts the service in
# that root (the host's own units beside it, for the targets it names); lintian reports no
# error.
#   usage: check_package.sh BUILD_DIR VERSION DEB_ARCH
set -euo pipefail
build=$1 version=$2 arch=$3
deb=$build/sail-firmware_${version}_${arch}.deb
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rm -f "$deb"
(cd "$build" && cpack -G DEB >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; echo "FAIL: cpack -G DEB"; exit 1; }
[ -f "$deb" ] || { echo "FAIL: no $deb after cpack"; ls "$build"/*.deb 2>/dev/null; exit 1; }
fail=0
root=$work/root
dpkg -x "$deb" "$root"
for f in usr/bin/sail-firmware usr/bin/sail-can etc/sail/firmware.json etc/default/sail-firmware \
         etc/logrotate.d/sail-firmware usr/lib/systemd/system/sail-firmware.service \
         usr/lib/sysusers.d/sail-firmware.conf usr/lib/systemd/network/80-sail-can0.network \
         usr/share/doc/sail-firmware/copyright usr/share/doc/sail-firmware/changelog.gz; do
  [ -e "$root/$f" ] || { echo "FAIL: /$f is not in the package"; fail=1; }
done
# The default config is the firmware's own --print-config: valid JSON with every section.
python3 -c 'import json,sys; c=json.load(open(sys.argv[1])); assert {"ramp","nominal","cbf","shell"} <= set(c), sorted(c)' \
  "$root/etc/sail/firmware.json" || { echo "FAIL: /etc/sail/firmware.json is not the firmware's config"; fail=1; }
dpkg-deb -f "$deb" Architecture | grep -qx "$arch" || { echo "FAIL: package architecture $(dpkg-deb -f "$deb" Architecture), want $arch"; fail=1; }
file -b "$root/usr/bin/sail-firmware" | grep -q "$( [ "$arch" = arm64 ] && echo aarch64 || echo x86-64)" ||
  { echo "FAIL: /usr/bin/sail-firmware is $(file -b "$root/usr/bin/sail-firmware")"; fail=1; }
depends=$(dpkg-deb -f "$deb" Depends)
for dep in libcurl4 libgps28; do
  grep -q "$dep" <<<"$depends" || { echo "FAIL: Depends misses $dep: $depends"; fail=1; }
done
# systemd-analyze verify resolves the unit's dependencies (multi-user.target, ...) in --root.
for u in /usr/lib/systemd/system/*; do
  [ -e "$root/usr/lib/systemd/system/$(basename "$u")" ] || cp -a "$u" "$root/usr/lib/systemd/system/"
done
if ! systemd-analyze verify --root="$root" sail-firmware.service >"$work/verify.log" 2>&1; then
  cat "$work/verify.log"; echo "FAIL: systemd-analyze verify"; fail=1
fi
lintian "$deb" >"$work/lintian.log" 2>&1 || true
grep -v 'running with root privileges' "$work/lintian.log" || true
if grep -q '^E:' "$work/lintian.log"; then echo "FAIL: lintian reports errors"; fail=1; fi
[ $fail = 0 ] && echo "ok: $(basename "$deb") ($(du -k "$deb" | cut -f1) KB, Depends: $depends): every file in place, systemd-analyze verify and lintian without errors"
exit $fail

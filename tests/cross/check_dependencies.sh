#!/usr/bin/env bash
# Every dynamic dependency of the target's programs is a library of a Debian package of
# the target's architecture (so `apt install` on the Pi brings it), none is a host path,
# none is unresolved, no binary carries a RUNPATH, and the firmware links no Ceres, SQLite
# or plant code.
#   usage: check_dependencies.sh MULTIARCH_TRIPLET BINARY...
set -euo pipefail
triplet=$1
shift
readelf=$(command -v "${triplet}-readelf" || command -v readelf)
arch=$(dpkg-architecture -t "$triplet" -qDEB_HOST_ARCH 2>/dev/null || echo arm64)
fail=0
for b in "$@"; do
  name=$(basename "$b")
  [ -x "$b" ] || { echo "FAIL: $b is missing"; fail=1; continue; }
  dyn=$("$readelf" -d "$b")
  if grep -qE 'RPATH|RUNPATH' <<<"$dyn"; then echo "FAIL: $name carries a run path: $(grep -E 'RPATH|RUNPATH' <<<"$dyn")"; fail=1; fi
  interp=$("$readelf" -l "$b" | sed -n 's/.*Requesting program interpreter: \(.*\)]/\1/p')
  mapfile -t needed < <(sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' <<<"$dyn")
  pkgs=()
  for lib in "${needed[@]}"; do
    path=""
    for d in /lib/$triplet /usr/lib/$triplet; do
      [ -e "$d/$lib" ] && { path=$(readlink -f "$d/$lib"); break; }
    done
    [ -n "$path" ] || { echo "FAIL: $name needs $lib, which no $arch package installed here provides"; fail=1; continue; }
    pkg=$(dpkg -S "$path" 2>/dev/null | head -1 | cut -d: -f1-2 || true)
    [ -z "$pkg" ] && pkg=$(dpkg -S "/usr${path#/usr}" 2>/dev/null | head -1 | cut -d: -f1-2 || true)
    [ -z "$pkg" ] && pkg=$(dpkg -S "$(dirname "$path" | sed 's#^/usr##')/$(basename "$path")" 2>/dev/null | head -1 | cut -d: -f1-2 || true)
    case "$pkg" in
      *:"$arch") pkgs+=("$lib ($pkg)") ;;
      *) echo "FAIL: $name needs $lib at $path, not from a Debian $arch package (dpkg -S: '${pkg:-none}')"; fail=1 ;;
    esac
  done
  if [ "$name" = sail-firmware ]; then
    for bad in libceres libsqlite3 libglog; do
      printf '%s\n' "${needed[@]}" | grep -q "^$bad" && { echo "FAIL: sail-firmware links $bad"; fail=1; }
    done
    if "${triplet}-nm" -C "$b" 2>/dev/null | grep -q 'sail::vehicle_model::'; then echo "FAIL: plant symbols in sail-firmware"; fail=1; fi
  fi
  echo "$name: interpreter $interp; ${#needed[@]} libraries: ${pkgs[*]}"
done
exit $fail

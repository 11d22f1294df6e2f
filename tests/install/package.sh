#!/bin/sh
# cpack's Debian packages: every dependency they declare is a Debian package present here, and
# foresight --version and foresight demo run from the package unpacked into a scratch root.
# Usage: package.sh BUILD_DIR WORK_DIR
set -eu
build=$1 work=$2
rm -rf "$work" && mkdir -p "$work/root"
(cd "$build" && cpack -G DEB -B "$work/deb") >"$work/cpack.log" 2>&1 || { tail -20 "$work/cpack.log"; echo "FAIL: cpack"; exit 1; }
runtime=$(ls "$work"/deb/foresight_*.deb) dev=$(ls "$work"/deb/foresight-dev_*.deb)

# Dependencies: Debian package names (alternatives and versions stripped) that dpkg knows installed.
for deb in "$runtime" "$dev"; do
  deps=$(dpkg-deb -f "$deb" Depends | tr ',' '\n' | sed 's/|.*//; s/(.*)//; s/ //g' | grep -v '^$')
  [ -n "$deps" ] || { echo "FAIL: $(basename "$deb") declares no dependencies"; exit 1; }
  for p in $deps; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
      { echo "FAIL: $(basename "$deb") depends on '$p', not an installed Debian package"; exit 1; }
  done
  echo "$(basename "$deb"): Depends: $(echo $deps)"
done
dpkg-deb -c "$runtime" | grep -q './usr/share/foresight/config/robot.yaml' || { echo "FAIL: no data in the package"; exit 1; }

# Unpacked into a scratch root, run from /.
dpkg -x "$runtime" "$work/root"
exe="$work/root/usr/bin/foresight"
(cd / && "$exe" --version) | grep -q '^foresight [0-9]' || { echo "FAIL: packaged foresight --version"; exit 1; }
(cd / && "$exe" demo --out "$work/demo") >"$work/demo.log" 2>&1 || { tail -20 "$work/demo.log"; echo "FAIL: packaged foresight demo"; exit 1; }
grep -q "$work/root/usr/share/foresight/config/robot.yaml (install prefix)" "$work/demo.log" ||
  { cat "$work/demo.log"; echo "FAIL: the packaged demo did not load the package's robot.yaml"; exit 1; }
grep -q "^retrieved after" "$work/demo.log" || { tail -5 "$work/demo.log"; echo "FAIL: the packaged demo did not retrieve the target"; exit 1; }
# The service unit as systemd reads it, pointed at the unpacked program.
unit="$work/root/usr/lib/systemd/system/foresight.service"
[ -f "$unit" ] || { echo "FAIL: no systemd unit in the package"; exit 1; }
for key in Type=notify WatchdogSec= AmbientCapabilities=CAP_SYS_NICE LimitRTPRIO= LimitMEMLOCK= CPUAffinity= Restart= User=foresight SupplementaryGroups=foresight-camera; do
  grep -q "^$key" "$unit" || { echo "FAIL: the unit has no $key"; exit 1; }
done
if command -v systemd-analyze >/dev/null 2>&1; then
  sed "s|/usr/bin/foresight|$exe|" "$unit" >"$work/foresight.service"
  systemd-analyze verify "$work/foresight.service" || { echo "FAIL: systemd-analyze verify foresight.service"; exit 1; }
fi
dpkg-deb -I "$runtime" postinst >/dev/null || { echo "FAIL: no postinst (service user, /etc/foresight)"; exit 1; }
echo "PASS: $(basename "$runtime") and $(basename "$dev"); $(grep '^retrieved after' "$work/demo.log")"

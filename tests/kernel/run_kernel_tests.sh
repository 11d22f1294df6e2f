#!/bin/sh
# Real-kernel SocketCAN test (docs/drivers.md, testing SocketCAN). Boots Debian's own kernel under
# QEMU (TCG, no KVM needed) with a busybox initramfs holding the CAN and 9p modules, our test
# binaries and can-utils, runs tests/kernel/init.sh inside, and writes the serial log. The host's
# filesystem is shared read-only (9p) so that the guest runs foresight itself, with its libraries,
# for the HIL test over vcan0 (docs/hil.md); that test writes into WORK_DIR/hil through a second,
# writable share. The kernel package is downloaded once with apt-get and cached under the build folder.
#
#   run_kernel_tests.sh boot WORK_DIR SOCKETCAN_TEST PROBE CONFIG CANDUMP_LOG FORESIGHT SIM_YAML SCENE
#                                          boot and run everything (CANDUMP_LOG: a run log's CAN
#                                          traffic from foresight log export --candump, for canplayer;
#                                          FORESIGHT, SIM_YAML, SCENE: the HIL run, host paths)
#   run_kernel_tests.sh check WORK_DIR NAME                        did test NAME pass in that run?
#
# A missing tool fails with the package to install; nothing here passes without the kernel run.
set -eu

fail() { echo "kernel test: FAIL: $*" >&2; exit 1; }

if [ "${1:-}" = check ]; then
  [ $# -eq 3 ] || fail "usage: $0 check WORK_DIR NAME"
  log="$2/serial.log"
  [ -f "$log" ] || fail "no kernel run log at $log (the kernel_boot test did not run)"
  # Show this test's part of the log.
  sed -n "/^---- $3\$/,/^KERNEL-RESULT $3 /p" "$log"
  grep -q "^KERNEL-RESULT $3 PASS" "$log" || fail "$3 did not pass inside the emulated kernel"
  exit 0
fi

[ "${1:-}" = boot ] && [ $# -eq 9 ] ||
  fail "usage: $0 boot WORK_DIR SOCKETCAN_TEST PROBE CONFIG CANDUMP_LOG FORESIGHT SIM_YAML SCENE"
work=$2 socketcan_test=$3 probe=$4 config=$5 candump_log=$6 foresight=$7 sim_yaml=$8 scene=$9
mkdir -p "$work"
work=$(cd "$work" && pwd -P)
rm -f "$work/serial.log"
rm -rf "$work/hil"
mkdir -p "$work/hil"
here=$(cd "$(dirname "$0")" && pwd)

# Tools, each with the Debian package that has it (scripts/install-deps installs them all).
need() { command -v "$1" >/dev/null 2>&1 || fail "'$1' not found: install the Debian package $2 (scripts/install-deps)"; }
need qemu-system-x86_64 qemu-system-x86
need cpio cpio
need candump can-utils
need cansend can-utils
need canplayer can-utils
need dpkg-deb dpkg
need tar tar
need gzip gzip
need apt-get apt
need ldd libc-bin
[ -x /usr/sbin/ip ] || [ -x /sbin/ip ] || fail "'ip' not found: install the Debian package iproute2 (scripts/install-deps)"
ip_tool=$(command -v ip || echo /usr/sbin/ip)
need tc iproute2
busybox=/bin/busybox
[ -x "$busybox" ] || fail "$busybox not found: install the Debian package busybox-static (scripts/install-deps)"
ldd "$busybox" >/dev/null 2>&1 && fail "$busybox is dynamically linked: install the Debian package busybox-static"
for f in "$socketcan_test" "$probe" "$config" "$candump_log" "$foresight" "$sim_yaml" "$scene"; do [ -f "$f" ] || fail "missing $f"; done

# The kernel: the versioned image package that linux-image-amd64 depends on, cached.
cache="$work/kernel-cache"
mkdir -p "$cache"
resolve() { apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9][^ ]*\)$/\1/p' | head -n 1; }
package=$(resolve)
if [ -z "$package" ] && [ "$(id -u)" -eq 0 ]; then
  apt-get update -qq >/dev/null 2>&1 || true
  package=$(resolve)
fi
[ -n "$package" ] || fail "cannot resolve linux-image-amd64 with apt-cache (run apt-get update; Debian 12's archive is needed once)"
unpacked="$cache/$package"
marker="$unpacked/.extracted-3"  # bump when the list of extracted files changes
if [ ! -f "$marker" ]; then
  echo "kernel test: downloading $package (once, cached in $cache)"
  (cd "$cache" && rm -f "${package}"_*.deb && apt-get download "$package" >/dev/null 2>&1) \
    || fail "apt-get download $package failed (needs Debian's package archive once)"
  rm -rf "$unpacked.tmp"
  mkdir -p "$unpacked.tmp"
  # Only the kernel image, the CAN modules and 9p over virtio (the whole module tree is ~400 MB).
  dpkg-deb --fsys-tarfile "$cache/${package}"_*.deb |
    tar -x -C "$unpacked.tmp" --wildcards './boot/vmlinuz-*' './lib/modules/*/kernel/net/can/*' \
        './lib/modules/*/kernel/drivers/net/can/*' './lib/modules/*/kernel/net/sched/sch_tbf.ko' \
        './lib/modules/*/kernel/drivers/virtio/*' './lib/modules/*/kernel/net/9p/*' \
        './lib/modules/*/kernel/fs/9p/*' './lib/modules/*/kernel/fs/netfs/*' './lib/modules/*/kernel/fs/fscache/*' \
    || fail "cannot unpack $package"
  touch "$unpacked.tmp/.extracted-3"
  rm -rf "$unpacked"
  mv "$unpacked.tmp" "$unpacked"
  rm -f "$cache/${package}"_*.deb
fi
vmlinuz=$(ls "$unpacked"/boot/vmlinuz-* | head -n 1)
modules=$(ls -d "$unpacked"/lib/modules/*/kernel | head -n 1)

# The initramfs: busybox, the modules, our binaries and the tools with their shared libraries
# at the same paths (our binaries link shared libraries that have no static builds here).
root="$work/initramfs"
rm -rf "$root"
mkdir -p "$root/bin" "$root/modules" "$root/tests" "$root/config" "$root/proc" "$root/sys" "$root/dev" "$root/tmp"
cp "$busybox" "$root/bin/busybox"
for m in drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko net/can/can.ko net/can/can-raw.ko \
         drivers/net/can/sja1000/sja1000.ko drivers/net/can/sja1000/kvaser_pci.ko net/sched/sch_tbf.ko \
         drivers/virtio/virtio_ring.ko drivers/virtio/virtio.ko drivers/virtio/virtio_pci_modern_dev.ko \
         drivers/virtio/virtio_pci_legacy_dev.ko drivers/virtio/virtio_pci.ko fs/netfs/netfs.ko \
         fs/fscache/fscache.ko net/9p/9pnet.ko net/9p/9pnet_virtio.ko fs/9p/9p.ko; do
  [ -f "$modules/$m" ] || fail "kernel package $package has no $m"
  cp "$modules/$m" "$root/modules/"
done
copy_with_libs() {
  mkdir -p "$root$(dirname "$2")"
  cp "$1" "$root$2"
  for lib in $(ldd "$1" 2>/dev/null | grep -o '/[^ )]*'); do
    [ -f "$root$lib" ] && continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}
copy_with_libs "$socketcan_test" /tests/drivers_socketcan_transport_test
copy_with_libs "$probe" /tests/foresight_can_probe
copy_with_libs "$(command -v candump)" /usr/bin/candump
copy_with_libs "$(command -v cansend)" /usr/bin/cansend
copy_with_libs "$(command -v canplayer)" /usr/bin/canplayer
copy_with_libs "$ip_tool" /usr/sbin/ip
copy_with_libs "$(command -v tc)" /usr/sbin/tc
cp "$config" "$root/config/drives.yaml"
cp "$candump_log" "$root/config/export.log"
# The HIL run's host paths (the guest sees the host's / at /host and chroots there).
{
  echo "foresight='$(readlink -f "$foresight")'"
  echo "sim_yaml='$(readlink -f "$sim_yaml")'"
  echo "scene='$(readlink -f "$scene")'"
  echo "out='$work/hil'"
} > "$root/config/hil.env"
cp "$here/init.sh" "$root/init"
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc 2>/dev/null | gzip -1) > "$work/initramfs.cpio.gz"

# Boot: two emulated Kvaser PCI controllers on one emulated CAN bus, plus vcan inside; the host's
# / read-only and WORK_DIR/hil writable over 9p. -cpu max offers the instruction set extensions
# that the host's libraries pick at run time, so that the HIL run computes bit for bit what the
# host's in-process twin does (hil_checks.sh twin).
log="$work/serial.log"
echo "kernel test: booting $(basename "$vmlinuz") under qemu (TCG)"
started=$(date +%s)
timeout 540 qemu-system-x86_64 -accel tcg -cpu max -m 2048 -nographic -nodefaults -serial stdio -no-reboot \
  -object can-bus,id=canbus0 -device kvaser_pci,canbus=canbus0 -device kvaser_pci,canbus=canbus0 \
  -virtfs local,path=/,mount_tag=host,security_model=none,readonly=on,multidevs=remap \
  -virtfs local,path="$work/hil",mount_tag=out,security_model=none \
  -kernel "$vmlinuz" -initrd "$work/initramfs.cpio.gz" \
  -append "console=ttyS0 quiet panic=-1 rdinit=/init" </dev/null >"$log" 2>&1 || true
tr -d '\r' < "$log" > "$log.tmp" && mv "$log.tmp" "$log"
grep "^KERNEL-RESULT" "$log" || true
grep -q "KERNEL-BOOTED" "$log" || { tail -n 30 "$log"; fail "the emulated kernel did not reach /init (log: $log)"; }
grep -q "KERNEL-DONE" "$log" || { tail -n 30 "$log"; fail "the run inside the emulated kernel did not finish (log: $log)"; }
echo "kernel test: run complete in $(($(date +%s) - started)) s (log: $log)"

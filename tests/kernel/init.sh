#!/bin/busybox sh
# /init of the real-kernel test's initramfs: load CAN and 9p support, create vcan0 and the emulated
# can0/can1 pair, run the tests, print one KERNEL-RESULT line per test, power off.
/bin/busybox --install -s /bin
export PATH=/usr/bin:/usr/sbin:/sbin:/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mkdir -p /tmp
export GTEST_COLOR=no
result() { echo "KERNEL-RESULT $1 $2"; }
uptime_s() { cut -d' ' -f1 /proc/uptime; }
# Starts a probe in the background and waits (up to 60 s) until its socket is open.
start_ready() {
  ready=/tmp/ready.$1; shift
  rm -f "$ready"
  FORESIGHT_READY_FILE=$ready "$@" &
  started=$!
  n=0
  while [ ! -f "$ready" ] && [ $n -lt 600 ] && kill -0 $started 2>/dev/null; do sleep 0.1; n=$((n + 1)); done
}

# Kernel modules in dependency order (the package ships no modules.dep).
for m in can-dev sja1000 kvaser_pci can can-raw vcan sch_tbf virtio_ring virtio virtio_pci_modern_dev \
         virtio_pci_legacy_dev virtio_pci netfs fscache 9pnet 9pnet_virtio 9p; do
  insmod /modules/$m.ko || echo "insmod $m failed"
done
ip link add dev vcan0 type vcan && ip link set vcan0 up
# vcan1 behind a token bucket: 1 Mbit/s of 16-byte CAN skbs, 10 frames deep (a controller's queue).
ip link add dev vcan1 type vcan && ip link set vcan1 up
/usr/sbin/tc qdisc add dev vcan1 root tbf rate 1mbit burst 32 limit 160
for i in can0 can1; do
  /usr/sbin/ip link set $i type can bitrate 1000000 && /usr/sbin/ip link set $i up
done
echo "KERNEL-BOOTED $(uname -r) at $(uptime_s) s"

# 1. The SocketCAN backend's own tests.
echo "---- socketcan_backend"
if FORESIGHT_CAN_PAIR=can0,can1 FORESIGHT_CAN_SHAPED=vcan1 /tests/drivers_socketcan_transport_test; then r=PASS; else r=FAIL; fi
result socketcan_backend $r

# 2. The CANopen master and the drive emulators, two processes over vcan0.
echo "---- canopen_two_process"
start_ready drives sh -c 'exec /tests/foresight_can_probe drives vcan0 /config/drives.yaml 9000 > /tmp/drives.log 2>&1'
drives=$started
if /tests/foresight_can_probe master vcan0 /config/drives.yaml 7000; then r=PASS; else r=FAIL; fi
wait $drives || r=FAIL
cat /tmp/drives.log
result canopen_two_process $r

# 3. can-utils as independent peers.
echo "---- can_utils_see_our_frame"
candump -L -n 1 vcan0,123:7FF > /tmp/candump.txt &
dump=$!
# candump says nothing when it is listening: send until it has taken one frame (at most 20 s).
n=0
while kill -0 $dump 2>/dev/null && [ $n -lt 40 ]; do
  /tests/foresight_can_probe send vcan0 123 DEADBEEF
  sleep 0.5
  n=$((n + 1))
done
kill $dump 2>/dev/null
wait $dump
cat /tmp/candump.txt
if grep -q " vcan0 123#DEADBEEF$" /tmp/candump.txt; then r=PASS; else r=FAIL; fi
result can_utils_see_our_frame $r

echo "---- our_receiver_sees_cansend"
start_ready recv /tests/foresight_can_probe recv vcan0 321 0102A0 10000
cansend vcan0 321#0102A0
if wait $started; then r=PASS; else r=FAIL; fi
result our_receiver_sees_cansend $r

echo "---- master_ignores_unknown_and_bad_length"
start_ready ignore sh -c 'exec /tests/foresight_can_probe ignore vcan0 /config/drives.yaml 3000 > /tmp/ignore.txt'
ignore=$started
cansend vcan0 555#0102        # an id nobody in the configuration sends
cansend vcan0 181#0102        # node 1's TPDO with 2 bytes instead of 6
cansend vcan0 701#0500        # node 1's heartbeat with 2 bytes instead of 1
cansend vcan0 12345678#00     # a 29-bit id
wait $ignore
cat /tmp/ignore.txt
if grep -q "frames=4 unknown_id=2 bad_length=2" /tmp/ignore.txt; then r=PASS; else r=FAIL; fi
result master_ignores_unknown_and_bad_length $r

# 4. A run log's CAN traffic (foresight log export --candump) played by canplayer onto vcan0:
# candump sees the same frames in the same order. candump says nothing when it is listening, so
# marker frames (id 7FF, which no device here uses) go out until it has seen one. An emulated
# machine under load may still lose frames at the receiving socket: up to three tries.
echo "---- canplayer_plays_our_export"
frames=$(wc -l < /config/export.log)
sed 's/^([^)]*) [^ ]* //' /config/export.log > /tmp/want.txt
r=FAIL
for attempt in 1 2 3; do
  candump -L -r 4194304 vcan0 > /tmp/played.txt &
  dump=$!
  n=0
  while ! grep -q "7FF#00" /tmp/played.txt && [ $n -lt 40 ]; do cansend vcan0 7FF#00; sleep 0.5; n=$((n + 1)); done
  canplayer -t -g 2 -I /config/export.log vcan0=can0
  n=0
  while [ "$(grep -vc 7FF#00 /tmp/played.txt)" -lt "$frames" ] && [ $n -lt 100 ]; do sleep 0.1; n=$((n + 1)); done
  kill $dump 2>/dev/null
  wait $dump
  grep -v "7FF#00" /tmp/played.txt | sed 's/^([^)]*) [^ ]* //' > /tmp/got.txt
  echo "attempt $attempt: $frames frames played, $(wc -l < /tmp/got.txt) seen by candump"
  if cmp -s /tmp/want.txt /tmp/got.txt; then r=PASS; break; fi
done
result canplayer_plays_our_export $r

# 5. Hardware in the loop over vcan0 (docs/hil.md, over vcan in the emulated kernel): foresight
# sim-hil and foresight run --lockstep as two processes, both run from the host's filesystem (9p,
# read-only) in a chroot, the bus recorded by candump. The writable share is mounted at the host's
# path of the output folder, so both sides name it alike. hil.env: foresight, sim_yaml, scene, out.
# Scratch space in the chroot is a tmpfs on its /run (HOME, TMPDIR), not over its /tmp: the host's
# /tmp may hold the checkout and the output folder.
echo "---- hil_vcan"
. /config/hil.env
export foresight sim_yaml scene out HOME=/run TMPDIR=/run
o=/host$out  # the output folder outside the chroot
mkdir -p /host /dev/shm
mount -t 9p -o ro,trans=virtio,version=9p2000.L,msize=512000,cache=loose host /host &&
  mount -t proc proc /host/proc && mount -o bind /dev /host/dev && mount -t tmpfs shm /host/dev/shm &&
  mount -t tmpfs run /host/run && mount -t sysfs sys /host/sys && { mkdir -p "$o" 2>/dev/null; true; } &&
  mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 out "$o" || echo "cannot mount the 9p shares"
r=FAIL
if [ -x "/host$foresight" ] && [ -w "$o" ]; then
  # candump says nothing when it is listening: marker frames (7FF, unused here) until it has one.
  candump -L -r 4194304 vcan0 > /tmp/hil-raw.log &
  dump=$!
  n=0
  while ! grep -qs " vcan0 7FF#00$" /tmp/hil-raw.log && [ $n -lt 40 ]; do cansend vcan0 7FF#00; sleep 0.5; n=$((n + 1)); done
  t0=$(uptime_s)
  timeout 420 chroot /host /bin/sh -c 'cd "$out" && exec "$foresight" sim-hil --config "$sim_yaml" --scenario "$scene" \
    --can vcan0 --clock-segment /c --camera-segment /cam --json sim.json > sim.log 2>&1' &
  sim=$!
  ctl_rc=0
  timeout 420 chroot /host /bin/sh -c 'cd "$out" && exec "$foresight" run --lockstep --can vcan0 --clock-segment /c \
    --camera-segment /cam --iterations 150 --threads 1 --wait-s 120 --json hil.json > hil.log 2>&1' || ctl_rc=$?
  sim_rc=0
  wait $sim || sim_rc=$?
  t1=$(uptime_s)
  # Let candump drain its socket: until the log has stopped growing for a second (at most 30 s).
  n=0 size=-1
  while [ "$(wc -c < /tmp/hil-raw.log)" != "$size" ] && [ $n -lt 30 ]; do size=$(wc -c < /tmp/hil-raw.log); sleep 1; n=$((n + 1)); done
  kill $dump 2>/dev/null
  wait $dump
  grep -v " vcan0 7FF#00$" /tmp/hil-raw.log > "$o/hil.candump.log"
  tail -n 3 "$o/hil.log"
  tail -n 1 "$o/sim.log"
  frames=$(wc -l < "$o/hil.candump.log")
  bus_frames=$(sed -n 's/.*"can_frames": *\([0-9]*\).*/\1/p' "$o/sim.json" 2>/dev/null)
  echo "episode: $(awk "BEGIN { print $t1 - $t0 }") s wall in the guest; controller exit $ctl_rc, sim-hil exit $sim_rc"
  echo "candump recorded $frames frames on vcan0; the simulator's bus carried ${bus_frames:-?}"
  if [ $ctl_rc -eq 0 ] && [ $sim_rc -eq 0 ] && grep -q '"success": true' "$o/hil.json" &&
     grep -q '"target_held": true' "$o/sim.json" && [ "$frames" -gt 0 ]; then r=PASS; fi
else
  echo "the host's $foresight or the writable $o is not visible in the guest"
fi
result hil_vcan $r

# 6. The recorded drive side (TPDOs, EMCY, SDO responses, heartbeats and boot-ups: every frame a
# drive sends) played by canplayer onto vcan0: candump sees them in order, and a CANopen master
# listening takes every one as a known id of the right length.
echo "---- hil_vcan_canplayer"
r=FAIL
if [ -s "$o/hil.candump.log" ]; then
  grep -E ' vcan0 (08[1-7]|[1-4]8[1-7]|58[1-7]|70[1-7])#' "$o/hil.candump.log" > /tmp/drives.log
  frames=$(wc -l < /tmp/drives.log)
  # canplayer -t outruns a socket's default receive buffer.
  echo 8388608 > /proc/sys/net/core/rmem_max
  echo 8388608 > /proc/sys/net/core/rmem_default
  sed 's/^([^)]*) [^ ]* //' /tmp/drives.log > /tmp/drives-want.txt
  for attempt in 1 2 3; do
    candump -L -r 4194304 vcan0 > /tmp/drives-played.txt &
    dump=$!
    n=0
    while ! grep -qs "7FF#00" /tmp/drives-played.txt && [ $n -lt 40 ]; do cansend vcan0 7FF#00; sleep 0.5; n=$((n + 1)); done
    start_ready master sh -c "exec /tests/foresight_can_probe ignore vcan0 /config/drives.yaml $((frames + 10000)) > /tmp/master.txt"
    master=$started
    t0=$(uptime_s)
    canplayer -t -g 1 -I /tmp/drives.log vcan0=vcan0
    t1=$(uptime_s)
    n=0
    while [ "$(grep -vc 7FF#00 /tmp/drives-played.txt)" -lt "$frames" ] && [ $n -lt 100 ]; do sleep 0.1; n=$((n + 1)); done
    kill $dump 2>/dev/null
    wait $dump
    wait $master
    grep -v "7FF#00" /tmp/drives-played.txt | sed 's/^([^)]*) [^ ]* //' > /tmp/drives-got.txt
    echo "attempt $attempt: $frames drive frames played in $(awk "BEGIN { print $t1 - $t0 }") s, $(wc -l < /tmp/drives-got.txt) seen by candump"
    cat /tmp/master.txt
    if cmp -s /tmp/drives-want.txt /tmp/drives-got.txt && grep -q "frames=$frames unknown_id=0 bad_length=0$" /tmp/master.txt; then
      r=PASS
      break
    fi
  done
fi
result hil_vcan_canplayer $r

echo "KERNEL-DONE at $(uptime_s) s"
poweroff -f

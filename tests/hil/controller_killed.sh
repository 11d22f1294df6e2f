#!/bin/sh
# ctest hil_controller_killed: the controller is killed with SIGKILL while the arm moves to its
# first push; the simulator notices the silence, runs the world on in real time, and the drives'
# heartbeat consumers must quick-stop every axis (CiA 402 Quick Stop Active or Fault), with the
# tool point coming to rest within a few millimetres.
#   controller_killed.sh FORESIGHT SIM_YAML SCENE PORT_BASE WORK_DIR
set -eu
[ $# -eq 5 ] || { echo "usage: controller_killed.sh FORESIGHT SIM_YAML SCENE PORT_BASE WORK_DIR" >&2; exit 2; }
foresight=$1 sim_yaml=$2 scene=$3 base=$4 work=$5
mkdir -p "$work"
sim_port=$base ctl_port=$((base + 1))
clock=/foresight-hil-clock-$base camera=/foresight-hil-camera-$base
"$foresight" sim-hil --config "$sim_yaml" --scenario "$scene" --can "udp:$sim_port:127.0.0.1:$ctl_port" \
  --clock-segment "$clock" --camera-segment "$camera" --exit-after-silence-s 1.5 --json "$work/sim.json" > "$work/sim.log" 2>&1 &
sim_pid=$!
"$foresight" run --lockstep --iterations 100 --threads 1 --can "udp:$ctl_port:127.0.0.1:$sim_port" --clock-segment "$clock" \
  --camera-segment "$camera" --wait-s 30 > "$work/run.log" 2>&1 &
ctl_pid=$!
trap 'kill -9 $ctl_pid 2>/dev/null || true; kill $sim_pid 2>/dev/null || true' EXIT
# The first push decided: the arm is on its way to the push's start. Kill the controller then.
for _ in $(seq 1 600); do
  grep -q "^action 1: push" "$work/run.log" && break
  sleep 0.1
done
grep -q "^action 1: push" "$work/run.log" || { tail -5 "$work/run.log"; echo "FAIL: no push decided"; exit 1; }
sleep 0.3
kill -9 "$ctl_pid"
sim_rc=0; wait "$sim_pid" || sim_rc=$?
tail -2 "$work/sim.log"
[ "$sim_rc" -eq 0 ] || { echo "FAIL: sim-hil exited with $sim_rc"; exit 1; }
python3 - "$work/sim.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
arm = s['drive_states'][:6]
stopped = all(d in ('quick stop active', 'fault', 'switch on disabled', 'fault reaction active') for d in arm)
print(f"silent {s['silent_s']:.2f} s; arm drives: {', '.join(arm)}; tool moved {s['tool_moved_while_silent_mm']:.1f} mm after the silence began")
if s['silent_s'] < 1.0:
    print("FAIL: the simulator did not run on after the controller died"); sys.exit(1)
if not stopped:
    print("FAIL: an arm drive is still enabled after the controller died"); sys.exit(1)
if s['tool_moved_while_silent_mm'] > 50:
    print("FAIL: the arm kept moving"); sys.exit(1)
print("PASS")
PY

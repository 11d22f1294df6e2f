#!/bin/sh
# ctest hil_udp_*: the controller and the simulated robot as two processes over CAN over UDP
# (loopback) in lockstep retrieve the target, and the outcome equals the in-process twin's
# (foresight run --sim --sim-config: the same simulator code, the controller's bus port in place
# of the UDP bridge): the same success, action count, action list and control cycles, and the
# same CAN traffic on the simulator's bus (its hash, timestamps included).
#   two_processes.sh FORESIGHT SIM_YAML SCENE TRIAL ORDER PORT_BASE WORK_DIR
# ORDER: sim-first or controller-first (which process starts first). PORT_BASE: two UDP ports
# from it, and names for the segments, so that tests may run side by side.
set -eu
[ $# -eq 7 ] || { echo "usage: two_processes.sh FORESIGHT SIM_YAML SCENE TRIAL ORDER PORT_BASE WORK_DIR" >&2; exit 2; }
foresight=$1 sim_yaml=$2 scene=$3 trial=$4 order=$5 base=$6 work=$7
mkdir -p "$work"
sim_port=$base ctl_port=$((base + 1))
clock=/foresight-hil-clock-$base camera=/foresight-hil-camera-$base
planner="--iterations 150 --threads 1 --trial $trial"

start_sim() {
  "$foresight" sim-hil --config "$sim_yaml" --scenario "$scene" --trial "$trial" \
    --can "udp:$sim_port:127.0.0.1:$ctl_port" --clock-segment "$clock" --camera-segment "$camera" \
    --json "$work/sim.json" > "$work/sim.log" 2>&1 &
  sim_pid=$!
}
start_controller() {
  "$foresight" run --lockstep $planner --can "udp:$ctl_port:127.0.0.1:$sim_port" --clock-segment "$clock" \
    --camera-segment "$camera" --wait-s 30 --json "$work/hil.json" > "$work/hil.log" 2>&1 &
  ctl_pid=$!
}
# Never leave a process behind, whatever happens.
trap 'kill $sim_pid $ctl_pid 2>/dev/null || true' EXIT
sim_pid="" ctl_pid=""
if [ "$order" = sim-first ]; then
  start_sim; sleep 1; start_controller
else
  start_controller; sleep 1; start_sim
fi
ctl_rc=0; wait "$ctl_pid" || ctl_rc=$?
sim_rc=0; wait "$sim_pid" || sim_rc=$?
tail -3 "$work/hil.log"; tail -1 "$work/sim.log"
[ "$ctl_rc" -eq 0 ] || { echo "FAIL: the controller exited with $ctl_rc (log: $work/hil.log)"; exit 1; }
[ "$sim_rc" -eq 0 ] || { echo "FAIL: sim-hil exited with $sim_rc (log: $work/sim.log)"; exit 1; }

# The in-process twin, same scene, trial and planner.
"$foresight" run --sim --sim-config "$sim_yaml" --scenario "$scene" $planner --json "$work/twin.json" \
  --camera-segment "/unused" > "$work/twin.log" 2>&1 || { tail -3 "$work/twin.log"; echo "FAIL: the in-process twin failed"; exit 1; }
tail -1 "$work/twin.log"

python3 - "$work/hil.json" "$work/twin.json" "$work/sim.json" <<'PY'
import json, sys
hil, twin, sim = (json.load(open(p)) for p in sys.argv[1:4])
def actions(r):
    return [(a['kind'], a.get('start_W'), a.get('direction_rad'), a.get('pose_W')) for a in r['log']]
problems = []
for key in ('success', 'actions', 'pushes', 'grasp_attempts', 'cycles', 'reason'):
    if hil[key] != twin[key]:
        problems.append(f"{key}: two processes {hil[key]!r}, in-process {twin[key]!r}")
if actions(hil) != actions(twin):
    problems.append("the action lists differ")
if twin.get('can_hash') is not None and sim['can_hash'] != twin['can_hash']:
    problems.append(f"CAN traffic differs: hash {sim['can_hash']} against {twin['can_hash']}")
print(f"two processes: success={hil['success']} actions={hil['actions']} cycles={hil['cycles']}; "
      f"in-process: success={twin['success']} actions={twin['actions']} cycles={twin['cycles']}; "
      f"simulator real-time factor {sim['real_time_factor']:.2f}, {sim['camera_frames']} camera frames")
if not hil['success']:
    problems.append("the target was not retrieved: " + hil['reason'])
if problems:
    print("FAIL: " + "; ".join(problems))
    sys.exit(1)
print("PASS")
PY

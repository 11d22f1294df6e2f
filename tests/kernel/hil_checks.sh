#!/bin/sh
# ctest kernel_hil_vcan, _twin and _wireshark: the host's judgement of the HIL run over
# vcan0 inside the emulated kernel (run_kernel_tests.sh boot, tests/kernel/init.sh part 5), read
# from the files it left in WORK_DIR/hil: hil.json (the controller), sim.json (foresight sim-hil),
# hil.candump.log (candump -L vcan0 during the episode).
#   hil_checks.sh result WORK_DIR      the guest's verdict; the target retrieved and held; candump
#                                      recorded every frame the simulator's bus carried
#   hil_checks.sh twin WORK_DIR FORESIGHT SIM_YAML SCENE
#                                      the outcome equals the host's in-process twin (foresight run --sim
#                                      --sim-config, the guest's planner options): the same actions,
#                                      control cycles and CAN traffic on the simulator's bus (its hash)
#   hil_checks.sh wireshark WORK_DIR   Wireshark's CANopen dissector classifies every frame of the
#                                      log and marks none malformed (as tests/can/wireshark_judges_canopen.sh
#                                      does for an in-process run); exits 77 (skipped) without tshark
set -eu
usage() { echo "usage: hil_checks.sh result|wireshark WORK_DIR | twin WORK_DIR FORESIGHT SIM_YAML SCENE" >&2; exit 2; }
[ $# -ge 2 ] || usage
mode=$1 out=$2/hil
log=$out/hil.candump.log
here=$(cd "$(dirname "$0")" && pwd)

if [ "$mode" = result ] && [ $# -eq 2 ]; then
  "$here/run_kernel_tests.sh" check "$2" hil_vcan
  for f in "$out/hil.json" "$out/sim.json" "$log"; do [ -f "$f" ] || { echo "FAIL: the guest left no $f"; exit 1; }; done
  python3 - "$out/hil.json" "$out/sim.json" "$log" <<'PY'
import json, sys
hil, sim = (json.load(open(p)) for p in sys.argv[1:3])
frames = sum(1 for _ in open(sys.argv[3]))
print(f"controller: success={hil['success']} actions={hil['actions']} cycles={hil['cycles']} reason={hil['reason']}; "
      f"simulator: target_held={sim['target_held']} periods={sim['periods']} bus frames={sim['can_frames']}; "
      f"candump: {frames} frames")
problems = []
if not hil['success']:
    problems.append("the target was not retrieved: " + hil['reason'])
if not sim['target_held']:
    problems.append("the simulator does not see the target held")
if frames != sim['can_frames']:
    problems.append(f"candump recorded {frames} frames, the simulator's bus carried {sim['can_frames']}")
if problems:
    print("FAIL: " + "; ".join(problems))
    sys.exit(1)
print("PASS")
PY
  exit
fi

if [ "$mode" = twin ] && [ $# -eq 5 ]; then
  foresight=$3 sim_yaml=$4 scene=$5
  [ -f "$out/hil.json" ] && [ -f "$out/sim.json" ] || { echo "FAIL: the guest left no hil.json and sim.json in $out"; exit 1; }
  "$foresight" run --sim --sim-config "$sim_yaml" --scenario "$scene" --iterations 150 --threads 1 --trial 0 \
    --json "$out/twin.json" --camera-segment /unused > "$out/twin.log" 2>&1 ||
    { tail -3 "$out/twin.log"; echo "FAIL: the in-process twin failed"; exit 1; }
  python3 - "$out/hil.json" "$out/twin.json" "$out/sim.json" <<'PY'
import json, sys
hil, twin, sim = (json.load(open(p)) for p in sys.argv[1:4])
def actions(r):
    return [(a['kind'], a.get('start_W'), a.get('direction_rad'), a.get('pose_W'), a['done_ns']) for a in r['log']]
problems = []
for key in ('success', 'actions', 'cycles', 'reason'):
    if hil[key] != twin[key]:
        problems.append(f"{key}: in the guest {hil[key]!r}, in-process {twin[key]!r}")
if actions(hil) != actions(twin):
    problems.append("the action lists differ")
if sim['can_hash'] != twin['can_hash']:
    problems.append(f"CAN traffic differs: hash {sim['can_hash']} against {twin['can_hash']}")
print(f"in the guest: success={hil['success']} actions={hil['actions']} cycles={hil['cycles']} can_hash={sim['can_hash']}; "
      f"in-process: success={twin['success']} actions={twin['actions']} cycles={twin['cycles']} can_hash={twin['can_hash']}")
if problems:
    print("FAIL: " + "; ".join(problems) + " (a guest CPU without the host's instruction set extensions "
          "computes other floating-point results: run_kernel_tests.sh boots with -cpu max)")
    sys.exit(1)
print("PASS")
PY
  exit
fi

[ "$mode" = wireshark ] && [ $# -eq 2 ] || usage
if ! command -v tshark >/dev/null 2>&1; then
  echo "skipped: tshark is not installed (Debian package tshark; scripts/install-deps)"
  exit 77
fi
[ -s "$log" ] || { echo "FAIL: no candump log at $log (the kernel_boot test did not run or recorded nothing)"; exit 1; }
frames=$(wc -l < "$log")
# One line per frame: its CANopen function code (empty where the dissector did not classify it).
tshark -r "$log" -d can.subdissector,canopen -T fields -e canopen.function_code 2>/dev/null > "$out/functions.txt"
read_frames=$(wc -l < "$out/functions.txt")
unclassified=$(grep -c '^$' "$out/functions.txt" || true)
malformed=$(tshark -r "$log" -d can.subdissector,canopen -Y '_ws.malformed || _ws.expert.severity >= 6291456' 2>/dev/null | wc -l)
echo "tshark read $read_frames of $frames frames; unclassified $unclassified; malformed or warned $malformed"
sort "$out/functions.txt" | uniq -c
[ "$read_frames" -eq "$frames" ] || { echo "FAIL: tshark read $read_frames frames, the log has $frames"; exit 1; }
[ "$unclassified" -eq 0 ] || { echo "FAIL: $unclassified frames not classified as CANopen"; exit 1; }
[ "$malformed" -eq 0 ] || { echo "FAIL: $malformed frames malformed or warned by the dissector"; exit 1; }
echo "PASS"

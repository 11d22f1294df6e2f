#!/bin/sh
# ctest hil_fault_matrix: every fault of foresight bench faults (two processes over CAN over UDP,
# one hard scene) is detected and met with the reaction written down for it beforehand, with no
# set-point jump, no target dropped while held (the slip aside, whose drop the held check must
# catch), and every hold-and-recover fault recovered from.
#   fault_matrix.sh FORESIGHT PORT_BASE WORK_DIR
set -eu
[ $# -eq 3 ] || { echo "usage: fault_matrix.sh FORESIGHT PORT_BASE WORK_DIR" >&2; exit 2; }
foresight=$1 base=$2 work=$3
mkdir -p "$work"
"$foresight" bench faults --port-base "$base" --out "$work/runs" --json "$work/faults.json" > "$work/faults.log" 2>&1 ||
  { tail -5 "$work/faults.log"; echo "FAIL: bench faults failed"; exit 1; }
cat "$work/faults.log"
python3 - "$work/faults.json" <<'PY'
import json, sys
rows = json.load(open(sys.argv[1]))['faults']
bad = []
for r in rows:
    why = []
    if not r['detected']: why.append('not detected')
    if r['reaction'] != r['expected_reaction']: why.append(f"reaction {r['reaction']!r}, expected {r['expected_reaction']!r}")
    if r['setpoint_jump']: why.append('a set-point jump')
    if r['target_dropped'] and 'slip' not in r['fault']: why.append('the target dropped')
    if r['expected_reaction'] == 'hold and recover' and not r['recovered']: why.append('not recovered')
    if why: bad.append(f"{r['fault']}: {', '.join(why)}")
print(f"{len(rows) - len(bad)} of {len(rows)} faults as expected")
if len(rows) < 16: bad.append(f"only {len(rows)} faults in the matrix")
if bad:
    print("FAIL: " + "; ".join(bad)); sys.exit(1)
print("PASS")
PY

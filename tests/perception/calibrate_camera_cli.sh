#!/bin/sh
# foresight calibrate-camera from frames on disk: the simulated marker frames are written in the
# --frames layout, then calibrated from the files as a robot's captures would be; both give the
# same camera.json, and bad input is refused with the file named.
#   calibrate_camera_cli.sh FORESIGHT WORK_DIR
set -eu
foresight=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
"$foresight" calibrate-camera --sim --seed 2 --write-frames "$work/frames" --out "$work/sim.json" >"$work/sim.log"
grep -q "calibrated camera" "$work/sim.log" || { cat "$work/sim.log"; echo "FAIL: no calibration in simulation"; exit 1; }
"$foresight" calibrate-camera --frames "$work/frames" --points "$work/frames/points.json" --out "$work/files.json" >"$work/files.log"
cmp -s "$work/sim.json" "$work/files.json" || { echo "FAIL: calibration from the written frames differs"; exit 1; }
# A points file naming a frame that is not there: refused, the file named.
printf '{"marker0": [0.4, 0.0, 0.08], "nowhere": [0.5, 0.0, 0.08], "marker2": [0.6, 0.1, 0.08]}\n' >"$work/bad.json"
if "$foresight" calibrate-camera --frames "$work/frames" --points "$work/bad.json" --out "$work/bad-out.json" 2>"$work/bad.log"; then
  echo "FAIL: a missing frame was accepted"; exit 1
fi
grep -q "nowhere_depth.png: cannot read the depth image" "$work/bad.log" || { cat "$work/bad.log"; echo "FAIL: the missing frame is not named"; exit 1; }
echo "PASS: $(grep 'calibrated camera' "$work/sim.log")"

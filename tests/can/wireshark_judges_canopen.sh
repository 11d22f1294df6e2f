#!/bin/sh
# ctest canopen_wireshark_judge: an independent judge of our CiA 301 traffic. A recorded run
# through the controller (master and drive emulators on the in-process bus) is exported in
# candump format and read by Wireshark's CANopen dissector (tshark): every frame must be
# classified as a CANopen function (NMT, SYNC/EMCY, PDO, SDO, heartbeat) and none may be
# malformed, or our master and our emulators could share one misreading of the standard.
# Exits 77 (skipped) where tshark is absent; scripts/install-deps installs it.
#   wireshark_judges_canopen.sh FORESIGHT SCENE WORK_DIR
set -eu
[ $# -eq 3 ] || { echo "usage: wireshark_judges_canopen.sh FORESIGHT SCENE WORK_DIR" >&2; exit 2; }
foresight=$1 scene=$2 work=$3
if ! command -v tshark >/dev/null 2>&1; then
  echo "skipped: tshark is not installed (Debian package tshark; scripts/install-deps)"
  exit 77
fi
mkdir -p "$work"
"$foresight" run --sim --scenario "$scene" --ground-truth --iterations 40 --threads 1 --record "$work/judge.mcap" > "$work/judge-run.log"
"$foresight" log export --candump "$work/judge.mcap" --out "$work/judge.log"
frames=$(wc -l < "$work/judge.log")
[ "$frames" -gt 1000 ] || { echo "FAIL: only $frames frames exported"; exit 1; }
# One line per frame: its CANopen function code (empty where the dissector did not classify it).
tshark -r "$work/judge.log" -d can.subdissector,canopen -T fields -e canopen.function_code 2>/dev/null > "$work/judge-functions.txt"
read_frames=$(wc -l < "$work/judge-functions.txt")
unclassified=$(grep -c '^$' "$work/judge-functions.txt" || true)
malformed=$(tshark -r "$work/judge.log" -d can.subdissector,canopen -Y '_ws.malformed || _ws.expert.severity >= 6291456' 2>/dev/null | wc -l)
echo "tshark read $read_frames of $frames frames; unclassified $unclassified; malformed or warned $malformed"
sort "$work/judge-functions.txt" | uniq -c
[ "$read_frames" -eq "$frames" ] || { echo "FAIL: tshark read $read_frames frames, the log has $frames"; exit 1; }
[ "$unclassified" -eq 0 ] || { echo "FAIL: $unclassified frames not classified as CANopen"; exit 1; }
[ "$malformed" -eq 0 ] || { echo "FAIL: $malformed frames malformed or warned by the dissector"; exit 1; }
echo "PASS"

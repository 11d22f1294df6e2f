#!/bin/sh
# ctest rt_mcap_typescript_reader: writes tests/rt/mcap_sample_writer's sample file and reads it
# with the reference TypeScript library, @mcap/core (check_mcap.mjs). Exits 77 (skipped) where
# node or @mcap/core is absent; scripts/install-deps installs @mcap/core when npm is present.
#   check_mcap.sh MCAP_SAMPLE_WRITER OUT.mcap
set -eu
[ $# -eq 2 ] || { echo "usage: check_mcap.sh MCAP_SAMPLE_WRITER OUT.mcap" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null 2>&1; then
  echo "skipped: node is not on PATH (install nodejs and npm, then run scripts/install-deps)"
  exit 77
fi
if [ ! -d "$here/node_modules/@mcap/core" ]; then
  echo "skipped: @mcap/core is not installed in tests/mcap (run scripts/install-deps with npm on PATH)"
  exit 77
fi
"$1" "$2" > "$2.json"
node "$here/check_mcap.mjs" "$2" "$2.json"

#!/bin/sh
# cmake --install into a scratch prefix, then: the installed program runs from outside the source
# tree and finds its data under the prefix, and a tiny project builds and runs against the
# installed package config (find_package(foresight)).
# Usage: consumer.sh BUILD_DIR WORK_DIR
set -eu
build=$1 work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >"$work/install.log"

# The program, run from / so that no relative path can reach the source tree.
exe="$work/prefix/bin/foresight"
(cd / && "$exe" --version) | grep -q '^foresight [0-9]' || { echo "FAIL: installed foresight --version"; exit 1; }
(cd / && "$exe" plan --scenario "$work/prefix/share/foresight/scenarios/vft/simple/testo01.txt" --planner greedy) \
  >"$work/plan.log" 2>&1 || { cat "$work/plan.log"; echo "FAIL: installed foresight plan"; exit 1; }
grep -q "$work/prefix/share/foresight/config/push_params.yaml (install prefix)" "$work/plan.log" ||
  { cat "$work/plan.log"; echo "FAIL: the installed program did not say it loaded the prefix's push_params.yaml"; exit 1; }

# A consumer project against the installed tree only.
cmake -S "$here/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" >"$work/consumer-configure.log" 2>&1 ||
  { cat "$work/consumer-configure.log"; echo "FAIL: find_package(foresight) against the installed tree"; exit 1; }
cmake --build "$work/consumer" >"$work/consumer-build.log" 2>&1 ||
  { tail -30 "$work/consumer-build.log"; echo "FAIL: building the consumer"; exit 1; }
"$work/consumer/consumer" || { echo "FAIL: the consumer's plan"; exit 1; }
echo "PASS: installed program and find_package(foresight) consumer"

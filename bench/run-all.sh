#!/usr/bin/env bash
# make bench: run every benchmark script bench/run-*.sh with the build directory.
set -euo pipefail
build=${1:-build}
mkdir -p bench/results
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
for s in bench/run-*.sh; do
  [ -e "$s" ] || continue
  echo "== $s"
  bash "$s" "$build"
done

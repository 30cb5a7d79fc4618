#!/usr/bin/env bash
# The main job (make run): an N = 1024 packing at p = 1e-3, seed 1, its report, and the
# analyses later issues add, all written to out/.
set -euo pipefail
bin=${1:-build/bin/marginal}
out=${2:-out}
mkdir -p "$out"
echo "== marginal: N = 1024 bidisperse disks at p = 1e-3, seed 1"
"$bin" pack --n 1024 --pressure 1e-3 --seed 1 -o "$out/packing.h5"
"$bin" info "$out/packing.h5" --json > "$out/packing.json"
"$bin" export "$out/packing.h5" --format text -o "$out/packing.txt" > /dev/null
for step in scripts/main-job.d/*.sh; do
  [ -e "$step" ] || continue
  bash "$step" "$bin" "$out"
done
echo "== results in $out/"

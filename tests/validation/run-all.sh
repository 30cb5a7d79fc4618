#!/usr/bin/env bash
# make validate: long physics validations, one script per topic (validate-*.sh).
set -euo pipefail
bin=${1:-build/bin/marginal}
status=0
for s in tests/validation/validate-*.sh; do
  [ -e "$s" ] || continue
  echo "== $s"
  bash "$s" "$bin" || status=1
done
exit $status

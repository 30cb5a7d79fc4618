#!/usr/bin/env bash
# Error behaviour of the `marginal` command (issue "Errors"): for every broken input of
# tests/corpus (through info, relax and export), every impossible parameter and every
# non-convergence, the command must
#   - exit with the documented status (1 error, 2 usage, 3 not converged),
#   - print exactly one (non-empty) line on stderr, naming the file and line or the
#     parameter, and what was expected (checked against an expected fragment),
#   - print nothing on stdout,
#   - leave no output file behind: the output directory stays empty (no .tmp files).
# Usage: test_errors.sh path/to/marginal [source-dir]
set -uo pipefail
bin=$(realpath "$1")
src=$(realpath "${2:-$(dirname "$0")/../..}")
corpus=$src/tests/corpus
ref=$src/../shared/reference-data
work=$(mktemp -d "${TMPDIR:-/tmp}/marginal-test-errors.XXXXXX")
trap 'rm -rf "$work"' EXIT
out=$work/out
failures=0
checks=0

fail() {
    echo "FAIL: $*" >&2
    failures=$((failures + 1))
}

# expect STATUS FRAGMENT -- ARGS...: run `marginal ARGS` in a fresh empty $out.
expect() {
    local want=$1 fragment=$2
    shift 3
    rm -rf "$out" && mkdir -p "$out"
    checks=$((checks + 1))
    (cd "$work" && "$bin" "$@" >"$work/stdout" 2>"$work/stderr")
    local rc=$?
    local what="marginal $*"
    [ "$rc" -eq "$want" ] || fail "$what: exit status $rc, expected $want ($(head -c 300 "$work/stderr"))"
    local lines
    lines=$(wc -l <"$work/stderr")
    [ "$lines" -eq 1 ] && grep -q . "$work/stderr" ||
        fail "$what: $lines lines on stderr, expected exactly one (non-empty): $(head -c 500 "$work/stderr")"
    grep -qF -- "$fragment" "$work/stderr" || fail "$what: stderr lacks '$fragment': $(cat "$work/stderr")"
    [ ! -s "$work/stdout" ] || fail "$what: printed on stdout: $(head -c 200 "$work/stdout")"
    [ -z "$(ls -A "$out")" ] || fail "$what: left files behind: $(ls -A "$out" | tr '\n' ' ')"
}

# ---------------------------------------------------------------- the corpus
rows=0
while IFS='|' read -r file line msg; do
    case "$file" in ''|'#'*) continue ;; esac
    rows=$((rows + 1))
    path=$corpus/$file
    if [ "$line" = "-" ]; then where="$path: "; else where="$path:$line: "; fi
    expect 1 "$where$msg" -- info "$path"
    expect 1 "$where$msg" -- info "$path" --json
    expect 1 "$where$msg" -- relax "$path" -o "$out/relaxed.h5"
    expect 1 "$where$msg" -- relax "$path" --pressure 1e-3 -o "$out/relaxed.txt"
    expect 1 "$where$msg" -- export "$path" -o "$out/x.h5"
done <"$corpus/MANIFEST"
[ "$rows" -ge 60 ] || fail "only $rows corpus rows read from $corpus/MANIFEST"

# ---------------------------------------------------------------- impossible parameters
expect 1 "--n must be at least 2 (got 1)" -- pack --n 1 --phi 0.8 -o "$out/p.h5"
expect 1 "--n must be at least 2 (got 0)" -- pack --n 0 --pressure 1e-3 -o "$out/p.h5"
expect 1 "--n must be at least 2 (got -5)" -- pack --n -5 --phi 0.8 -o "$out/p.h5"
expect 1 "--phi must be positive (got 0)" -- pack --n 64 --phi 0 -o "$out/p.h5"
expect 1 "--phi must be positive (got -0.5)" -- pack --n 64 --phi -0.5 -o "$out/p.h5"
expect 1 "--pressure must be positive (got 0)" -- pack --n 64 --pressure 0 -o "$out/p.h5"
expect 1 "--pressure must be positive (got -0.001)" -- pack --n 64 --pressure -1e-3 -o "$out/p.txt"
expect 1 "give either --phi or --pressure" -- pack --n 64 -o "$out/p.h5"
expect 1 "--seed must be >= 0" -- pack --n 64 --phi 0.85 --seed -1 -o "$out/p.h5"
expect 1 "--phi-start must be in (0, 10)" -- pack --n 64 --pressure 1e-3 --phi-start 12 -o "$out/p.h5"
expect 1 "--pressure must be positive (got -1)" -- relax "$ref/packing-N64-p1e-2.txt" --pressure -1 -o "$out/r.h5"
expect 1 "relax works on packings" -- relax "$ref/triangular-8x8.txt" -o "$out/r.h5"
expect 1 "no such file" -- relax "$work/missing.txt" -o "$out/r.h5"
expect 1 "no such file" -- info "$work/missing.h5"
expect 1 "does not exist" -- relax "$ref/packing-N64-p1e-2.txt" -o "$out/no/such/dir/r.h5"
expect 1 "does not exist" -- pack --n 64 --phi 0.9 -o "$out/no/such/dir/p.txt"
expect 1 "does not exist" -- export "$ref/packing-N64-p1e-2.txt" --format xyz -o "$out/no/such/x.xyz"
expect 1 "LAMMPS export is for packings" -- export "$ref/pd-network-N128.txt" --format lammps -o "$out/x.data"
sed 's/^cell .*/cell 9.5 0 0.5 9.5/' "$ref/packing-N64-p1e-2.txt" >"$work/lower-triangular.txt"
expect 1 "upper-triangular cell" -- export "$work/lower-triangular.txt" --format lammps -o "$out/x.data"

# usage errors (CLI11): unknown verb/option, missing or malformed values, exclusive options
expect 2 "" -- frobnicate
expect 2 "" --
expect 2 "--bogus" -- pack --n 64 --phi 0.8 --bogus -o "$out/p.h5"
expect 2 "--output" -- pack --n 64 --phi 0.8
expect 2 "--output" -- relax "$ref/packing-N64-p1e-2.txt"
expect 2 "--output" -- export "$ref/packing-N64-p1e-2.txt" --format xyz
expect 2 "--n" -- pack --phi 0.8 -o "$out/p.h5"
expect 2 "--n" -- pack --n abc --phi 0.8 -o "$out/p.h5"
expect 2 "--phi" -- pack --n 64 --phi 0.8 --pressure 1e-3 -o "$out/p.h5"
expect 2 "--tol" -- pack --n 64 --phi 0.8 --tol 0 -o "$out/p.h5"
expect 2 "--tol" -- pack --n 64 --phi 0.8 --tol -1e-10 -o "$out/p.h5"
expect 2 "--max-iter" -- pack --n 64 --phi 0.8 --max-iter 0 -o "$out/p.h5"
expect 2 "--route" -- pack --n 64 --pressure 1e-3 --route sideways -o "$out/p.h5"
expect 2 "--pressure-tol" -- pack --n 64 --pressure 1e-3 --pressure-tol 0 -o "$out/p.h5"
expect 2 "--format" -- export "$ref/packing-N64-p1e-2.txt" --format pdb -o "$out/x.pdb"
expect 2 "input" -- info

# ---------------------------------------------------------------- non-convergence
expect 3 "did not converge in 10 iterations" -- pack --n 64 --phi 0.9 --max-iter 10 -o "$out/p.h5"
expect 3 "max |force|" -- pack --n 64 --phi 0.9 --no-newton --max-iter 10 -o "$out/p.txt"
expect 3 "did not converge in 10 iterations" -- pack --n 64 --phi 0.9 --fire2 --max-iter 10 -o "$out/p.h5"
expect 3 "pressure" -- pack --n 64 --pressure 1e-3 --max-iter 10 -o "$out/p.h5"
expect 3 "did not converge in 10 iterations" -- pack --n 64 --pressure 1e-3 --route steps --max-iter 10 -o "$out/p.h5"
expect 3 "did not converge in 10 iterations" -- relax "$ref/packing-N64-p1e-2.txt" --pressure 1e-1 --max-iter 10 -o "$out/r.h5"

# ---------------------------------------------------------------- output path is a directory
rm -rf "$out" && mkdir -p "$out/dir"
checks=$((checks + 1))
(cd "$work" && "$bin" export "$ref/packing-N64-p1e-2.txt" -o "$out/dir" >"$work/stdout" 2>"$work/stderr")
rc=$?
[ "$rc" -eq 1 ] || fail "export -o DIRECTORY: exit status $rc, expected 1"
[ "$(wc -l <"$work/stderr")" -eq 1 ] || fail "export -o DIRECTORY: stderr: $(cat "$work/stderr")"
[ "$(ls -A "$out")" = "dir" ] && [ -z "$(ls -A "$out/dir")" ] || fail "export -o DIRECTORY left files: $(ls -RA "$out")"

if [ "$failures" -gt 0 ]; then
    echo "test_errors: $failures of $checks checks failed" >&2
    exit 1
fi
echo "test_errors: all $checks checks passed ($rows corpus files x 5 commands, parameters, non-convergence)"

#!/usr/bin/env bash
# End to end: fixes from a user walkthrough of `pfsph analyze` (and of `run` and `check`):
#  (a) a path that does not exist: a message naming it and what was expected, exit 2, for
#      every analyze command, run, run --restart, check and export (not CLI11's "run: Path
#      does not exist").
#
# Usage (ctest does this): bash tests/cli_analyze_walkthrough_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-walkthrough "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
# expect_error LABEL TEXT... -- COMMAND...: exit 2 and every TEXT in its stderr
expect_error() {
  local label=$1 texts=() t
  shift
  while [[ $1 != -- ]]; do texts+=("$1"); shift; done
  shift
  expect_rc 2 "$label" "$@"
  for t in "${texts[@]}"; do
    grep -qF -- "$t" "$label.err" || fail "$label: expected '$t' in: $(cat "$label.err")"
  done
}

step "(a) a missing path names itself and what was expected"
RUNDIR="(expected a run directory holding snapshots.pvd, or its snapshots.pvd)"
for cmd in front sliding infiltration head-profile; do
  expect_error "missing-$cmd" "pfsph: error: no/such: no such file or directory $RUNDIR" -- "$PFSPH" analyze $cmd no/such
done
expect_error missing-ca "pfsph: error: no/such: no such file or directory (expected a snapshot .vtu, or a run directory" -- \
  "$PFSPH" analyze contact-angle no/such
expect_error missing-dp "pfsph: error: no/such.vtu: no such file (expected a snapshot .vtu)" -- \
  "$PFSPH" analyze droplet-pressure no/such.vtu
mkdir adir && : > afile.toml
expect_error dir-dp "pfsph: error: adir: is a directory (expected a snapshot .vtu)" -- "$PFSPH" analyze droplet-pressure adir
expect_error missing-vb "pfsph: error: no/such.vtu: no such file (expected a snapshot .vtu)" -- \
  "$PFSPH" analyze velocity-bands no/such.vtu --plane 0 --edges 0,1e-3
expect_error missing-ro "pfsph: error: no/such.csv: no such file (expected a particle file" -- \
  "$PFSPH" analyze roughness no/such.csv
expect_error missing-run "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" run no/such.toml --quiet
expect_error missing-check "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" check no/such.toml
expect_error dir-check "pfsph: error: adir: is a directory (expected a case file (TOML))" -- "$PFSPH" check adir
expect_error missing-export "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" export no/such.toml --out x.csv
expect_error missing-restart "pfsph: error: --restart no/such: no such directory (expected the output directory of an earlier run)" -- \
  "$PFSPH" run --restart no/such --quiet
expect_error file-restart "pfsph: error: --restart afile.toml: not a directory" -- "$PFSPH" run --restart afile.toml --quiet
! grep -q "Path does not exist\|File does not exist\|Directory does not exist" ./*.err || fail "(a) a CLI11 message is left"

echo "cli-analyze-walkthrough: ok"

#!/usr/bin/env bash
# End to end: the progress line counts the fluid particles (`fluid N`), which an inflow adds and
# a sink takes out (tests/data/e2e-inflow.toml):
#  (a) one process, on a terminal (`script`: the live line every 0.5 s): each line's count is
#      series.csv's n_fluid at that step, and the count grows with the inflow;
#  (b) 2 MPI ranks (stderr not a terminal under mpirun: the plain line every 10 s, so the run
#      lasts 13 s, --max-wall-time): the global count, that of the step or the one before (the
#      count of the last neighbour rebuild), not one rank's share.
#
# Usage (ctest does this): bash tests/cli_progress_fluid_test.sh <pfsph binary> <source dir>
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-progress-fluid "$@"
fail() { echo "FAIL: $*" >&2; exit 1; }
INFLOW="$SRC/tests/data/e2e-inflow.toml"

# check_counts LOG DIR SLACK: every progress line of LOG has `step S  fluid N`, N being DIR's
# series.csv n_fluid at step S (SLACK 1: or at S - 1); prints the counts
check_counts() {
  tr '\r' '\n' < "$1" | grep -a 'particle-steps/s  ETA' > "$1.lines" || fail "$1: no progress line: $(tail -c 300 "$1")"
  python3 - "$1.lines" "$2/series.csv" "$3" <<'PY'
import csv, re, sys
lines, series, slack = sys.argv[1], sys.argv[2], int(sys.argv[3])
n = {int(r["step"]): int(r["n_fluid"]) for r in csv.DictReader(open(series))}
counts = []
for line in open(lines):
    m = re.search(r"step (\d+)  fluid (\d+)  dt ", line)
    if not m: sys.exit(f"no 'step S  fluid N  dt' in: {line.strip()}")
    step, fluid = int(m.group(1)), int(m.group(2))
    ok = [n.get(step)] + ([n.get(step - 1)] if slack else [])
    if fluid not in ok: sys.exit(f"step {step}: progress fluid {fluid}, series.csv n_fluid {ok}: {line.strip()}")
    counts.append(fluid)
print(" ".join(map(str, counts)))
PY
}

# (a) one process, on a terminal
if command -v script > /dev/null; then
  script -qec "'$PFSPH' run '$INFLOW' --out one --threads 1 --set time.max_steps=300 --set output.series_every=1" \
    /dev/null > one.log 2>&1 || fail "(a) the run failed: $(tail -c 300 one.log)"
  counts=$(check_counts one.log one 0) || fail "(a) $counts"
  read -r -a c <<< "$counts"
  [[ ${#c[@]} -ge 1 && ${c[-1]} -gt 768 ]] || fail "(a) the count does not grow with the inflow (768 at the start): $counts"
else
  echo "(a) skipped: no 'script' command for a terminal"
fi

# (b) two ranks: the global count
if command -v mpirun > /dev/null; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  rc=0
  mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2 "$PFSPH" run "$INFLOW" --out two \
    --threads 1 --set time.max_steps=100000000 --set output.series_every=1 --set output.snapshot_every=1 \
    --max-wall-time 13 > two.out 2> two.log || rc=$?
  [[ $rc -eq 4 ]] || fail "(b) expected exit 4 (--max-wall-time), got $rc: $(tail -c 300 two.log)"
  counts=$(check_counts two.log two 1) || fail "(b) $counts"
  echo "(b) counts: $counts"
else
  echo "(b) skipped: no mpirun"
fi
echo "PASS"

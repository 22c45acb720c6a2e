#!/usr/bin/env bash
# End to end: `pfsph run --max-wall-time T` stops, as a signal does, before a step that would
# end more than T after the start: a checkpoint, interrupted_state.vtu, run.json "interrupted"
# with the reason, exit 4; `--restart` then continues to the same end as a run that was never
# stopped (the same last series row). Bad durations are exit 2; a run that ends sooner
# finishes as usual.
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup wall-limit "$@"
COMMON=(--threads 1 --quiet --set output.snapshot_every=1e-3 --set output.series_every=10)

# (a) stopped by the limit: 4 s, on a run that would take minutes (1.5 s failed once in 1.6 s in a
# fresh clone's make test beside the MPI test, output not kept; the likeliest cause a start of
# 1.5 s under load, which the limit refuses as "before the first step", exit 2)
expect_rc 4 a "$PFSPH" run "$CASE" --out a "${COMMON[@]}" --set time.max_steps=1000000 --max-wall-time 4s
grep -q "the wall-time limit of 4 s (--max-wall-time)" a.err || fail "(a) message: $(cat a.err)"
[[ -f a/checkpoint.bin ]] || fail "(a) no checkpoint"
K=$(python3 - <<'PY'
import json, sys
j = json.load(open("a/run.json"))
assert j["status"] == "interrupted", j["status"]
assert "wall-time limit" in j["reason"], j["reason"]
assert j["wall_seconds"] < 4 + 1.0, j["wall_seconds"]  # (the checkpoint and the last outputs)
print(j["step"])
PY
) || fail "(a) run.json"
[[ $K -gt 0 ]] || fail "(a) stopped before the first step"
# The state at the stop: interrupted_state.vtu, unless a snapshot of the series was written at
# that very step (then the snapshot is it: the stop fell on a snapshot step, about 1 in 100)
if [[ ! -f a/interrupted_state.vtu ]]; then
  /usr/bin/python3 - a "$K" "$PFSPH_TEST_DATA" <<'PY' || fail "(a) no interrupted_state.vtu, and no snapshot of step $K"
import glob, sys
sys.path.insert(0, sys.argv[3])
from vtu_reader import read_vtu
last = sorted(glob.glob(sys.argv[1] + "/snapshots/snap_*.vtu"))[-1]
_, _, step, _ = read_vtu(last, sys.exit)
sys.exit(0 if step == int(sys.argv[2]) else f"last snapshot {last} is of step {step}")
PY
fi

# (b) continued without the limit to step K + 40: the last row is that of a run never stopped
M=$((K + 40))
expect_rc 0 b "$PFSPH" run --restart a "${COMMON[@]}" --set time.max_steps=$M
expect_rc 0 c "$PFSPH" run "$CASE" --out c "${COMMON[@]}" --set time.max_steps=$M
[[ "$(tail -1 a/series.csv)" == "$(tail -1 c/series.csv)" ]] ||
  fail "(b) the continued run's last row differs from the uninterrupted run's:
$(tail -1 a/series.csv)
$(tail -1 c/series.csv)"

# (c) a run that ends before the limit finishes
expect_rc 0 d "$PFSPH" run "$CASE" --out d "${COMMON[@]}" --set time.max_steps=20 --max-wall-time 1h
python3 -c "import json,sys; sys.exit(json.load(open('d/run.json'))['status'] != 'finished')" || fail "(c) not finished"

# (c') a limit its start alone uses up: exit 2 (a resubmitted job would never get further)
expect_rc 2 short "$PFSPH" run "$CASE" --out short "${COMMON[@]}" --set time.max_steps=100 --max-wall-time 0.000001
grep -q "was reached before this run's first step" short.err || fail "(c') message: $(cat short.err)"
python3 -c "import json,sys; sys.exit(json.load(open('short/run.json'))['status'] != 'failed')" || fail "(c') run.json"

# (d) bad durations
for bad in 0 -5 abc 5x 1e400 nan 0x10 1e306h inf 5hh; do
  expect_rc 2 "bad-$bad" "$PFSPH" run "$CASE" --out "e-$bad" "${COMMON[@]}" --max-wall-time "$bad"
  grep -q -- "--max-wall-time: expected a positive duration" "bad-$bad.err" || fail "(d) $bad: $(cat bad-$bad.err)"
  [[ ! -e "e-$bad" ]] || fail "(d) $bad: the run started"
done
echo "PASS"

#!/usr/bin/env bash
# End to end: what happens to a run directory around the run in it.
#  (a) a second process into a directory in use (restart, or a new run with --force) is
#      refused (exit 2, "another pfsph process"), and the running run finishes unharmed;
#  (b) a restart that fails (a damaged snapshots.pvd) leaves overrides.txt and series.csv as
#      they were, so its --set values do not reach a later plain restart;
#  (c) --out or --force with --restart is refused;
#  (d) a case that reads a particle file by a relative path restarts (the run's copy of the
#      case lies elsewhere);
#  (e) a restart that falls back to checkpoint.prev.bin keeps the damaged checkpoint.bin as
#      checkpoint.damaged.bin, and its next checkpoint does not rotate that one into
#      checkpoint.prev.bin; temp files of killed writers are removed;
#  (f) an output that cannot be written mid-run (the snapshots folder replaced by a file)
#      stops the run with exit 5, run.json "failed" with the reason, and a checkpoint of the
#      step, from which --restart continues;
#  (g) output.snapshot_every far below the time step writes a snapshot every step (it hung).
#
# Usage (ctest does this): bash tests/cli_run_dir_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-run-dir "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
COMMON=(--threads 2 --quiet)
BG_PID=
trap '[[ -n $BG_PID ]] && kill $BG_PID 2> /dev/null; e2e_cleanup' EXIT

# wait_running DIR: until DIR/run.json says "running" (the run is in its step loop)
wait_running() {
  for _ in $(seq 1 600); do
    grep -q '"status": "running"' "$1/run.json" 2> /dev/null && return 0
    kill -0 $BG_PID 2> /dev/null || return 1
    sleep 0.05
  done
  return 1
}

# ---------------------------------------------------------------- (a) one process per directory
step "(a) a second process into a running run's directory"
expect_rc 0 first "$PFSPH" run "$CASE" --out a "${COMMON[@]}" --set time.max_steps=20
"$PFSPH" run --restart a "${COMMON[@]}" --set time.max_steps=3000 > a-long.out 2> a-long.err &
BG_PID=$!
wait_running a || fail "(a) the restarted run did not get under way: $(cat a-long.err)"
expect_rc 2 second "$PFSPH" run --restart a "${COMMON[@]}" --set time.max_steps=30
grep -q "another pfsph process is running" second.err || fail "(a) the second restart's message: $(cat second.err)"
expect_rc 2 forced "$PFSPH" run "$CASE" --out a --force "${COMMON[@]}"
grep -q "another pfsph process is running" forced.err || fail "(a) the --force run's message: $(cat forced.err)"
grep -qx "time.max_steps=30" a/overrides.txt && fail "(a) the refused restart's --set reached overrides.txt"
kill -TERM $BG_PID
rc=0
wait $BG_PID || rc=$?
BG_PID=
[[ $rc -eq 4 ]] || fail "(a) the running restart exited with $rc after SIGTERM, expected 4: $(cat a-long.err)"
# lock released: the directory can be continued again (a few steps past where SIGTERM stopped
# it: an end before its checkpoint is refused)
STOPPED=$(python3 -c "import json; print(json.load(open('a/run.json'))['step'])")
expect_rc 0 again "$PFSPH" run --restart a "${COMMON[@]}" --set time.max_steps=$((STOPPED + 5))

# ---------------------------------------------------------------- (b) a failed restart changes nothing
step "(b) a failed restart leaves the run as it was"
expect_rc 0 b0 "$PFSPH" run "$CASE" --out b "${COMMON[@]}" --set time.max_steps=30
cp b/overrides.txt b.overrides
cp b/series.csv b.series
cp b/snapshots.pvd b.pvd
echo "<VTKFile type=" > b/snapshots.pvd
expect_rc 2 b1 "$PFSPH" run --restart b "${COMMON[@]}" --set fluid.mu=5e-3 --set time.max_steps=40
cmp -s b.overrides b/overrides.txt || fail "(b) the failed restart changed overrides.txt: $(cat b/overrides.txt)"
cmp -s b.series b/series.csv || fail "(b) the failed restart changed series.csv"
cp b.pvd b/snapshots.pvd
expect_rc 0 b2 "$PFSPH" run --restart b "${COMMON[@]}"
python3 -c "import json,sys; j=json.load(open('b/run.json')); sys.exit(j['step'] != 30 or j['case']['fluid']['mu'] != 1.296e-3)" ||
  fail "(b) the plain restart after the failed one ran with the failed one's --set values"

# ---------------------------------------------------------------- (c) --out/--force with --restart
step "(c) --restart with --out or --force"
expect_rc 2 c1 "$PFSPH" run --restart b --out elsewhere "${COMMON[@]}"
grep -q -- "--out" c1.err || fail "(c) message: $(cat c1.err)"
[[ ! -e elsewhere ]] || fail "(c) --out with --restart created its directory"
expect_rc 2 c2 "$PFSPH" run --restart b --force "${COMMON[@]}"

# ---------------------------------------------------------------- (d) a relative particle file
step "(d) restart of a case with a relative particle file"
mkdir -p dcase
expect_rc 0 d-export "$PFSPH" export "$CASE" --body walls --out dcase/walls.csv
python3 - "$CASE" dcase/case.toml <<'PY'
import re, sys
text = open(sys.argv[1]).read()
# the walls body read back from walls.csv, beside the case
head, walls = text.split('name = "walls"', 1)
walls = re.sub(r'shape = "[a-z]+"', 'shape = "file"\nfile = "walls.csv"', walls, count=1)
walls = re.sub(r'\n(lo|hi|thickness|inner_lo|inner_hi) = [^\n]*', '', walls)
open(sys.argv[2], "w").write(head + 'name = "walls"' + walls)
PY
expect_rc 0 d-check "$PFSPH" check dcase/case.toml --threads 1
expect_rc 0 d0 "$PFSPH" run dcase/case.toml --out d "${COMMON[@]}" --set time.max_steps=20
expect_rc 0 d1 "$PFSPH" run --restart d "${COMMON[@]}" --set time.max_steps=30

# ---------------------------------------------------------------- (e) checkpoint fallback
step "(e) restart from checkpoint.prev.bin"
expect_rc 0 e0 "$PFSPH" run "$CASE" --out e "${COMMON[@]}" --set time.max_steps=120 --set output.checkpoint_every=50
head -c 1000 e/checkpoint.bin > e/short && mv e/short e/checkpoint.bin
cp e/checkpoint.prev.bin e.prev
touch e/checkpoint.bin.tmp.12345 e/snapshots/snap_000009.vtu.tmp.777 e/keep.tmp.notes
expect_rc 0 e1 "$PFSPH" run --restart e "${COMMON[@]}" --set time.max_steps=160
[[ -f e/checkpoint.damaged.bin ]] || fail "(e) the damaged checkpoint.bin was not kept as checkpoint.damaged.bin"
[[ $(stat -c %s e/checkpoint.damaged.bin) -eq 1000 ]] || fail "(e) checkpoint.damaged.bin is not the damaged file"
# step 150's checkpoint rotated the (good) one written at 150 or the fallback's, never the damaged one
[[ $(stat -c %s e/checkpoint.prev.bin) -gt 1000 ]] || fail "(e) the damaged checkpoint reached checkpoint.prev.bin"
[[ ! -e e/checkpoint.bin.tmp.12345 && ! -e e/snapshots/snap_000009.vtu.tmp.777 ]] ||
  fail "(e) the temp files of a killed writer are still there"
[[ -e e/keep.tmp.notes ]] || fail "(e) a file of the user's (keep.tmp.notes) was removed"

# ---------------------------------------------------------------- (f) an output that cannot be written
step "(f) a snapshot that cannot be written mid-run"
"$PFSPH" run "$CASE" --out f "${COMMON[@]}" --set time.max_steps=3000 --set output.snapshot_every=2e-4 \
  --set output.checkpoint_every=0 > f.out 2> f.err &
BG_PID=$!
wait_running f || fail "(f) the run did not get under way: $(cat f.err)"
mv f/snapshots f/snapshots.away  # (one rename: the next snapshot finds a file there)
touch f/snapshots
rc=0
wait $BG_PID || rc=$?
BG_PID=
[[ $rc -eq 5 ]] || fail "(f) exit $rc, expected 5: $(cat f.err)"
grep -q "free space" f.err || fail "(f) message: $(cat f.err)"
python3 -c "import json,sys; j=json.load(open('f/run.json')); sys.exit(j['status'] != 'failed' or 'snap_' not in j.get('reason',''))" ||
  fail "(f) run.json does not say 'failed' with the snapshot's path: $(head -c 300 f/run.json)"
[[ -f f/checkpoint.bin ]] || fail "(f) no checkpoint of the step"
rm f/snapshots && mv f/snapshots.away f/snapshots
S=$(python3 -c "import json; print(json.load(open('f/run.json'))['step'])")
expect_rc 0 f1 "$PFSPH" run --restart f "${COMMON[@]}" --set time.max_steps=$((S + 10))
python3 -c "import json,sys; j=json.load(open('f/run.json')); sys.exit(j['status'] != 'finished' or j['step'] != $S + 10)" ||
  fail "(f) the restart from the failed run's checkpoint did not run on to step $((S + 10))"

# ---------------------------------------------------------------- (g) a tiny snapshot_every
step "(g) output.snapshot_every = 1e-20"
expect_rc 0 g0 timeout 60 "$PFSPH" run "$CASE" --out g "${COMMON[@]}" --set time.max_steps=4 --set output.snapshot_every=1e-20
[[ $(ls g/snapshots | wc -l) -eq 5 ]] || fail "(g) expected 5 snapshots (steps 0-4), got $(ls g/snapshots | wc -l)"

echo "PASS: cli_run_dir"

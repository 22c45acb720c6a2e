#!/usr/bin/env bash
# End to end: outputs that cannot be written lose nothing else (the filesystem-adversity
# report). A directory in the way of a snapshot's name makes that write fail, like a full
# disk or a read-only mount would, without either:
#  (a) a snapshot that fails mid-run: exit 5, run.json "failed", a checkpoint of the step;
#      once the way is clear the restart writes that snapshot, and the run's files match an
#      uninterrupted run's byte for byte;
#  (b) the first snapshot (step 0) and (c) the last (the end) fail the same way: exit 5 and
#      "failed" (it had been exit 2 with run.json left "running" and no checkpoint);
#  (d) a finished run extended, whose extension is killed before its first checkpoint, keeps
#      the finished run's end row (run.json said "running" by then, and the row was dropped);
#  (e) --force in a directory that holds the case file itself, as case.toml (it was deleted
#      before being read); a case.toml there that is not a run's copy is not written over;
#  (f) a series.csv that cannot be started (a link into a folder that is not there): exit 5
#      too (it was exit 2, no run.json); a folder by that name, or a snapshots that is a
#      file, is refused before the build instead (exit 2, no run.json);
#  (g) on 2 ranks, run.json says failed and the step the run stopped at, also when the first
#      snapshot fails (there was no run.json at all).
#
# Usage (ctest does this): bash tests/cli_output_failure_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-output-failure "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
has() { grep -Eq -- "$2" "$1" || { cat "$1" >&2; fail "$1 does not match /$2/"; }; }
status() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['status'])" "$1/run.json"; }
same_files() {  # same_files REF DIR: series, pvd and every snapshot byte for byte
  cmp -s "$1/series.csv" "$2/series.csv" || fail "$2/series.csv differs from $1's"
  cmp -s "$1/snapshots.pvd" "$2/snapshots.pvd" || fail "$2/snapshots.pvd differs from $1's"
  local f
  for f in "$1"/snapshots/*.vtu; do
    cmp -s "$f" "$2/snapshots/$(basename "$f")" || fail "$2/snapshots/$(basename "$f") differs from $1's"
  done
  [[ $(ls "$1/snapshots" | wc -l) -eq $(ls "$2/snapshots" | wc -l) ]] || fail "$2 has another number of snapshots"
}
COMMON=(--threads 1 --quiet --set time.max_steps=120 --set output.snapshot_every=4e-4 --set output.checkpoint_every=50)

expect_rc 0 ref "$PFSPH" run "$CASE" --out ref "${COMMON[@]}"
[[ -f ref/snapshots/snap_000003.vtu ]] || fail "the reference run has no fourth snapshot"

step "(a) a snapshot that cannot be written mid-run: exit 5, and the restart writes it"
mkdir -p a/snapshots/snap_000003.vtu
expect_rc 5 a-run "$PFSPH" run "$CASE" --out a "${COMMON[@]}"
has a-run.err "an output could not be written: .*snap_000003.vtu"
has a-run.err "checkpoint.bin holds step [0-9]+; .* continue with: pfsph run --restart a"
[[ $(status a) == failed ]] || fail "(a) run.json says $(status a), not failed"
rmdir a/snapshots/snap_000003.vtu
expect_rc 0 a-restart "$PFSPH" run --restart a --threads 1 --quiet
same_files ref a

step "(b) the first snapshot fails: exit 5, run.json failed, and a clear way on"
mkdir -p b/snapshots/snap_000000.vtu
expect_rc 5 b-run "$PFSPH" run "$CASE" --out b "${COMMON[@]}"
[[ $(status b) == failed ]] || fail "(b) run.json says $(status b), not failed"
rmdir b/snapshots/snap_000000.vtu
expect_rc 0 b-restart "$PFSPH" run --restart b --threads 1 --quiet
same_files ref b

step "(c) the end's snapshot fails: exit 5 and a checkpoint of the end; the restart writes it"
END=(--threads 1 --quiet --set time.max_steps=60 --set output.snapshot_every=0 --set output.checkpoint_every=0)
expect_rc 0 c-ref "$PFSPH" run "$CASE" --out c-ref "${END[@]}"
mkdir -p c/snapshots/snap_000001.vtu
expect_rc 5 c-run "$PFSPH" run "$CASE" --out c "${END[@]}"
[[ $(status c) == failed ]] || fail "(c) run.json says $(status c), not failed"
has c-run.err "checkpoint.bin holds step 60"
rmdir c/snapshots/snap_000001.vtu
cp -r c c-extend
expect_rc 0 c-restart "$PFSPH" run --restart c --threads 1 --quiet
same_files c-ref c
# and a restart that extends the run at once writes the end's outputs first, as the finished
# run extended has them (it had dropped the end row and snapshot)
cp -r c-ref c-ref-extend
expect_rc 0 c-ref-extend-run "$PFSPH" run --restart c-ref-extend --threads 1 --quiet --set time.max_steps=90
expect_rc 0 c-extend-run "$PFSPH" run --restart c-extend --threads 1 --quiet --set time.max_steps=90
same_files c-ref-extend c-extend

step "(d) a finished run's end row outlives an extension killed before its first checkpoint"
# (60 steps: off the series_every = 25 grid; the extension is killed once run.json says running)
expect_rc 0 d-run "$PFSPH" run "$CASE" --out d --threads 1 --quiet --set time.max_steps=60 \
  --set output.series_every=25 --set output.checkpoint_every=0
grep -q "^[^,]*,60," d/series.csv || fail "(d) the finished run has no row at its end, step 60"
"$PFSPH" run --restart d --threads 1 --quiet --set time.max_steps=3000 > d-extend.out 2>&1 &
pid=$!
for _ in $(seq 600); do
  [[ -f d/run.json && $(status d 2>/dev/null || true) == running ]] && break
  sleep 0.05
done
kill -KILL $pid 2>/dev/null || true
wait $pid 2>/dev/null || true
[[ $(status d) == running ]] || fail "(d) the extension was not running when killed ($(status d))"
expect_rc 0 d-again "$PFSPH" run --restart d --threads 1 --quiet --set time.max_steps=100
grep -q "^[^,]*,60," d/series.csv || fail "(d) the restart dropped the finished run's end row (step 60)"

step "(e) --force where the case file is DIR/case.toml; a foreign case.toml is kept"
mkdir e && cp "$CASE" e/case.toml
(cd e && expect_rc 0 ../e-run "$PFSPH" run case.toml --out . --force --threads 1 --quiet --set time.max_steps=5)
cmp -s "$CASE" e/case.toml || fail "(e) --force changed or lost e/case.toml"
[[ $(status e) == finished ]] || fail "(e) the run in the case's own directory did not finish"
# a run that stopped before its run.json (killed while building) left its copy and overrides.txt
# and its lock file: its own, which a rerun of an edited case replaces
mkdir k && echo "# the copy of an earlier case" > k/case.toml && : > k/overrides.txt && : > k/.pfsph.lock
expect_rc 0 k-run "$PFSPH" run "$CASE" --out k --threads 1 --quiet --set time.max_steps=5
cmp -s "$CASE" k/case.toml || fail "(e) the earlier run's copy was not replaced"
# the same pair with no lock file beside it is no run's leftover pfsph can tell: it may be yours
mkdir kk && echo "# my own case" > kk/case.toml && echo "fluid.c=3.0" > kk/overrides.txt
expect_rc 2 kk-run "$PFSPH" run "$CASE" --out kk --threads 1 --quiet --set time.max_steps=5
has kk-run.err "^pfsph: error: --out kk: case.toml is there, and is not .* pass --force"
[[ $(cat kk/case.toml) == "# my own case" && $(cat kk/overrides.txt) == "fluid.c=3.0" && ! -e kk/.pfsph.lock ]] ||
  fail "(e) the lone pair in kk was changed: $(ls -A kk)"
expect_rc 0 kk-force "$PFSPH" run "$CASE" --out kk --threads 1 --quiet --set time.max_steps=5 --force
cmp -s "$CASE" kk/case.toml || fail "(e) --force did not replace the pair in kk"
mkdir f && echo "# my notes" > f/case.toml
expect_rc 2 f-run "$PFSPH" run "$CASE" --out f --threads 1 --quiet --set time.max_steps=5
has f-run.err "^pfsph: error: --out f: case.toml is there, and is not .* the run would write its copy of the case over it"
grep -q "my notes" f/case.toml || fail "(e) the user's f/case.toml was written over"

step "(f) series.csv that cannot be started: exit 5 and run.json failed, as for a snapshot"
# (a link to a folder that is not there: a folder by that name is refused before the build)
mkdir g && ln -s nowhere/series.csv g/series.csv
expect_rc 5 g-run "$PFSPH" run "$CASE" --out g "${COMMON[@]}"
[[ $(status g) == failed ]] || fail "(f) run.json says $(status g), not failed"

mkdir h && ln -s nowhere/series.csv h/series.csv
expect_rc 5 h-run "$PFSPH" run "$CASE" --out h --threads 1 --quiet --set time.max_steps=30 --set output.series_every=0
rm h/series.csv
expect_rc 0 h-restart "$PFSPH" run --restart h --threads 1 --quiet
[[ $(cut -d, -f2 h/series.csv | tail -n +2 | tr '\n' ' ') == "0 30 " ]] ||
  fail "(f) series_every = 0: the rows after the restart are steps $(cut -d, -f2 h/series.csv | tail -n +2 | tr '\n' ' '), not 0 and 30"

mkdir i && touch i/snapshots
expect_rc 2 i-run "$PFSPH" run "$CASE" --out i --threads 1 --quiet --set time.max_steps=5
has i-run.err "^pfsph: error: --out i: snapshots is not a directory, where the run keeps its snapshot folder"
[[ ! -e i/run.json ]] || fail "(f) a snapshots file refused the start, but run.json was written"

# a restart that changes series_every: the rows are judged at the interval they were written at
mkdir -p j/snapshots/snap_000003.vtu
expect_rc 5 j-run "$PFSPH" run "$CASE" --out j "${COMMON[@]}" --set output.series_every=7
rmdir j/snapshots/snap_000003.vtu
expect_rc 0 j-restart "$PFSPH" run --restart j --threads 1 --quiet --set output.series_every=5
if grep -q "rows in between are missing" j-restart.err; then cat j-restart.err >&2; fail "(f) a false warning of missing rows"; fi

step "(g) on 2 ranks: run.json says failed, where the run stopped, also before its first write"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(timeout 120 mpirun -np 2 --oversubscribe --bind-to none --mca mpi_yield_when_idle 1)
field() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1/run.json" "$2"; }
mkdir -p m0/snapshots/snap_000000.vtu
set +e; "${MPIRUN[@]}" "$PFSPH" run "$CASE" --out m0 "${COMMON[@]}" > m0.out 2> m0.err; rc=$?; set -e
[[ $rc -ne 0 ]] || fail "(g) a first snapshot that cannot be written ended the ranks with exit 0"
[[ -f m0/run.json && $(status m0) == failed && $(field m0 step) == 0 ]] ||
  { cat m0.err >&2; fail "(g) no run.json saying failed at step 0"; }
mkdir -p m3/snapshots/snap_000003.vtu
set +e; "${MPIRUN[@]}" "$PFSPH" run "$CASE" --out m3 "${COMMON[@]}" > m3.out 2> m3.err; rc=$?; set -e
[[ $rc -ne 0 && $(status m3) == failed ]] || fail "(g) mid-run: exit $rc, run.json $(status m3)"
stopped=$(field m3 step)
[[ $stopped -gt 0 ]] || fail "(g) run.json gives step $stopped, not where the run stopped"

echo "PASS: cli_output_failure"

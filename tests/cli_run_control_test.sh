#!/usr/bin/env bash
# End to end, run control (session 30's review findings, each failed before its fix):
# (a) a build that fails leaves a directory's own case.toml (the case being run) in place,
#     with and without --force;
# (b) SIGHUP (a closed terminal or ssh session), SIGUSR1 and SIGUSR2 (a batch system's
#     warning) stop a run like SIGTERM: a checkpoint, run.json "interrupted" naming the
#     signal, exit 4;
# (c) a closed pipe on stderr (`2>&1 | head`) does not end the run;
# (d) a restart that changes output.series_every keeps the checkpoint step's row when it lies
#     on the grid the rows were written on;
# (e) whole-number options are read in decimal (--threads 03 is 3, 1e0 is 1; 010 is not 8);
# (f) the progress ETA is that of the limit reached first (time.end or time.max_steps);
# (d') after a restart run.json's performance counts the restarted process's steps and
#      rebuilds, from performance.first_step on.
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup run-control "$@"
COMMON=(--threads 1 --set output.snapshot_every=1e-3)

# (a) DIR/case.toml is the case; its build fails (a second body overlapping the first)
mkdir ud
cat "$CASE" > ud/case.toml
printf '\n[[body]]\nname = "water2"\nkind = "fluid"\nshape = "box"\nlo = [0, 0, 0]\nhi = [1e-3, 1e-3, 1e-3]\n' >> ud/case.toml
cp ud/case.toml case.saved
expect_rc 2 a1 "$PFSPH" run ud/case.toml --out ud "${COMMON[@]}" --quiet
cmp -s ud/case.toml case.saved || fail "(a) the failed build removed or changed ud/case.toml"
expect_rc 2 a2 "$PFSPH" run ud/case.toml --out ud --force "${COMMON[@]}" --quiet
cmp -s ud/case.toml case.saved || fail "(a) the failed build with --force removed or changed ud/case.toml"
# a finished run rerun in place with --force and a --set that breaks the build
cat "$CASE" > fin.toml
expect_rc 0 a3 "$PFSPH" run fin.toml --out fin "${COMMON[@]}" --quiet --set time.max_steps=5 --set time.end=0
cp fin/case.toml fin.saved
expect_rc 2 a4 "$PFSPH" run fin/case.toml --out fin --force "${COMMON[@]}" --quiet --set 'body.water.hi=[1e-9,1e-9,1e-9]'
cmp -s fin/case.toml fin.saved || fail "(a) the failed --force build removed or changed fin/case.toml"

# (b) SIGHUP, and SIGUSR1 / SIGUSR2 (a batch system's warning before its limit: Slurm's
# --signal=USR1@T; their default action ended the run with 138 and no checkpoint)
for sig in HUP USR1 USR2; do
  "$PFSPH" run "$CASE" --out $sig "${COMMON[@]}" --quiet --set time.max_steps=100000000 --set time.end=0 \
    --set output.series_every=10 > $sig.out 2> $sig.err &
  PID=$!
  for _ in $(seq 1 200); do
    [[ -f $sig/series.csv && $(wc -l < $sig/series.csv) -ge 5 ]] && break
    sleep 0.05
  done
  kill -$sig $PID
  rc=0
  wait $PID || rc=$?
  [[ $rc -eq 4 ]] || fail "(b) SIG$sig: exit $rc, expected 4: $(cat $sig.err)"
  [[ -f $sig/checkpoint.bin ]] || fail "(b) SIG$sig: no checkpoint"
  python3 - $sig <<'PY' || fail "(b) SIG$sig: run.json"
import json, sys
j = json.load(open(sys.argv[1] + "/run.json"))
assert j["status"] == "interrupted", j["status"]
assert "SIG" + sys.argv[1] in j["reason"], j["reason"]
PY
done

# (c) stderr into a pipe that closes after 10 bytes
set +o pipefail
(rc=0; "$PFSPH" run "$CASE" --out pipe "${COMMON[@]}" --set time.max_steps=300 --set time.end=0 2>&1 || rc=$?
 echo "rc=$rc" > pipe.rc) | head -c 10 > /dev/null
set -o pipefail
[[ "$(cat pipe.rc)" == "rc=0" ]] || fail "(c) a closed pipe ended the run: $(cat pipe.rc)"
python3 -c "import json,sys; sys.exit(json.load(open('pipe/run.json'))['status'] != 'finished')" || fail "(c) not finished"

# (d) rows every 5 steps, a checkpoint at step 45 (interrupted there: a run to 45), then the
# restart with rows every 10: the row at 45 is on the old grid and stays
expect_rc 0 d1 "$PFSPH" run "$CASE" --out grid "${COMMON[@]}" --quiet --set output.series_every=5 \
  --set time.max_steps=45 --set time.end=0
expect_rc 0 d2 "$PFSPH" run --restart grid --threads 1 --quiet --set output.series_every=10 --set time.max_steps=80
python3 - <<'PY' || fail "(d) series steps"
import csv
steps = [int(r["step"]) for r in csv.DictReader(open("grid/series.csv"))]
assert 45 in steps, steps
assert steps == sorted(set(steps)), steps
assert [s for s in steps if s > 45] == [50, 60, 70, 80], steps
# run.json's performance is the restarted process's part, from its first step on
import json
p = json.load(open("grid/run.json"))["performance"]
assert p["first_step"] == 45 and p["steps"] == 35, p
assert 0 < p["neighbour_rebuilds"] <= 35, p
PY

# (e) whole numbers in decimal
for t in 03 1e0; do
  want=$((10#${t%e0}))
  expect_rc 0 "e-$t" "$PFSPH" run "$CASE" --out "thr-$t" --threads "$t" --quiet --set time.max_steps=2 --set time.end=0
  python3 -c "import json,sys; j=json.load(open('thr-$t/run.json')); sys.exit(j['threads'] != $want)" ||
    fail "(e) --threads $t: run.json threads $(python3 -c "import json; print(json.load(open('thr-$t/run.json'))['threads'])"), expected $want"
done
expect_rc 2 e-hex "$PFSPH" run "$CASE" --out thr-hex --threads 0x1 --quiet
grep -q "expected a whole number" e-hex.err || fail "(e) --threads 0x1: $(cat e-hex.err)"

# (f) time.end = 0.02 s is reached long before 1e8 steps: the ETA is seconds, not hours
# (on a terminal, `script`, the progress line comes every 0.5 s)
if command -v script > /dev/null; then
  script -qec "'$PFSPH' run '$CASE' --out eta --threads 1 --set time.end=0.02 --set time.max_steps=100000000" /dev/null \
    > f.out 2>&1 || fail "(f) the run failed: $(tail -3 f.out)"
  grep -q 'ETA' f.out || fail "(f) no progress line with an ETA: $(tail -3 f.out)"
  # (the last line, at a rate of many steps: the first may come after a step that a loaded
  # machine stalled for seconds, whose rate gives any ETA)
  if tr '\r' '\n' < f.out | grep ETA | tail -n 1 | grep -qE 'ETA [0-9]+h'; then
    fail "(f) an ETA in hours: $(tr '\r' '\n' < f.out | grep ETA | tail -n 3)"
  fi
else
  echo "(f) skipped: no 'script' command for a terminal"
fi
echo "PASS"

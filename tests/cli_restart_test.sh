#!/usr/bin/env bash
# End to end: restarts are bit-identical to uninterrupted runs.
#  (a) a run to N steps vs a run to M < N (M not a multiple of checkpoint_every) continued
#      with `pfsph run --restart DIR --set time.max_steps=N`: the checkpoints (last and
#      previous) are byte-identical, series.csv rows and snapshots agree;
#  (b) SIGTERM mid-run: exit code 4, a checkpoint, run.json status "interrupted", the state
#      at the interruption in interrupted_state.vtu (not in the snapshot series); the run
#      restarted to the same end matches the uninterrupted one byte for byte, file for file
#      (its series row at the interruption, off the series_every grid, is dropped);
#  (c) restarting a finished run again changes nothing and duplicates no output.
#
# Usage (ctest does this): bash tests/cli_restart_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-restart "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
# bad MESSAGE: a failed check that does not stop the remaining ones.
failures=0
bad() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
step() { echo "--- $*"; }

N=180           # the end of every run (not a multiple of K: see checkpoint.prev.bin)
M=75            # the first leg of (a): not a multiple of K (nor of series_every = 10)
K=50            # checkpoint_every
THREADS=2       # the same in every run: bit-identity is promised for one thread count
COMMON=(--threads "$THREADS" --quiet --set "output.checkpoint_every=$K" --set output.snapshot_every=4e-4)

# checkpoint_step FILE: the step stored in a checkpoint (layout: src/io/checkpoint.hpp).
checkpoint_step() {
  python3 - "$1" <<'PY'
import struct, sys
b = open(sys.argv[1], "rb").read()
assert b[:8] == b"PFSPHCKP", "bad magic"
n = struct.unpack_from("<Q", b, 32)[0]
v = struct.unpack_from("<I", b, 8)[0]; per = {2: 91, 3: 108}.get(v, 112)  # 3: + theta, psi, head_fixed; 4: + proximity_ratio
print(struct.unpack_from("<ddQ", b, 40 + per * n)[2])
PY
}

# compare_runs REF RESTARTED EXTRA_STEPS: every series row of REF appears, byte-identical, in
# RESTARTED, whose only other rows are at EXTRA_STEPS (where a leg ended); steps increase
# strictly. Same for snapshots: every REF snapshot time is in RESTARTED's .pvd and the two
# VTU files are byte-identical; RESTARTED's other snapshots are at the EXTRA_STEPS.
compare_runs() {
  python3 - "$@" <<'PY'
import filecmp, os, sys, xml.etree.ElementTree as ET
ref, rst, extra = sys.argv[1], sys.argv[2], {int(s) for s in sys.argv[3].split(",") if s}
def fail(m):
    print(f"FAIL: {rst} vs {ref}: {m}", file=sys.stderr); sys.exit(1)
def series(d):
    lines = open(os.path.join(d, "series.csv")).read().splitlines()
    rows = [(int(float(l.split(",")[1])), l) for l in lines[1:]]
    steps = [s for s, _ in rows]
    if steps != sorted(set(steps)): fail(f"{d}/series.csv: steps not strictly increasing: {steps}")
    return lines[0], dict(rows)
h1, a = series(ref)
h2, b = series(rst)
if h1 != h2: fail("series.csv headers differ")
for s, line in a.items():
    if s not in b: fail(f"series.csv: the restarted run has no row for step {s}")
    if b[s] != line: fail(f"series.csv: step {s} differs:\n  {ref}: {line}\n  {rst}: {b[s]}")
other = sorted(set(b) - set(a) - extra)
if other: fail(f"series.csv: rows at steps {other} that the uninterrupted run does not have")
def pvd(d):
    root = ET.parse(os.path.join(d, "snapshots.pvd")).getroot()
    ents = [(d_.get("timestep"), d_.get("file")) for d_ in root.iter("DataSet")]
    ts = [float(t) for t, _ in ents]
    if ts != sorted(set(ts)): fail(f"{d}/snapshots.pvd: timesteps not strictly increasing: {ts}")
    for _, f in ents:
        if not os.path.isfile(os.path.join(d, f)): fail(f"{d}/snapshots.pvd lists missing {f}")
    return {float(t): f for t, f in ents}
pa, pb = pvd(ref), pvd(rst)
missing = [t for t in pa if t not in pb]
if missing:
    fail(f"snapshots.pvd: the restarted run has no snapshot at t = {missing} "
         f"(uninterrupted: {sorted(pa)}; restarted: {sorted(pb)}): the snapshot schedule moved on restart")
for t, f in pa.items():
    if not filecmp.cmp(os.path.join(ref, f), os.path.join(rst, pb[t]), shallow=False):
        fail(f"snapshot at t = {t}: {ref}/{f} and {rst}/{pb[t]} differ")
extra_times = {float(b[s].split(",")[0]) for s in extra if s in b}
other = sorted(t for t in pb if t not in pa and t not in extra_times)
if other: fail(f"snapshots.pvd: snapshots at t = {other} that the uninterrupted run does not have")
PY
}

# ---------------------------------------------------------------- reference: straight to N
step "uninterrupted run to step $N"
expect_rc 0 ref "$PFSPH" run "$CASE" --out ref "${COMMON[@]}" --set time.max_steps=$N
[[ $(checkpoint_step ref/checkpoint.bin) -eq $N ]] || fail "ref/checkpoint.bin is not at step $N"
[[ $(checkpoint_step ref/checkpoint.prev.bin) -eq $(((N - 1) / K * K)) ]] ||
  fail "ref/checkpoint.prev.bin is not at step $(((N - 1) / K * K))"

# ---------------------------------------------------------------- (a) run to M, restart to N
step "(a) run to step $M, then --restart with --set time.max_steps=$N"
expect_rc 0 part "$PFSPH" run "$CASE" --out part "${COMMON[@]}" --set time.max_steps=$M
[[ $(checkpoint_step part/checkpoint.bin) -eq $M ]] || fail "part/checkpoint.bin is not at the end step $M"
expect_rc 0 part-restart "$PFSPH" run --restart part --threads $THREADS --quiet --set time.max_steps=$N
cmp ref/checkpoint.bin part/checkpoint.bin ||
  bad "(a) checkpoint.bin at step $N differs between the uninterrupted and the restarted run"
cmp ref/checkpoint.prev.bin part/checkpoint.prev.bin ||
  bad "(a) checkpoint.prev.bin differs between the uninterrupted and the restarted run"
python3 - part $N $M <<'PY' || fail "(a) part/run.json or part/overrides.txt is wrong after the restart"
import json, sys
d, n, m = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rj = json.load(open(f"{d}/run.json"))
assert rj["status"] == "finished", rj["status"]
assert rj["step"] == n and rj["case"]["time"]["max_steps"] == n, (rj["step"], rj["case"]["time"])
ov = open(f"{d}/overrides.txt").read().splitlines()
# the restart's --set is recorded after the first run's, so that it wins on a later restart,
# below a marker of the restart's time and step (analyses of earlier snapshots use the values above)
assert ov[-3] == f"time.max_steps={m}" and ov[-1] == f"time.max_steps={n}", ov
assert ov[-2].startswith("# restart at t = ") and f" s, step {m}: " in ov[-2], ov
PY
compare_runs ref part $M || bad "(a) the restarted run's output differs from the uninterrupted run's (above)"

# ---------------------------------------------------------------- (b) SIGTERM mid-run
step "(b) SIGTERM mid-run, then --restart"
"$PFSPH" run "$CASE" --out intr "${COMMON[@]}" --set time.max_steps=$N > intr.out 2> intr.err &
BG_PID=$!
# wait until the run is under way (the step-0 row plus two more), then interrupt it
for _ in $(seq 1 600); do
  if [[ -f intr/series.csv && $(wc -l < intr/series.csv) -ge 4 ]]; then break; fi
  kill -0 $BG_PID 2> /dev/null || break
  sleep 0.05
done
kill -0 $BG_PID 2> /dev/null || fail "(b) the run ended before it could be interrupted: $(cat intr.err)"
[[ -f intr/series.csv && $(wc -l < intr/series.csv) -ge 4 ]] || fail "(b) the run wrote no series rows within 30 s"
kill -TERM $BG_PID
rc=0
wait $BG_PID || rc=$?
BG_PID=
[[ $rc -eq 4 ]] || { cat intr.err >&2; fail "(b) the interrupted run exited with $rc, expected 4"; }
grep -q -- "--restart intr" intr.err || { cat intr.err >&2; fail "(b) no 'continue with: pfsph run --restart intr' hint"; }
[[ -f intr/checkpoint.bin ]] || fail "(b) no checkpoint.bin after the interruption"
S=$(checkpoint_step intr/checkpoint.bin)
[[ $S -gt 0 && $S -lt $N ]] || fail "(b) the interrupted run's checkpoint is at step $S, expected 0 < step < $N"
echo "interrupted at step $S"
python3 - intr "$S" <<'PY' || fail "(b) intr/run.json, series.csv or snapshots.pvd does not describe the interruption"
import json, sys, xml.etree.ElementTree as ET
d, s = sys.argv[1], int(sys.argv[2])
rj = json.load(open(f"{d}/run.json"))
assert rj["status"] == "interrupted", rj["status"]
assert "15" in rj.get("reason", "") or "TERM" in rj.get("reason", ""), rj.get("reason")
assert rj["step"] == s, (rj["step"], s)
last = open(f"{d}/series.csv").read().splitlines()[-1].split(",")
assert int(float(last[1])) == s, last
ents = list(ET.parse(f"{d}/snapshots.pvd").getroot().iter("DataSet"))
if float(ents[-1].get("timestep")) != rj["time"]:  # (unless a scheduled snapshot fell on this step)
    assert float(ents[-1].get("timestep")) < rj["time"], (ents[-1].get("timestep"), rj["time"])
    import os
    assert os.path.isfile(f"{d}/interrupted_state.vtu"), "no interrupted_state.vtu"
PY
# A restart whose own --set puts it at its end (max_steps = the checkpoint's step) ends the run
# there: its --set is recorded, so the next restart finds the case it was written with (it had
# been left out as "no effect", and that restart was refused as an edited case)
cp -r intr intr-end
expect_rc 0 intr-end-set "$PFSPH" run --restart intr-end --threads $THREADS --quiet --set time.max_steps=$S
grep -qx "time.max_steps=$S" intr-end/overrides.txt || bad "(b) the ending --set is not in overrides.txt: $(cat intr-end/overrides.txt)"
expect_rc 0 intr-end-again "$PFSPH" run --restart intr-end --threads $THREADS --quiet
rm -rf intr-end
expect_rc 0 intr-restart "$PFSPH" run --restart intr --threads $THREADS --quiet
cmp ref/checkpoint.bin intr/checkpoint.bin ||
  bad "(b) checkpoint.bin at step $N differs between the uninterrupted run and the one interrupted at step $S and restarted"
python3 -c "import json,sys; rj=json.load(open('intr/run.json')); sys.exit(rj['status'] != 'finished' or rj['step'] != $N)" ||
  fail "(b) intr/run.json is not 'finished' at step $N after the restart"
[[ ! -e intr/interrupted_state.vtu ]] || bad "(b) interrupted_state.vtu is still there after the restart ran on"
compare_runs ref intr "" || bad "(b) the interrupted and restarted run's output differs from the uninterrupted run's (above)"
diff <(cd ref/snapshots && ls) <(cd intr/snapshots && ls) > /dev/null ||
  bad "(b) the snapshot files differ in name: $(diff <(cd ref/snapshots && ls) <(cd intr/snapshots && ls) | tr '\n' ' ')"

# ---------------------------------------------------------------- (c) restart a finished run
step "(c) --restart of a finished run"
cp ref/run.json ref.runjson0
cp ref/overrides.txt ref.overrides0
cp ref/checkpoint.bin ref.ckp
cp ref/series.csv ref.series
cp ref/snapshots.pvd ref.pvd
expect_rc 0 ref-again "$PFSPH" run --restart ref --threads $THREADS --quiet
cmp -s ref.ckp ref/checkpoint.bin || bad "(c) restarting a finished run changed checkpoint.bin"
cmp -s ref.series ref/series.csv ||
  bad "(c) restarting a finished run changed series.csv: $(diff ref.series ref/series.csv | cut -c1-120 | tr '\n' ' ')"
cmp -s ref.pvd ref/snapshots.pvd ||
  bad "(c) restarting a finished run changed snapshots.pvd: $(diff ref.pvd ref/snapshots.pvd | tr -s ' ' | tr '\n' ' ')"
expect_rc 0 ref-again-loud "$PFSPH" run --restart ref --threads $THREADS
grep -q "is already at its end" ref-again-loud.err ||
  bad "(c) restarting a finished run does not say that there is nothing to run: $(cat ref-again-loud.err)"
! grep -q "finished: .* particle-steps/s" ref-again-loud.err ||
  bad "(c) a restart that ran nothing printed a rate: $(cat ref-again-loud.err)"
# (its --set values took no effect and are not recorded; run.json keeps the run's record: its
# wall time and rates had been replaced by those of the restart's 0 steps)
expect_rc 0 ref-again-set "$PFSPH" run --restart ref --threads $THREADS --quiet --set time.end=$(python3 -c "import json; print(json.load(open('ref/run.json'))['case']['time']['end'])") --set output.series_every=7
cmp -s ref.overrides0 ref/overrides.txt ||
  bad "(c) a restart at its end recorded its --set values: $(diff ref.overrides0 ref/overrides.txt | tr '\n' ' ')"
cmp -s ref.runjson0 ref/run.json || bad "(c) a restart at its end rewrote run.json"

# ---------------------------------------------------------------- (d) keys a restart cannot change
# The checkpoint holds the particles: a --set of the spacing, a body, the domain's periodicity or
# the seed on a restart is refused (exit 2, the key named), and leaves the run as it was; the
# same value again, or a fluid parameter, is accepted.
step "(d) --restart refuses --set of what built the particles"
cp ref/overrides.txt ref.overrides
cp ref/run.json ref.runjson
for s in particles.dx=1e-4 body.water.velocity=[0.0,0.0,0.0] domain.periodic=[true,false,false] run.seed=9; do
  key=${s%%=*}
  expect_rc 2 "fixed-$key" "$PFSPH" run --restart ref --threads $THREADS --quiet --set "$s"
  want=$key; [[ $key == body.* ]] && want=body.water
  grep -qF "'$want' cannot change on a restart" "fixed-$key.err" ||
    bad "(d) --set $s: the message does not name '$want': $(cat "fixed-$key.err")"
  cmp -s ref.overrides ref/overrides.txt || bad "(d) the refused --set $s changed ref/overrides.txt"
  cmp -s ref.runjson ref/run.json || bad "(d) the refused --set $s changed ref/run.json"
done
expect_rc 0 same-dx "$PFSPH" run --restart ref --threads $THREADS --quiet --set particles.dx=2.0e-4 --set fluid.c=2.6
# --set values are judged together: time.end = 0 is valid beside its time.max_steps, in
# either order (alone it was refused), and a skin wider than the checkpoint's is taken (the
# neighbour structure is rebuilt for it; it had failed on the checkpoint's skin).
cp -r ref ref-more
expect_rc 0 end-then-steps "$PFSPH" run --restart ref-more --threads $THREADS --quiet --set time.end=0 \
  --set time.max_steps=$((N + 10))
expect_rc 0 skin-wider "$PFSPH" run --restart ref-more --threads $THREADS --quiet --set run.skin=0.2 \
  --set time.max_steps=$((N + 20))
grep -q "^[^,]*,$((N + 20))," ref-more/series.csv || bad "(d) the restart with a wider skin did not reach step $((N + 20))"
# A case value an older version accepted and this one refuses (richards_dt_safety above 1)
# does not lock the run: a --set mends it; without one the message names the key.
cp -r ref ref-old
printf '\n[physics]\nrichards_dt_safety = 2.0\n' >> ref-old/case.toml
if grep -q '^\[physics\]' "$CASE"; then bad "(d) the test case has a [physics] table: the appended one would clash"; fi
expect_rc 2 old-value "$PFSPH" run --restart ref-old --threads $THREADS --quiet --set time.max_steps=$((N + 10))
grep -q "richards_dt_safety.*expected at most 1" old-value.err || bad "(d) old value: $(cat old-value.err)"
expect_rc 0 old-value-mended "$PFSPH" run --restart ref-old --threads $THREADS --quiet \
  --set physics.richards_dt_safety=0.5 --set time.max_steps=$((N + 10))

# The end's checkpoint on a checkpoint step is written once: checkpoint.prev.bin keeps the one
# before (it had been rewritten as a second copy of the end's).
expect_rc 0 on-grid "$PFSPH" run "$CASE" --out on-grid "${COMMON[@]}" --set time.max_steps=100
[[ $(checkpoint_step on-grid/checkpoint.bin) == 100 && $(checkpoint_step on-grid/checkpoint.prev.bin) == 50 ]] ||
  bad "(d) checkpoints at an end on the checkpoint grid: $(checkpoint_step on-grid/checkpoint.bin), $(checkpoint_step on-grid/checkpoint.prev.bin); expected 100, 50"

# A restart whose --set moves the end before the checkpoint (nothing would run, and the record
# would end earlier than the run did) is refused and leaves the run as it was; the same end
# again is a no-op, as before.
cp on-grid/overrides.txt on-grid.overrides.before
cp on-grid/run.json on-grid.run.json.before
expect_rc 2 end-before "$PFSPH" run --restart on-grid --threads $THREADS --quiet --set time.max_steps=60
grep -q "on-grid: --set time.max_steps=60: the checkpoint is at step 100, after this limit: nothing would run" end-before.err ||
  bad "(d) an end before the checkpoint: $(cat end-before.err)"
expect_rc 2 end-before-t "$PFSPH" run --restart on-grid --threads $THREADS --quiet --set time.end=1e-6
grep -q "on-grid: --set time.end=1e-6: the checkpoint is at t = .* s, after this end: nothing would run" end-before-t.err ||
  bad "(d) a time.end before the checkpoint: $(cat end-before-t.err)"
cmp -s on-grid/overrides.txt on-grid.overrides.before && cmp -s on-grid/run.json on-grid.run.json.before ||
  bad "(d) a refused restart changed overrides.txt or run.json"
expect_rc 0 end-same "$PFSPH" run --restart on-grid --threads $THREADS --quiet --set time.max_steps=100

if [[ $failures -ne 0 ]]; then
  echo "FAIL: cli_restart: $failures check(s) failed" >&2
  exit 1
fi
echo "PASS: cli_restart"

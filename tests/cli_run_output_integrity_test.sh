#!/usr/bin/env bash
# End to end, what a run leaves behind stays intact (session 31's review findings, each failed
# before its fix):
# (a) --force over an earlier run whose new case fails to build keeps the earlier run's files
#     (they are set aside until the new case is built, then removed);
# (b) a restart refuses a damaged snapshots.pvd (cut short, an entry missing or out of order, a
#     snapshot of a passed time that the list leaves out) instead of writing over snapshots;
# (c) a restart refuses a case.toml edited since the checkpoint (it would re-label the run's
#     history), and names the --set that makes the change; that --set is accepted;
# (d) damaged series.csv lines are set aside in series.csv.damaged, with a warning, not
#     dropped silently;
# (e) a finished run whose run.json cannot be written at the end exits 5 (an output failed),
#     not 2, and a restart then writes it;
# (f) a finished restart that ends before an earlier part of the run had got moves that part's
#     later snapshots to snapshots/superseded/.
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup output-integrity "$@"
COMMON=(--threads 1 --quiet --set output.snapshot_every=2e-3 --set output.checkpoint_every=20)

# (a)
expect_rc 0 a1 "$PFSPH" run "$CASE" --out fa "${COMMON[@]}" --set time.max_steps=60
( cd fa && find . -type f ! -name '.pfsph.lock' | sort | xargs md5sum ) > fa.sums
expect_rc 2 a2 "$PFSPH" run "$CASE" --out fa --force "${COMMON[@]}" --set 'body.water.hi=[1e-9,1e-9,1e-9]'
( cd fa && md5sum -c --quiet ../fa.sums ) || fail "(a) the failed --force build changed the earlier run's files"
[[ ! -e fa/.pfsph-replaced ]] || fail "(a) the set-aside folder stayed after the failed build"
expect_rc 0 a3 "$PFSPH" run "$CASE" --out fa --force "${COMMON[@]}" --set time.max_steps=20
[[ ! -e fa/.pfsph-replaced ]] || fail "(a) the set-aside folder stayed after the new run"
[[ ! -e fa/snapshots/snap_000002.vtu ]] || fail "(a) --force kept the earlier run's snapshot 2"

# (b) a run of 100 steps with snapshots; its list cut, an entry removed, the last two removed
expect_rc 0 b1 "$PFSPH" run "$CASE" --out fb "${COMMON[@]}" --set time.max_steps=100 --set output.snapshot_every=1e-3
n=$(grep -c '<DataSet' fb/snapshots.pvd)
[[ $n -ge 4 ]] || fail "(b) expected at least 4 snapshots, got $n"
cp fb/snapshots.pvd pvd.orig
( cd fb && find . -type f ! -name '.pfsph.lock' | sort | xargs md5sum ) > fb.sums
head -c "$(grep -b snap_000002 pvd.orig | cut -d: -f1)" pvd.orig > fb/snapshots.pvd
expect_rc 2 b2 "$PFSPH" run --restart fb --threads 1 --quiet --set time.max_steps=140
grep -q "it ends before </Collection></VTKFile>: cut short or damaged" b2.err || fail "(b) cut list: $(cat b2.err)"
grep -v snap_000001 pvd.orig > fb/snapshots.pvd
expect_rc 2 b3 "$PFSPH" run --restart fb --threads 1 --quiet --set time.max_steps=140
grep -q "entry 2 is 'snapshots/snap_000002.vtu'.*the list is damaged or edited" b3.err || fail "(b) gap: $(cat b3.err)"
last=$(grep -o 'snap_[0-9]*' pvd.orig | tail -1); before=$(grep -o 'snap_[0-9]*' pvd.orig | tail -2 | head -1)
grep -v "$last\|$before" pvd.orig > fb/snapshots.pvd
expect_rc 2 b4 "$PFSPH" run --restart fb --threads 1 --quiet --set time.max_steps=140
grep -q "snapshots/$before.vtu holds t = .* before the checkpoint's t = .* but the list does not have it" b4.err ||
  fail "(b) left out: $(cat b4.err)"
cp pvd.orig fb/snapshots.pvd
( cd fb && md5sum -c --quiet ../fb.sums ) || fail "(b) a refused restart changed the run's files"
expect_rc 0 b5 "$PFSPH" run --restart fb --threads 1 --quiet --set time.max_steps=140
[[ $(grep -c '<DataSet' fb/snapshots.pvd) -gt $n ]] || fail "(b) the intact restart wrote no snapshot"

# (c)
expect_rc 0 c1 "$PFSPH" run "$CASE" --out fc "${COMMON[@]}" --set time.max_steps=40
cp fc/case.toml case.orig
sed -i 's/^c = 2.5/c = 3.0/' fc/case.toml
expect_rc 2 c2 "$PFSPH" run --restart fc --threads 1 --quiet --set time.max_steps=60
grep -q "'fluid.c' is 3.0, but the run that wrote the checkpoint (t = .*) had 2.5: the run's case was edited" c2.err ||
  fail "(c) edit: $(cat c2.err)"
grep -q "pfsph run --restart fc --set fluid.c=3.0" c2.err || fail "(c) no --set named: $(cat c2.err)"
cp case.orig fc/case.toml
expect_rc 0 c3 "$PFSPH" run --restart fc --threads 1 --quiet --set time.max_steps=60 --set fluid.c=3.0
grep -q '^# restart at t = .* step 40' fc/overrides.txt || fail "(c) no restart marker: $(cat fc/overrides.txt)"
expect_rc 0 c4 "$PFSPH" run --restart fc --threads 1 --quiet --set time.max_steps=80

# (d)
expect_rc 0 d1 "$PFSPH" run "$CASE" --out fd "${COMMON[@]}" --set time.max_steps=40
damaged=$(sed -n 3p fd/series.csv | sed 's/,/;/')
sed -i '3s/,/;/' fd/series.csv
expect_rc 0 d2 "$PFSPH" run --restart fd --threads 1 --set time.max_steps=60
grep -q "fd/series.csv had 1 damaged line (not rows of its columns): left out of it, kept in fd/series.csv.damaged" d2.err ||
  fail "(d) no warning: $(cat d2.err)"
[[ "$(cat fd/series.csv.damaged)" == "$damaged" ]] || fail "(d) series.csv.damaged: $(cat fd/series.csv.damaged)"

# (e) run.json replaced by a folder while the run goes on: its final write fails
"$PFSPH" run "$CASE" --out fe --threads 1 --quiet --set time.max_steps=3000 --set output.checkpoint_every=0 \
  --set output.snapshot_every=1 > e1.out 2> e1.err &
PID=$!
for _ in $(seq 1 400); do [[ -f fe/run.json ]] && break; sleep 0.025; done
[[ -f fe/run.json ]] || fail "(e) no run.json at the start"
mv fe/run.json run.json.start && mkdir -p fe/run.json/x
rc=0; wait $PID || rc=$?
[[ $rc -eq 5 ]] || { cat e1.err >&2; fail "(e) exit $rc, expected 5"; }
grep -q "run.json could not be written" e1.err || fail "(e) message: $(cat e1.err)"
grep -q "checkpoint.bin holds step 3000, the run's end; .*pfsph run --restart fe" e1.err || fail "(e) next step: $(cat e1.err)"
rm -r fe/run.json
expect_rc 0 e2 "$PFSPH" run --restart fe --threads 1 --quiet
grep -q '"status": *"finished"' fe/run.json || fail "(e) the restart did not write a finished run.json"

# (f) a finished restart from an older checkpoint that ends before the earlier part had got:
# that part's later snapshots go to snapshots/superseded/ (an extension then has none of a
# passed time unlisted); --force sets them aside with the rest
expect_rc 0 f1 "$PFSPH" run "$CASE" --out ff "${COMMON[@]}" --set time.max_steps=100 --set output.snapshot_every=1e-4
n=$(grep -c '<DataSet' ff/snapshots.pvd)
rm ff/checkpoint.bin  # (the restart falls back to checkpoint.prev.bin, step 80)
expect_rc 0 f2 "$PFSPH" run --restart ff --threads 1 --quiet --set time.max_steps=90
m=$(grep -c '<DataSet' ff/snapshots.pvd)
[[ $m -lt $n ]] || fail "(f) expected fewer snapshots after the shorter restart: $m of $n"
[[ $(ls ff/snapshots/superseded | wc -l) -eq $((n - m)) ]] || fail "(f) superseded: $(ls ff/snapshots/superseded)"
[[ ! -e ff/snapshots/snap_$(printf %06d "$m").vtu ]] || fail "(f) an unlisted snapshot stayed in snapshots/"
grep -q "$((n - m)) snapshot files of an earlier part of the run, after this run's end" f2.err || fail "(f) no warning: $(cat f2.err)"
expect_rc 0 f3 "$PFSPH" run --restart ff --threads 1 --quiet --set time.max_steps=120 --set output.snapshot_every=5e-5
expect_rc 0 f4 "$PFSPH" run "$CASE" --out ff --force "${COMMON[@]}" --set time.max_steps=20
[[ ! -e ff/snapshots/superseded ]] || fail "(f) --force kept the earlier run's superseded snapshots"

echo "cli_run_output_integrity_test: OK"

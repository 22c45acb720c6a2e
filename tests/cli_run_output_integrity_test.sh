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
#     dropped silently (and run.json's warnings list it);
# (e) a finished run whose run.json cannot be written at the end exits 5 (an output failed),
#     not 2, and a restart then writes it;
# (f) a finished restart that ends before an earlier part of the run had got moves that part's
#     later snapshots to snapshots/superseded/;
# (g)-(j) from a review of (a)-(f): a case without a name restarts; an optional key added is an
#     edit; an abandoned part's snapshots at another snapshot_every are set aside, not refused;
#     snapshots/ on another file system; a set-aside left by an interrupted --force.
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
grep -q "restore the file (or the run.s own checkpoint) first; then a change is the restart.s, which overrides.txt records from this time on: pfsph run --restart fc --set fluid.c=3.0" c2.err ||
  fail "(c) no --set named: $(cat c2.err)"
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
# (and run.json lists it, as every warning the run printed: it was missing there)
python3 -c "import json, sys; sys.exit(0 if any('fd/series.csv had 1 damaged line' in w for w in json.load(open('fd/run.json'))['warnings']) else 1)" ||
  fail "(d) the warning is not in run.json's warnings: $(grep -A3 warnings fd/run.json)"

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

# (g) from a review of the above: a case without [case] name restarts (its name is the file's
# stem, case.toml's on a restart); an optional key added to case.toml is an edit too
grep -v '^name = "e2e-tiny"' "$CASE" > noname.toml
expect_rc 0 g1 "$PFSPH" run noname.toml --out fg "${COMMON[@]}" --set time.max_steps=40
expect_rc 0 g2 "$PFSPH" run --restart fg --threads 1 --quiet --set time.max_steps=60
sed -i 's/^mu = 1.296e-3/mu = { schedule = [[0.0, 1.296e-3], [1.0e-3, 5e-2]] }/' fg/case.toml
expect_rc 2 g3 "$PFSPH" run --restart fg --threads 1 --quiet --set time.max_steps=80
grep -q "'fluid.mu_schedule' is .*, but the run that wrote the checkpoint (t = .*) had not set" g3.err ||
  fail "(g) an added schedule: $(cat g3.err)"

# (h) an abandoned later part at another snapshot_every: its snapshots, of times the list
# holds, are set aside, not refused. The middle part here finishes (and sets them aside at
# its end, as in (f)); put back, they stand for those of a middle part that was killed.
expect_rc 0 h1 "$PFSPH" run "$CASE" --out fh --threads 1 --quiet --set time.max_steps=400 \
  --set output.snapshot_every=2e-4 --set output.checkpoint_every=200
rm fh/checkpoint.bin  # (the restart falls back to step 200)
expect_rc 0 h2 "$PFSPH" run --restart fh --threads 1 --quiet --set time.max_steps=420 --set output.snapshot_every=6e-4
k=$(ls fh/snapshots/superseded | wc -l)
[[ $k -gt 0 ]] || fail "(h) the finished middle part set nothing aside"
mv fh/snapshots/superseded/* fh/snapshots/ && rmdir fh/snapshots/superseded
expect_rc 0 h3 "$PFSPH" run --restart fh --threads 1 --quiet --set time.max_steps=440
grep -q "$k snapshot files of an abandoned part of the run (not in snapshots.pvd, of times it lists) moved to" h3.err ||
  fail "(h) $(cat h3.err)"

# (i) snapshots/ on another file system (a link): --force sets them aside there, and puts
# them back when the new case does not build
mkdir -p /dev/shm/pfsph-it.$$ fi && ln -s /dev/shm/pfsph-it.$$ fi/snapshots
expect_rc 0 i1 "$PFSPH" run "$CASE" --out fi "${COMMON[@]}" --set time.max_steps=60
ls fi/snapshots/ > i.before
expect_rc 2 i2 "$PFSPH" run "$CASE" --out fi --force "${COMMON[@]}" --set 'body.water.hi=[1e-9,1e-9,1e-9]'
ls fi/snapshots/ | cmp -s - i.before || fail "(i) the failed --force lost snapshots: $(ls fi/snapshots)"
[[ -f fi/run.json ]] || fail "(i) the failed --force lost run.json"
expect_rc 0 i3 "$PFSPH" run "$CASE" --out fi --force "${COMMON[@]}" --set time.max_steps=20
rm -rf /dev/shm/pfsph-it.$$

# (j) an earlier run an interrupted --force left set aside (killed in its build) is put back
# by the next run into the directory, which then finds it there
expect_rc 0 j1 "$PFSPH" run "$CASE" --out fj "${COMMON[@]}" --set time.max_steps=60
mkdir fj/.pfsph-replaced fj/snapshots/.pfsph-replaced
: > fj/.pfsph-replaced/.pfsph-set-aside && : > fj/snapshots/.pfsph-replaced/.pfsph-set-aside  # (its marker: pfsph made them)
mv fj/run.json fj/series.csv fj/checkpoint*.bin fj/snapshots.pvd fj/case.toml fj/overrides.txt fj/.pfsph-replaced/
mv fj/snapshots/snap_*.vtu fj/snapshots/.pfsph-replaced/
expect_rc 2 j2 "$PFSPH" run "$CASE" --out fj "${COMMON[@]}" --set time.max_steps=100
grep -q "the run that an interrupted --force had set aside is put back" j2.err || fail "(j) $(cat j2.err)"
grep -q "holds an earlier run (run.json)" j2.err || fail "(j) no refusal: $(cat j2.err)"
expect_rc 0 j3 "$PFSPH" run --restart fj --threads 1 --quiet --set time.max_steps=80
[[ ! -e fj/.pfsph-replaced && ! -e fj/snapshots/.pfsph-replaced ]] || fail "(j) the set-aside folders stayed"

# (k) an earlier run killed before its first checkpoint: the refusal of a new run into it
# does not send the user to --restart, which would only find no checkpoint
expect_rc 0 k1 "$PFSPH" run "$CASE" --out fk "${COMMON[@]}" --set time.max_steps=10
rm fk/checkpoint*.bin
expect_rc 2 k2 "$PFSPH" run "$CASE" --out fk "${COMMON[@]}" --set time.max_steps=10
grep -q "holds an earlier run (run.json) that left no checkpoint to continue from" k2.err || fail "(k) $(cat k2.err)"
! grep -q "continue it with" k2.err || fail "(k) sent to --restart: $(cat k2.err)"
expect_rc 2 k3 "$PFSPH" run --restart fk --threads 1 --quiet
grep -q "checkpoint" k3.err || fail "(k) the restart's refusal: $(cat k3.err)"

echo "cli_run_output_integrity_test: OK"

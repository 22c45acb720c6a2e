#!/usr/bin/env bash
# End to end: what a run directory keeps across refused commands and restart legs.
#  (a) a refused command leaves the directory exactly as it was (its tree and every file's
#      bytes): a restart refused by its outputs (series.csv of other columns, snapshots.pvd
#      unreadable) with snapshots/ gone made no snapshots/ and set no snapshot aside; a
#      --restart of a folder that is no run, a restart refused by its --set or by its
#      outputs (series.csv, snapshots.pvd) in a run directory without its lock file, and a new run into a folder of one's own that does
#      not build leave no .pfsph.lock;
#  (b) overrides.txt says what each leg ran with, each value once: the same restart command
#      given leg after leg (interrupted by --max-wall-time) records its --set values at the
#      first leg only; a leg stopped before its first step and retried from the same
#      checkpoint with another value has its line replaced, not followed; a retry back to the
#      value in force leaves no marker; a --set of a table drops the lines of its keys below
#      the same marker;
#  (c) an earlier run an interrupted --force had set aside is refused with the same message
#      as any earlier run (no "--out DIR: DIR:").
#
# Usage (ctest does this): bash tests/cli_restart_record_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-restart-record "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
COMMON=(--threads 1 --quiet)
# tree DIR: every path below DIR with its file's checksum (a refused command changes none)
tree() { (cd "$1" && find . | LC_ALL=C sort | while read -r f; do
  if [[ -f $f ]]; then echo "$f $(md5sum < "$f" | cut -c1-32)"; else echo "$f"; fi; done); }
# unchanged DIR LABEL: DIR's tree is the one saved in DIR.tree
unchanged() { diff <(cat "$1.tree") <(tree "$1") > "$1.diff" || fail "$2 changed $1: $(tr '\n' ' ' < "$1.diff")"; }

step "(a) refused commands leave the directory as it was"
expect_rc 0 base "$PFSPH" run "$CASE" --out base "${COMMON[@]}" --set time.max_steps=60
# (series.csv of other columns: refused once the snapshot list is read)
cp -r base hdr && rm -r hdr/snapshots && echo "garbage,header" > hdr/series.csv
tree hdr > hdr.tree
expect_error hdr-refused "hdr/series.csv" "differs from" -- "$PFSPH" run --restart hdr "${COMMON[@]}" --set time.max_steps=80
unchanged hdr "(a) a restart refused by series.csv"
cp -r base pvd && rm -r pvd/snapshots && echo "<VTKFile type=" > pvd/snapshots.pvd
tree pvd > pvd.tree
expect_error pvd-refused "pvd/snapshots.pvd" -- "$PFSPH" run --restart pvd "${COMMON[@]}" --set time.max_steps=80
unchanged pvd "(a) a restart refused by snapshots.pvd"
# (a snapshot of an abandoned part of the run, which a restart that goes on sets aside)
cp -r base aband && cp aband/snapshots/snap_000000.vtu aband/snapshots/snap_000007.vtu
echo "garbage,header" > aband/series.csv
tree aband > aband.tree
expect_error aband-refused "aband/series.csv" -- "$PFSPH" run --restart aband "${COMMON[@]}" --set time.max_steps=80
unchanged aband "(a) a restart refused with an abandoned snapshot there"
mkdir mine && touch mine/notes && tree mine > mine.tree
expect_error mine-refused "mine: not a pfsph run directory (no case.toml)" -- "$PFSPH" run --restart mine "${COMMON[@]}"
unchanged mine "(a) a --restart of a folder that is no run"
cp -r base nolock && rm nolock/.pfsph.lock && tree nolock > nolock.tree
expect_error nolock-refused "'particles.dx' cannot change on a restart" -- \
  "$PFSPH" run --restart nolock "${COMMON[@]}" --set particles.dx=1e-4
unchanged nolock "(a) a restart refused by its --set"
# (refused by the outputs, in a directory that had lost its lock: the lock file it made goes)
for kind in hdr pvd; do
  cp -r "$kind" "$kind-nolock" && rm "$kind-nolock/.pfsph.lock" && tree "$kind-nolock" > "$kind-nolock.tree"
  expect_error "$kind-nolock-refused" "$kind-nolock/s" -- "$PFSPH" run --restart "$kind-nolock" "${COMMON[@]}" \
    --set time.max_steps=80
  unchanged "$kind-nolock" "(a) a restart refused by its outputs without a lock file"
done
cp -r base nopvd && rm nopvd/.pfsph.lock nopvd/snapshots.pvd && tree nopvd > nopvd.tree
expect_error nopvd-refused "nopvd/snapshots.pvd is missing while snapshots/ holds" -- \
  "$PFSPH" run --restart nopvd "${COMMON[@]}" --set time.max_steps=80
unchanged nopvd "(a) a restart refused by a missing snapshots.pvd without a lock file"
mkdir own && touch own/notes && tree own > own.tree
expect_error own-refused "contains no free lattice site" -- \
  "$PFSPH" run "$CASE" --out own "${COMMON[@]}" --set 'body.water.hi=[1e-9,1e-9,1e-9]'
unchanged own "(a) a new run that does not build"

step "(b) overrides.txt across restart legs: each value once, as each leg ran"
markers() { grep -c '^# restart at t = ' "$1/overrides.txt" || true; }
values() { grep -v '^#' "$1/overrides.txt" | tr '\n' ' '; }
# The same restart command leg after leg, each interrupted by its wall-time limit (exit 4):
# the values go in once, at the first leg.
cp -r base legs
for leg in 1 2 3; do
  expect_rc 4 "legs-$leg" "$PFSPH" run --restart legs "${COMMON[@]}" --max-wall-time 2 \
    --set time.max_steps=100000 --set fluid.mu=2e-3
done
[[ $(markers legs) -eq 1 && $(values legs) == "time.max_steps=60 time.max_steps=100000 fluid.mu=2e-3 " ]] ||
  fail "(b) the same command over three legs: $(cat legs/overrides.txt)"
# A changed value is recorded at its leg, the unchanged one not again.
expect_rc 4 legs-4 "$PFSPH" run --restart legs "${COMMON[@]}" --max-wall-time 2 \
  --set time.max_steps=100000 --set fluid.mu=3e-3
[[ $(markers legs) -eq 2 && $(tail -n 2 legs/overrides.txt | head -n 1) == "# restart at t = "* &&
   $(tail -n 1 legs/overrides.txt) == "fluid.mu=3e-3" ]] ||
  fail "(b) a leg that changed one value: $(cat legs/overrides.txt)"
# Legs stopped before their first step (a limit already passed: exit 2, the checkpoint as it
# was) and retried from the same checkpoint: the retry's value replaces the failed leg's.
cp -r base retry
expect_rc 2 retry-1 "$PFSPH" run --restart retry "${COMMON[@]}" --max-wall-time 0.001 --set fluid.mu=5e-3 --set time.max_steps=90
expect_rc 2 retry-2 "$PFSPH" run --restart retry "${COMMON[@]}" --max-wall-time 0.001 --set fluid.mu=4e-3
[[ $(markers retry) -eq 1 && $(values retry) == "time.max_steps=60 time.max_steps=90 fluid.mu=4e-3 " ]] ||
  fail "(b) a retry from the same checkpoint: $(cat retry/overrides.txt)"
expect_rc 2 retry-3 "$PFSPH" run --restart retry "${COMMON[@]}" --max-wall-time 0.001 --set fluid.mu=4e-3
[[ $(markers retry) -eq 1 && $(values retry) == "time.max_steps=60 time.max_steps=90 fluid.mu=4e-3 " ]] ||
  fail "(b) a retry with the same value: $(cat retry/overrides.txt)"
# (back to the value in force before the failed legs: their line of it goes; with none of
# theirs left, so does the marker)
expect_rc 2 retry-4 "$PFSPH" run --restart retry "${COMMON[@]}" --max-wall-time 0.001 --set fluid.mu=1.296e-3
[[ $(markers retry) -eq 1 && $(values retry) == "time.max_steps=60 time.max_steps=90 " ]] ||
  fail "(b) a retry back to the value in force: $(cat retry/overrides.txt)"
cp -r base back
expect_rc 2 back-1 "$PFSPH" run --restart back "${COMMON[@]}" --max-wall-time 0.001 --set fluid.mu=5e-3 --set time.max_steps=90
# (at its end at once, exit 0: the finished run's end again)
expect_rc 0 back-2 "$PFSPH" run --restart back "${COMMON[@]}" --set fluid.mu=1.296e-3 --set time.max_steps=60
cmp -s base/overrides.txt back/overrides.txt || fail "(b) a retry back to every value in force: $(cat back/overrides.txt)"
# (a table replaces the lines of its keys below the marker; the one that ran takes them)
expect_rc 2 retry-5 "$PFSPH" run --restart retry "${COMMON[@]}" --max-wall-time 0.001 --set output.series_every=5 \
  --set time.max_steps=90
expect_rc 0 retry-6 "$PFSPH" run --restart retry "${COMMON[@]}" --set 'output={series_every=20, checkpoint_every=50}'
[[ $(markers retry) -eq 1 && $(values retry) == "time.max_steps=60 time.max_steps=90 output={series_every=20, checkpoint_every=50} " ]] ||
  fail "(b) a table after its key: $(cat retry/overrides.txt)"
grep -q '^[^,]*,90,' retry/series.csv || fail "(b) the retry did not run to step 90: $(tail -n 2 retry/series.csv)"

step "(c) the refusal of an earlier run that an interrupted --force had set aside"
expect_rc 0 fj1 "$PFSPH" run "$CASE" --out fj "${COMMON[@]}" --set time.max_steps=20
expect_rc 2 fj-plain "$PFSPH" run "$CASE" --out fj "${COMMON[@]}"
mkdir fj/.pfsph-replaced fj/snapshots/.pfsph-replaced
: > fj/.pfsph-replaced/.pfsph-set-aside && : > fj/snapshots/.pfsph-replaced/.pfsph-set-aside  # (its marker: pfsph made them)
mv fj/run.json fj/series.csv fj/checkpoint*.bin fj/snapshots.pvd fj/case.toml fj/overrides.txt fj/.pfsph-replaced/
mv fj/snapshots/snap_*.vtu fj/snapshots/.pfsph-replaced/
expect_rc 2 fj-put-back "$PFSPH" run "$CASE" --out fj "${COMMON[@]}"
err_has fj-put-back "the run that an interrupted --force had set aside is put back"
grep -F "pfsph: error:" fj-put-back.err | cmp -s - fj-plain.err ||
  fail "(c) the refusals differ: '$(cat fj-plain.err)' and '$(grep -F 'pfsph: error:' fj-put-back.err)'"

echo "PASS: cli_restart_record"

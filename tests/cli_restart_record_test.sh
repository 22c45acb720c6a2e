#!/usr/bin/env bash
# End to end: what a run directory keeps across refused commands and restart legs.
#  (a) a refused command leaves the directory exactly as it was (its tree and every file's
#      bytes): a restart refused by its outputs (series.csv of other columns, snapshots.pvd
#      unreadable) with snapshots/ gone made no snapshots/ and set no snapshot aside; a
#      --restart of a folder that is no run, a restart refused by its --set in a run
#      directory without its lock file, and a new run into a folder of one's own that does
#      not build leave no .pfsph.lock.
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
mkdir own && touch own/notes && tree own > own.tree
expect_error own-refused "contains no free lattice site" -- \
  "$PFSPH" run "$CASE" --out own "${COMMON[@]}" --set 'body.water.hi=[1e-9,1e-9,1e-9]'
unchanged own "(a) a new run that does not build"

echo "PASS: cli_restart_record"

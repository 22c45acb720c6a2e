#!/usr/bin/env bash
# End to end: a folder of the user's own named .pfsph-replaced (the name --force sets an
# earlier run aside in) is never used, restored from or deleted:
#  (a) `run --force` into a run directory holding DIR/.pfsph-replaced (or
#      DIR/snapshots/.pfsph-replaced) that pfsph did not make refuses (exit 2, naming it) and
#      moves nothing: the user's folder and the earlier run stay as they were;
#  (b) a plain run (or a restart) there does not take the folder for an interrupted --force's:
#      its files are not moved into the directory, nor the folder deleted;
#  (c) a --force whose case does not build puts the earlier run back, marker and folder gone
#      (tests/cli_run_output_integrity_test.sh (j): an interrupted one, marked, is put back).
#
# Usage (ctest does this): bash tests/cli_force_user_folder_test.sh <pfsph binary> <source dir>
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-force-user-folder "$@"
fail() { echo "FAIL: $*" >&2; exit 1; }
COMMON=(--threads 1 --quiet --set time.max_steps=3 --set time.end=0)

# (a) --force beside the user's own .pfsph-replaced
expect_rc 0 a-first "$PFSPH" run "$CASE" "${COMMON[@]}" --out d
mkdir d/.pfsph-replaced && echo "MY DATA" > d/.pfsph-replaced/notes.txt && echo "MINE" > d/.pfsph-replaced/series.csv
cp d/series.csv series.before
expect_error a-force "--out d: .pfsph-replaced is there, and pfsph did not make it" "may be yours" \
  "move it away or rename it" -- "$PFSPH" run "$CASE" "${COMMON[@]}" --out d --force
[[ $(cat d/.pfsph-replaced/notes.txt) == "MY DATA" && $(cat d/.pfsph-replaced/series.csv) == "MINE" ]] ||
  fail "(a) the user's d/.pfsph-replaced was changed: $(ls -A d/.pfsph-replaced)"
[[ $(ls -A d/.pfsph-replaced | wc -l) -eq 2 ]] || fail "(a) files were moved into the user's folder: $(ls -A d/.pfsph-replaced)"
cmp -s series.before d/series.csv || fail "(a) the earlier run's series.csv was changed"
[[ -f d/run.json && -f d/checkpoint.bin && -f d/snapshots/snap_000000.vtu ]] || fail "(a) the earlier run lost files: $(ls -A d)"
# (a link by that name is not pfsph's either)
mkdir elsewhere && echo "LINKED" > elsewhere/keep.txt
rm -rf d/.pfsph-replaced.moved && mv d/.pfsph-replaced d/.pfsph-replaced.moved && ln -s "$PWD/elsewhere" d/.pfsph-replaced
expect_error a-link "--out d: .pfsph-replaced is there, and pfsph did not make it" -- \
  "$PFSPH" run "$CASE" "${COMMON[@]}" --out d --force
[[ $(cat elsewhere/keep.txt) == "LINKED" && $(ls -A elsewhere | wc -l) -eq 1 ]] || fail "(a) the linked folder was changed"
rm d/.pfsph-replaced
# (the snapshots' one)
mkdir d/snapshots/.pfsph-replaced && echo "MY SNAP" > d/snapshots/.pfsph-replaced/snap_000000.vtu
expect_error a-snaps "--out d: snapshots/.pfsph-replaced is there, and pfsph did not make it" -- \
  "$PFSPH" run "$CASE" "${COMMON[@]}" --out d --force
[[ $(cat d/snapshots/.pfsph-replaced/snap_000000.vtu) == "MY SNAP" ]] || fail "(a) the user's snapshots/.pfsph-replaced was changed"
[[ -f d/run.json ]] || fail "(a) the earlier run's run.json went"
rm -r d/snapshots/.pfsph-replaced
# (with the folder moved away --force goes on, and leaves no set-aside folder)
expect_rc 0 a-force-ok "$PFSPH" run "$CASE" "${COMMON[@]}" --out d --force
[[ ! -e d/.pfsph-replaced && ! -e d/snapshots/.pfsph-replaced ]] || fail "(a) the set-aside folders stayed"

# (b) a new run (no run.json) and a restart beside the user's folder: it is not an interrupted --force's
mkdir e e/.pfsph-replaced && echo "MY DATA" > e/.pfsph-replaced/notes.txt && cp "$CASE" e/.pfsph-replaced/case.toml
expect_rc 0 b-new "$PFSPH" run "$CASE" "${COMMON[@]}" --out e
[[ $(cat e/.pfsph-replaced/notes.txt) == "MY DATA" && -f e/.pfsph-replaced/case.toml ]] ||
  fail "(b) the user's e/.pfsph-replaced was changed: $(ls -A e/.pfsph-replaced 2>&1)"
[[ ! -e e/notes.txt ]] || fail "(b) the user's file was moved into the run directory"
grep -q "put back" b-new.err && fail "(b) the run took the user's folder for an interrupted --force: $(cat b-new.err)"
expect_rc 0 b-restart "$PFSPH" run --restart e --threads 1 --quiet --set time.max_steps=5
[[ $(cat e/.pfsph-replaced/notes.txt) == "MY DATA" ]] || fail "(b) the restart changed the user's folder"

# (c) the folders --force makes carry its marker (a --force caught in its build: a case that
# does not build, whose set-aside is put back; the marker goes with the folder)
expect_rc 2 c-bad "$PFSPH" run "$CASE" "${COMMON[@]}" --out d --force --set 'body.water.hi=[1e-9,1e-9,1e-9]'
[[ -f d/run.json && ! -e d/.pfsph-replaced && ! -e d/.pfsph-set-aside && ! -e d/snapshots/.pfsph-set-aside ]] ||
  fail "(c) the failed --force did not put the earlier run back as it was: $(ls -A d)"
echo "PASS"

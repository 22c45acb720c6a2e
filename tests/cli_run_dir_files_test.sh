#!/usr/bin/env bash
# End to end: a new run into a directory without run.json that holds files the run writes.
#  (a) without --force it is refused (exit 2), naming the directory, the first of the files
#      and the way out (--force, another --out), and every file stays as it was (one file
#      alone, of each kind, is refused too; so is a case.toml and overrides.txt pair without
#      the lock file a run killed in its start leaves); an empty existing directory is accepted;
#  (b) with --force they are set aside and the run writes its own;
#  (c) a restart whose series.csv is empty (0 bytes) says so and what to do, not an
#      internal header mismatch; deleted, the restart goes on;
#  (d) a restart's refused time.max_steps quotes the --set in force (the last of a key);
#  (e) a restart whose run.json is missing, empty or garbage warns that it rewrites it;
#  (f) --force refuses (exit 2, naming it) a directory by the name of a run file and a
#      snapshots that is a file, and loses nothing: they were set aside and deleted with the
#      earlier run's files (even by a case that did not build);
#  (g) a new run that does not build (or whose snapshots/ cannot be made) leaves no directory
#      it made itself (nor the folders above it it made: --out a/b/c, the default out/NAME),
#      and every directory that was there before stays, with what was in it; a snapshots
#      that is a file (or a link to nothing) and a folder by a run file's name are refused
#      without --force too, exit 2, before the case is built.
#
# Usage (ctest does this): bash tests/cli_run_dir_files_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-run-dir-files "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
COMMON=(--threads 1 --quiet)
FILES=(series.csv snapshots.pvd checkpoint.bin overrides.txt snapshots/snap_000000.vtu)

# ---------------------------------------------------------------- (a) refused without --force
step "(a) run files without run.json: refused"
mkdir -p d/snapshots
for f in "${FILES[@]}"; do echo "MY DATA" > "d/$f"; done
expect_error a-refused "--out d: holds files the run would write over" "series.csv" "no run.json" \
  "pass --force" "another --out" -- "$PFSPH" run "$CASE" "${COMMON[@]}" --out d
for f in "${FILES[@]}"; do
  [[ $(cat "d/$f") == "MY DATA" ]] || fail "(a) d/$f was changed: $(head -c 80 "d/$f")"
done
[[ ! -e d/case.toml && ! -e d/run.json && ! -e d/.pfsph.lock ]] || fail "(a) the refused run wrote into d: $(ls -A d)"
for f in series.csv snapshots.pvd checkpoint.bin checkpoint.prev.bin overrides.txt interrupted_state.vtu \
  unstable_state.vtu snapshots/snap_000003.vtu; do
  rm -rf one && mkdir -p one/snapshots && echo "MY DATA" > "one/$f"
  expect_error "a-one-${f//\//_}" "--out one: holds files the run would write over ($f)" -- \
    "$PFSPH" run "$CASE" "${COMMON[@]}" --out one
  [[ $(cat "one/$f") == "MY DATA" ]] || fail "(a) one/$f was changed"
done
# (a killed start's case.toml and overrides.txt, beside its lock file, are replaced, but not
# with another run file beside them)
mkdir k && echo "# an earlier copy" > k/case.toml && : > k/overrides.txt && echo "MY DATA" > k/series.csv
: > k/.pfsph.lock
expect_error a-copies "--out k: holds files the run would write over (case.toml, series.csv)" -- \
  "$PFSPH" run "$CASE" "${COMMON[@]}" --out k
[[ $(cat k/series.csv) == "MY DATA" ]] || fail "(a) k/series.csv was changed"
# (a case.toml and an overrides.txt alone, with no lock file: not provably a run's, refused)
mkdir p && echo "# my own case" > p/case.toml && echo "fluid.c=3.0" > p/overrides.txt
expect_error a-pair "--out p: case.toml is there" "pass --force" -- "$PFSPH" run "$CASE" "${COMMON[@]}" --out p
[[ $(cat p/case.toml) == "# my own case" && $(cat p/overrides.txt) == "fluid.c=3.0" && ! -e p/.pfsph.lock ]] ||
  fail "(a) the lone pair in p was changed: $(ls -A p)"
cp "$CASE" p/case.toml
expect_error a-pair-case "--out p: holds files the run would write over (overrides.txt)" -- \
  "$PFSPH" run "$CASE" "${COMMON[@]}" --out p
[[ $(cat p/overrides.txt) == "fluid.c=3.0" ]] || fail "(a) p/overrides.txt was changed"
# (the run's own copies, as a rerun the same way of a start killed before its lock file: accepted)
echo "time.max_steps=5" > p/overrides.txt
expect_rc 0 a-pair-same "$PFSPH" run "$CASE" "${COMMON[@]}" --set time.max_steps=5 --out p
mkdir empty
expect_rc 0 a-empty "$PFSPH" run "$CASE" "${COMMON[@]}" --set time.max_steps=5 --out empty
[[ -f empty/run.json ]] || fail "(a) the run into an empty directory wrote no run.json"

# ---------------------------------------------------------------- (b) --force sets them aside
step "(b) --force replaces them"
expect_rc 0 b-force "$PFSPH" run "$CASE" "${COMMON[@]}" --set time.max_steps=5 --out d --force
grep -q '"status": "finished"' d/run.json || fail "(b) no finished run.json"
head -1 d/series.csv | grep -q '^time,step,' || fail "(b) series.csv is not the run's: $(head -1 d/series.csv)"
grep -q 'MY DATA' d/snapshots.pvd d/snapshots/snap_000000.vtu d/checkpoint.bin && fail "(b) a file set aside is still there"
[[ ! -e d/.pfsph-replaced ]] || fail "(b) the set-aside files stayed"

# ---------------------------------------------------------------- (c) an empty series.csv
step "(c) restart with an empty series.csv"
expect_rc 0 c-run "$PFSPH" run "$CASE" "${COMMON[@]}" --set time.max_steps=60 --out c
: > c/series.csv
expect_error c-empty "c/series.csv is empty" "delete it" -- "$PFSPH" run --restart c "${COMMON[@]}" \
  --set time.max_steps=80
err_lacks c-empty "SeriesWriter" "differs"
rm c/series.csv
expect_rc 0 c-deleted "$PFSPH" run --restart c "${COMMON[@]}" --set time.max_steps=80
grep -q '"status": "finished"' c/run.json || fail "(c) the restart without series.csv did not finish"

# ---------------------------------------------------------------- (d) the --set in force is quoted
step "(d) the refused max_steps quotes the value in force"
expect_error d-last "--set time.max_steps=3:" "at step 80" -- "$PFSPH" run --restart c "${COMMON[@]}" \
  --set time.max_steps=100 --set time.max_steps=3
err_lacks d-last "time.max_steps=100"

# ---------------------------------------------------------------- (e) run.json unreadable
step "(e) restart with a missing, empty or garbage run.json warns"
n=80
for kind in missing empty garbage; do
  case $kind in
    missing) rm c/run.json; what="c/run.json is missing" ;;
    empty) : > c/run.json; what="c/run.json is empty" ;;
    garbage) echo "garbage{" > c/run.json; what="c/run.json could not be read" ;;
  esac
  n=$((n + 5))
  expect_rc 0 "e-$kind" "$PFSPH" run --restart c "${COMMON[@]}" --set time.max_steps=$n
  err_has "e-$kind" "warning: $what" "writes a new one"
  grep -q '"status": "finished"' c/run.json || fail "(e) $kind: run.json not rewritten"
done

# ---------------------------------------------------------------- (f) --force and a folder
step "(f) --force refuses a folder by a run file's name"
for f in series.csv run.json checkpoint.bin overrides.txt; do
  rm -rf f && mkdir -p "f/$f" && echo "MY NOTES" > "f/$f/notes"
  echo "MY DATA" > f/snapshots.pvd
  for set in 'time.max_steps=5' 'body.walls.overlap="error"'; do  # (a case that runs, one that does not build)
    expect_error "f-${f}" "--out f: $f is a directory" "--force replaces the run's own files" -- \
      "$PFSPH" run "$CASE" "${COMMON[@]}" --set "$set" --out f --force
    err_lacks "f-${f}" "f/$f"
    [[ $(cat "f/$f/notes") == "MY NOTES" ]] || fail "(f) --force lost f/$f/notes ($set): $(ls -A f)"
    [[ $(cat f/snapshots.pvd) == "MY DATA" && ! -e f/.pfsph.lock && ! -e f/.pfsph-replaced ]] ||
      fail "(f) the refused --force changed f ($set): $(ls -A f)"
  done
done
rm -rf f && mkdir f && echo "MY DATA" > f/snapshots && echo "MY DATA" > f/series.csv
expect_error f-snapshots "--out f: snapshots is not a directory" -- \
  "$PFSPH" run "$CASE" "${COMMON[@]}" --set time.max_steps=5 --out f --force
[[ $(cat f/snapshots) == "MY DATA" && $(cat f/series.csv) == "MY DATA" && ! -e f/.pfsph.lock ]] ||
  fail "(f) the refused --force changed f: $(ls -A f)"

# ---------------------------------------------------------------- (g) a new run's directories
step "(g) a run that does not build leaves no directory it made"
NOBUILD=(--set 'body.walls.overlap="error"')
expect_rc 2 g-nested "$PFSPH" run "$CASE" "${COMMON[@]}" "${NOBUILD[@]}" --out ga/b/c
[[ ! -e ga ]] || fail "(g) --out ga/b/c left: $(find ga)"
expect_rc 2 g-slash "$PFSPH" run "$CASE" "${COMMON[@]}" "${NOBUILD[@]}" --out gs/b/
[[ ! -e gs ]] || fail "(g) --out gs/b/ left: $(find gs)"
mkdir -p gdef && (cd gdef && expect_rc 2 ../g-default "$PFSPH" run "$CASE" "${COMMON[@]}" "${NOBUILD[@]}")
[[ -z $(ls -A gdef) ]] || fail "(g) the default out/e2e-tiny left: $(find gdef)"
mkdir -p gp && echo "MY NOTES" > gp/notes
expect_rc 2 g-parent "$PFSPH" run "$CASE" "${COMMON[@]}" "${NOBUILD[@]}" --out gp/x/y
[[ $(ls -A gp) == notes && $(cat gp/notes) == "MY NOTES" ]] || fail "(g) gp was changed: $(find gp)"
mkdir ge
expect_rc 2 g-existing "$PFSPH" run "$CASE" "${COMMON[@]}" "${NOBUILD[@]}" --out ge
[[ -d ge && -z $(ls -A ge) ]] || fail "(g) the existing empty ge was removed or changed: $(ls -A ge 2>&1)"
# (a snapshots/ that cannot be made refuses the start before the build, as --force does: the
# case that does not build is not built, and the directory is left as it was)
mkdir gi && echo "MY DATA" > gi/snapshots
for set in 'time.max_steps=5' 'body.walls.overlap="error"'; do
  expect_error g-snap "--out gi: snapshots is not a directory, where the run keeps its snapshot folder" \
    "move it away, or choose another --out" -- "$PFSPH" run "$CASE" "${COMMON[@]}" --set "$set" --out gi
  err_lacks g-snap "overlap"
  [[ $(ls -A gi) == snapshots && $(cat gi/snapshots) == "MY DATA" ]] || fail "(g) the refused start left in gi: $(ls -A gi)"
done
# (so is a folder by the name of a file the run writes, without --force: before the build, not
# as an output failure (exit 5) after it; and a snapshots link that leads nowhere)
for f in series.csv checkpoint.bin run.json snapshots.pvd; do
  rm -rf gf && mkdir -p "gf/$f" && echo "MY NOTES" > "gf/$f/notes"
  expect_error "g-dir-$f" "--out gf: $f is a directory, where the run writes a file of that name" \
    "the run does not write over a directory" -- "$PFSPH" run "$CASE" "${COMMON[@]}" "${NOBUILD[@]}" --out gf
  err_lacks "g-dir-$f" "overlap"
  [[ $(ls -A gf) == "$f" && $(cat "gf/$f/notes") == "MY NOTES" ]] || fail "(g) the refused start changed gf: $(find gf)"
done
mkdir gl && ln -s nowhere gl/snapshots
expect_error g-link "--out gl: snapshots is not a directory" -- "$PFSPH" run "$CASE" "${COMMON[@]}" --out gl
[[ -L gl/snapshots && $(ls -A gl) == snapshots ]] || fail "(g) the refused start changed gl: $(ls -A gl)"
# (a run that builds keeps its directory)
expect_rc 0 g-runs "$PFSPH" run "$CASE" "${COMMON[@]}" --set time.max_steps=5 --out gr/b
[[ -f gr/b/run.json ]] || fail "(g) the run into gr/b wrote no run.json"

echo "PASS"

#!/usr/bin/env bash
# End to end: `pfsph export` writes a case's generated particles (all bodies or one) as a
# LAMMPS data, CSV or XYZ file; a case importing that file (shape = "file") builds the same
# particles (`pfsph export` of the importing case reproduces the file byte for byte); bad
# input exits 2 with a message.
#
# LAMMPS as atom style atomic (the default) or sph (--atom-style sph) reads back alike.
#
# Usage (ctest does this): bash tests/cli_export_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-export "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
FRAC="$SRC/cases/fracture-smooth-small.toml"

"$PFSPH" export "$FRAC" --out all.data > all.log || fail "export to LAMMPS exited $?"
grep -q "wrote 140000 particles (all bodies)" all.log || fail "unexpected summary: $(cat all.log)"
grep -q "^140000 atoms$" all.data || fail "all.data: no '140000 atoms' header"
grep -q "^2 atom types$" all.data || fail "all.data: no '2 atom types' header"
grep -q "^2 8e-09 # rock$" all.data || fail "all.data: Masses line for rock missing"

"$PFSPH" export "$FRAC" --body fracture --format csv --out walls.csv > walls.log
rows=$(grep -vc -e '^#' -e '^x,' walls.csv)
[[ $rows == 120000 ]] || fail "walls.csv: $rows rows, expected the 120000 wall particles"
"$PFSPH" export "$FRAC" --body water --out water.xyz > /dev/null
[[ $(head -1 water.xyz) == 20000 ]] || fail "water.xyz: count line $(head -1 water.xyz)"

# Import the exported walls and water into a copy of the case, export that again: identical.
sed -e '/^\[\[body\]\]/,$d' "$FRAC" > import.toml
cat >> import.toml <<'TOML'
[[body]]
name = "walls"
shape = "file"
file = "walls.csv"

[[body]]
name = "water"
shape = "file"
file = "water.xyz"
TOML
"$PFSPH" export import.toml --body walls --format csv --out walls2.csv > /dev/null
diff <(grep -v '^#' walls.csv) <(grep -v '^#' walls2.csv) > /dev/null || fail "walls: round trip differs"
"$PFSPH" export import.toml --format lammps --out all2.data > /dev/null
diff <(tail -n +2 all.data) <(tail -n +2 all2.data) > /dev/null || fail "all bodies: round trip differs"
"$PFSPH" check import.toml --set time.max_steps=1 > check.log 2>&1 || fail "check of the importing case: $(cat check.log)"
grep -q "20000 fluid, 120000 solid" check.log || fail "check counts: $(cat check.log)"
# check names a fracture's aperture in dx and the flux its walls carry (docs/validation.md
# section 19: no slip 0.65 dx inside each wall; 1 + 6 d/b + 6 (d/b)^2 at b = 10 dx)
"$PFSPH" check "$FRAC" --threads 1 --set time.max_steps=1 > check-frac.log 2>&1 || fail "check of $FRAC: $(cat check-frac.log)"
grep -q "^fracture 'fracture': aperture 0.002 m = 10 dx; .* carries about 1.42 times the parallel-plate flux" check-frac.log ||
  fail "check's fracture line: $(cat check-frac.log)"

# An existing file: never the case file or a particle file the case reads (not even with
# --force), any other only with --force (as run treats an earlier run).
cp "$CASE" A.toml
for force in "" --force; do
  rc=0; "$PFSPH" export A.toml --out A.toml --format csv $force 2> err.txt || rc=$?
  [[ $rc == 2 ]] || fail "--out A.toml $force: exit $rc"
  grep -q "the same file as the case file A.toml: it would be overwritten" err.txt || fail "--out A.toml: $(cat err.txt)"
  cmp -s A.toml "$CASE" || fail "--out A.toml $force: the case file was changed"
  rc=0; "$PFSPH" export import.toml --out walls.csv $force 2> err.txt || rc=$?
  [[ $rc == 2 ]] && grep -q "the same file as the particle file .*walls.csv that body 'walls' reads" err.txt \
    || fail "--out walls.csv $force: exit $rc: $(cat err.txt)"
done
echo old > exist.csv
rc=0; "$PFSPH" export A.toml --out exist.csv 2> err.txt || rc=$?
[[ $rc == 2 ]] && grep -q -- "--out exist.csv: the file exists; choose another --out, or pass --force" err.txt \
  || fail "exist.csv: exit $rc: $(cat err.txt)"
[[ $(cat exist.csv) == old ]] || fail "exist.csv was overwritten without --force"
"$PFSPH" export A.toml --out exist.csv --force > /dev/null 2>&1 || fail "exist.csv --force: exit $?"
grep -q '^x,y,z,type' exist.csv || fail "exist.csv --force: not written"

# A run's own files are refused even with --force (a restart would fall back from, or stop on,
# what export wrote); a file of another name beside them is written.
"$PFSPH" run A.toml --out arun --quiet --threads 1 --set time.max_steps=2 || fail "arun: exit $?"
for f in arun/checkpoint.bin arun/run.json arun/snapshots/snap_000000.vtu arun/checkpoint.prev.bin \
    arun/series.csv.damaged arun/snapshots/superseded/snap_000009.vtu; do
  # (also those not there yet: a restart would fall back to, or append to, what export wrote)
  if [[ -e $f ]]; then cp "$f" before.bin; else rm -f before.bin; fi
  rc=0; "$PFSPH" export A.toml --out "$f" --format csv --force 2> err.txt || rc=$?
  [[ $rc == 2 ]] && grep -q -- "--out $f: a file of the run in arun (its run.json is there): export does not write over a run's own files, even with --force" err.txt \
    || fail "--out $f --force: exit $rc: $(cat err.txt)"
  if [[ -e before.bin ]]; then cmp -s "$f" before.bin || fail "--out $f --force: the run's file was changed"
  else [[ ! -e $f ]] || fail "--out $f --force: written"; fi
done
"$PFSPH" export A.toml --out arun/geometry.csv > /dev/null 2>&1 || fail "arun/geometry.csv: exit $?"
# (through a symbolic link too: the write would replace the file it leads to)
ln -s arun/run.json link.csv
cp arun/run.json before.bin
rc=0; "$PFSPH" export A.toml --out link.csv --force 2> err.txt || rc=$?
[[ $rc == 2 ]] && grep -q -- "--out link.csv: a link to .*arun/run.json, a file of the run in" err.txt ||
  fail "--out link.csv --force: exit $rc: $(cat err.txt)"
cmp -s arun/run.json before.bin || fail "--out link.csv --force: the run's run.json was changed"

# XYZ holds no velocities: exporting moving particles as XYZ warns (the tiny case's water moves).
"$PFSPH" export A.toml --out moving.xyz > /dev/null 2> warn.txt || fail "moving.xyz: exit $?"
grep -q "warning: --out moving.xyz: 1000 of [0-9]* particles have a non-zero velocity, which XYZ cannot hold" warn.txt \
  || fail "moving.xyz: no velocity warning: $(cat warn.txt)"
"$PFSPH" export A.toml --out moving.csv > /dev/null 2> warn.txt && [[ ! -s warn.txt ]] || fail "moving.csv warned: $(cat warn.txt)"

# LAMMPS atom style sph (the thesis's LAMMPS runs): 'id type rho esph cv x y z' with rho = rho0,
# esph = 0, cv = 1; the ids, types and positions of the atomic export; pfsph imports it back
# (export sph -> import -> export sph: the same file but its title line).
"$PFSPH" export A.toml --out sph.data --atom-style sph > sph.log || fail "sph.data: exit $?"
grep -q "as lammps (atom style sph)" sph.log || fail "sph.data: summary $(cat sph.log)"
grep -q "^Atoms # sph$" sph.data || fail "sph.data: no 'Atoms # sph' line"
grep -q "^1 1 1000 0 1 [^ ]* [^ ]* [^ ]*$" sph.data || fail "sph.data: first atom: $(grep -m1 '^1 1 ' sph.data)"
"$PFSPH" export A.toml --out atomic.data > /dev/null || fail "atomic.data: exit $?"
grep -q "^Atoms # atomic$" atomic.data || fail "atomic.data: the default style is not atomic"
atoms() { awk -v nf="$2" '/^Atoms/ {a = 1; next} /^Velocities/ {a = 0} a && NF == nf' "$1"; }
[[ $(atoms sph.data 8 | wc -l) == $(grep -m1 ' atoms$' sph.data | cut -d' ' -f1) ]] || fail "sph.data: not 8 columns per atom"
diff <(atoms sph.data 8 | cut -d' ' -f1,2,6-) <(atoms atomic.data 5) > /dev/null || fail "sph.data: other atoms than atomic.data"
sed -e '/^\[\[body\]\]/,$d' A.toml > import-sph.toml
printf '[[body]]\nname = "all"\nshape = "file"\nfile = "sph.data"\n' >> import-sph.toml
"$PFSPH" export import-sph.toml --atom-style sph --out sph2.data > /dev/null || fail "sph2.data: exit $?"
diff <(tail -n +2 sph.data) <(tail -n +2 sph2.data) > /dev/null || fail "sph: export -> import -> export differs"
grep -q "^Velocities$" sph2.data || fail "sph2.data: the water's velocities were lost"
# A bad style, and a style for a format that has none: exit 2 with a message, no file.
rc=0; "$PFSPH" export A.toml --out mol.data --atom-style molecular 2> err.txt || rc=$?
[[ $rc == 2 ]] && grep -q -- "--atom-style: molecular not in {atomic,sph}" err.txt || fail "--atom-style molecular: exit $rc: $(cat err.txt)"
rc=0; "$PFSPH" export A.toml --out sph.csv --atom-style sph 2> err.txt || rc=$?
[[ $rc == 2 ]] && grep -q -- "--atom-style sph: only a LAMMPS data file has an atom style, but --out sph.csv is written as csv" err.txt \
  || fail "--atom-style with csv: exit $rc: $(cat err.txt)"
[[ ! -e mol.data && ! -e sph.csv ]] || fail "a refused --atom-style left a file"

# The case file by other names and through descriptors (all were written into): a path through
# /proc/self/cwd, stdout appended to it, /dev/fd/3 opened on it; and stdout closed is an error
# (exit 5: an output not written), not a regular file made in place of /dev/stdout; a warning about an XYZ on stderr goes to stdout.
cp A.toml A.keep
for how in proc append fd3; do
  rc=0
  case $how in
    proc) "$PFSPH" export A.toml --out /proc/self/cwd/A.toml --format csv 2> err.txt || rc=$? ;;
    append) "$PFSPH" export A.toml --out /dev/stdout --format csv >> A.toml 2> err.txt || rc=$? ;;
    fd3) "$PFSPH" export A.toml --out /dev/fd/3 --format csv 3<> A.toml 2> err.txt || rc=$? ;;
  esac
  [[ $rc == 2 ]] && grep -q "the same file as the case file A.toml" err.txt || fail "$how: exit $rc: $(cat err.txt)"
  cmp -s A.toml A.keep || fail "$how: the case file was written into"
done
rc=0; "$PFSPH" export A.toml --out /dev/stdout --format csv >&- 2> err.txt || rc=$?
[[ $rc == 5 ]] && grep -q "no such open descriptor" err.txt || fail "stdout closed: exit $rc (expected 5, an output not written): $(cat err.txt)"
"$PFSPH" export A.toml --out /dev/stderr --format xyz 2> on-stderr.xyz > stdout.txt || fail "/dev/stderr: exit $?"
[[ $(head -1 on-stderr.xyz) =~ ^[0-9]+$ ]] || fail "/dev/stderr: the XYZ does not start with its count: $(head -1 on-stderr.xyz)"
grep -q "non-zero velocity" stdout.txt || fail "/dev/stderr: the velocity warning is not on stdout"

# Bad input: exit 2 with a message.
rc=0; "$PFSPH" export "$FRAC" --body nope --out x.csv 2> err.txt || rc=$?
[[ $rc == 2 ]] || fail "--body nope: exit $rc, expected 2"
grep -q "there is no \[\[body\]\] named 'nope' (bodies: 'fracture', 'water')" err.txt || fail "--body nope: $(cat err.txt)"
rc=0; "$PFSPH" export "$FRAC" --out x.txt 2> err.txt || rc=$?
[[ $rc == 2 ]] || fail "x.txt: exit $rc"
grep -q "cannot tell the particle file format" err.txt || fail "x.txt: $(cat err.txt)"
printf 'x,y,z\n1e-4,1e-4\n' > bad.csv
sed -i 's/file = "walls.csv"/file = "bad.csv"/' import.toml
rc=0; "$PFSPH" check import.toml 2> err.txt || rc=$?
[[ $rc == 2 ]] || fail "bad.csv: exit $rc"
grep -q "bad.csv:2: expected 3 comma-separated values" err.txt || fail "bad.csv: $(cat err.txt)"
[[ ! -e x.csv && ! -e x.txt ]] || fail "a failed export left a file"
echo "cli_export_test: PASS"

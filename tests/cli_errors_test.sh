#!/usr/bin/env bash
# End to end: bad input makes `pfsph run` / `pfsph check` exit with code 2 (exactly) and one
# message naming the file, the line and the dotted key (docs/case-format.md, "Errors"); never
# a crash, and no output directory is created.
#
# Usage (ctest does this): bash tests/cli_errors_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-errors "$@"

failures=0
bad() { echo "FAIL [$1]: $2" >&2; failures=$((failures + 1)); }

# mutate NAME SED-EXPR: writes NAME.toml from the test case with one line changed; fails the
# test if the edit did not apply (the case file changed under us).
mutate() {
  sed "$2" "$CASE" > "$1.toml"
  if cmp -s "$CASE" "$1.toml"; then
    echo "FAIL: test setup: '$2' did not change $CASE" >&2
    exit 1
  fi
}
# line_of FILE REGEX: the line number of the first match (what the message must point at).
line_of() { grep -n -m1 -E "$2" "$1" | cut -d: -f1; }

# expect_bad LABEL NEEDLE... -- COMMAND...: COMMAND must exit 2, print a message containing
# every NEEDLE (fixed strings) on stderr, not crash, and leave no output directory behind.
expect_bad() {
  local label=$1
  shift
  local needles=()
  while [[ $1 != -- ]]; do needles+=("$1"); shift; done
  shift
  local out="out-$label" before=$failures
  rm -rf "$out"
  local rc=0
  "$@" > "$label.stdout" 2> "$label.stderr" || rc=$?
  local err
  err=$(cat "$label.stderr")
  if [[ $rc -ne 2 ]]; then
    bad "$label" "exit code $rc, expected 2; stderr: $err"
  fi
  if grep -Eqi 'segmentation|terminate called|core dumped|aborted|AddressSanitizer|what\(\):' "$label.stderr"; then
    bad "$label" "crashed: $err"
  fi
  [[ -n "$err" ]] || bad "$label" "no message on stderr"
  [[ $(wc -l < "$label.stderr") -le 3 ]] || bad "$label" "expected one short message, got: $err"
  local n
  for n in "${needles[@]}"; do
    grep -qF -- "$n" "$label.stderr" || bad "$label" "message does not contain '$n': $err"
  done
  [[ ! -e "$out" ]] || bad "$label" "bad input still created the output directory $out"
  [[ $failures -eq $before ]] && echo "ok   [$label] $err"
  return 0
}

run() { "$PFSPH" run "$@" --quiet --threads 1; }

# unknown key (with a suggestion)
mutate unknown-key 's/^c = 2\.5/cc = 2.5/'
L=$(line_of unknown-key.toml '^cc = ')
expect_bad unknown-key "unknown-key.toml:$L:" "unknown key 'fluid.cc'" "did you mean 'fluid.c'" -- \
  run unknown-key.toml --out out-unknown-key
expect_bad check-unknown-key "unknown-key.toml:$L:" "'fluid.cc'" -- "$PFSPH" check unknown-key.toml

# unknown table
mutate unknown-table 's/^\[gravity\]/[gravitation]/'
L=$(line_of unknown-table.toml '^\[gravitation\]')
expect_bad unknown-table "unknown-table.toml:$L:" "'gravitation'" -- run unknown-table.toml --out out-unknown-table

# wrong type
mutate wrong-type 's/^gamma = 7\.0/gamma = "seven"/'
L=$(line_of wrong-type.toml '^gamma = ')
expect_bad wrong-type "wrong-type.toml:$L:" "'fluid.gamma'" "expected a positive number" -- \
  run wrong-type.toml --out out-wrong-type
mutate wrong-type-int 's/^series_every = 10/series_every = 2.5/'
L=$(line_of wrong-type-int.toml '^series_every = ')
expect_bad wrong-type-int "wrong-type-int.toml:$L:" "'output.series_every'" "integer" -- \
  run wrong-type-int.toml --out out-wrong-type-int

# negative dx
mutate negative-dx 's/^dx = 2\.0e-4/dx = -2.0e-4/'
L=$(line_of negative-dx.toml '^dx = ')
expect_bad negative-dx "negative-dx.toml:$L:" "'particles.dx'" "positive" -- run negative-dx.toml --out out-negative-dx

# h < dx
mutate h-below-dx 's/^h = 6\.84e-4/h = 1.0e-4/'
L=$(line_of h-below-dx.toml '^h = ')
expect_bad h-below-dx "h-below-dx.toml:$L:" "'particles.h'" "h > dx" -- run h-below-dx.toml --out out-h-below-dx

# unknown material (with the list of names or a suggestion)
mutate unknown-material 's/^material = "wall"/material = "rock"/'
L=$(line_of unknown-material.toml '^material = "rock"')
expect_bad unknown-material "unknown-material.toml:$L:" "'body.walls.material'" '"rock"' -- \
  run unknown-material.toml --out out-unknown-material

# missing required key: reported at its table's header line
mutate missing-key '/^c = 2\.5/d'
L=$(line_of missing-key.toml '^\[fluid\]')
expect_bad missing-key "missing-key.toml:$L:" "'fluid.c'" "required" -- run missing-key.toml --out out-missing-key

# TOML syntax error: file, line and column
mutate syntax 's/^rho0 = 1000\.0/rho0 = = 1000.0/'
L=$(line_of syntax.toml '^rho0 = = ')
expect_bad syntax "syntax.toml:$L:" "TOML syntax error" -- run syntax.toml --out out-syntax
expect_bad check-syntax "syntax.toml:$L:" "TOML syntax error" -- "$PFSPH" check syntax.toml
# A particle file or a snapshot given where a case goes: the TOML error says what the file looks like
printf '3\nwall\nA 0 0 0\nA 1 0 0\nA 0 1 0\n' > wall.xyz
expect_bad xyz-as-case "wall.xyz:" "TOML syntax error" "named like a particle file" 'shape = "file"' -- \
  "$PFSPH" export wall.xyz --out x.csv
printf '<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid">\n' > snap.vtu
expect_bad vtu-as-case "snap.vtu:" "named like a run's snapshot" -- "$PFSPH" check snap.vtu

# --set: unknown key, bad value, bad body name, not key=value
expect_bad set-unknown-key "$CASE: --set fluid.cc=3" "unknown key 'fluid.cc'" -- \
  run "$CASE" --out out-set-unknown-key --set fluid.cc=3
expect_bad set-unknown-table "--set bogus.x=1" "'bogus'" -- run "$CASE" --out out-set-unknown-table --set bogus.x=1
expect_bad set-negative "--set fluid.c=-1" "'fluid.c'" "positive" -- run "$CASE" --out out-set-negative --set fluid.c=-1
expect_bad set-no-body "--set body.nope.radius=1" "no [[body]] named 'nope'" -- \
  run "$CASE" --out out-set-no-body --set body.nope.radius=1
expect_bad set-no-equals "--set fluid.c" "key=value" -- run "$CASE" --out out-set-no-equals --set fluid.c
expect_bad check-set "--set particles.dx=0" "'particles.dx'" -- "$PFSPH" check "$CASE" --set particles.dx=0

# a case name with a path in it (the default output directory is out/<name>)
mutate name-path 's/^name = "e2e-tiny"/name = "..\/..\/elsewhere"/'
L=$(line_of name-path.toml '^name = ')
expect_bad name-path "name-path.toml:$L:" "'case.name'" "plain name" -- run name-path.toml
[[ ! -e ../elsewhere && ! -e ../../elsewhere ]] || bad name-path "a run wrote outside out/"

# errors the build finds (here bodies that overlap) leave no output directory either
expect_bad build-overlap "'walls'" -- run "$CASE" --out out-build-overlap --set 'body.walls.overlap="error"'
# a time-dependent value written as a table without its schedule (it crashed)
expect_bad empty-schedule "'fluid.c'" "schedule" -- run "$CASE" --out out-empty-schedule --set 'fluid.c={}'
# a fluid body given a porous body's water (it was ignored)
expect_bad fluid-psi "'body.water.psi'" 'kind = "solid"' -- run "$CASE" --out out-fluid-psi --set body.water.psi=-1.0
# more lattice sites than a run can index: refused before any is visited (it counted for minutes)
expect_bad too-many-sites "'walls'" "lattice sites" "particles.dx" -- timeout 60 "$PFSPH" check "$CASE" --set particles.dx=2e-6 --set particles.h=6.84e-6
# a domain far larger than its bodies: the neighbour grid's cells would not fit (refused before
# the grid or the particles exist)
expect_bad huge-domain "e2e-tiny.toml" "cells of the neighbour search" "a domain closer to the bodies" -- timeout 60 "$PFSPH" check "$CASE" --set 'domain.hi=[2.8e-3, 2.8e-3, 1.0e4]' --set 'body.walls.hi=[2.8e-3, 2.8e-3, 2.8e-3]'
# (3.27e9 cells: more than the sorts' keys, a kind and a cell in 32 bits, can hold)
expect_bad huge-grid "e2e-tiny.toml" "needs 3.27e+09 cells" "more than the 2.15e9 a grid can index" -- timeout 60 "$PFSPH" check "$CASE" --set 'domain.hi=[2.8e-3, 2.8e-3, 1500]' --set 'body.walls.hi=[2.8e-3, 2.8e-3, 2.8e-3]'
# a time step that no run gets to its end with (c = 1e200 m/s: 1.7e201 steps), and one that
# a porous material's Richards bound makes 0 at the first step: check refuses what run stops on
expect_bad check-endless-dt "e2e-tiny.toml" "more than any run can take" "fluid.c" -- "$PFSPH" check "$CASE" --set fluid.c=1e200 --set time.end=1e-3 --set time.max_steps=0

# missing files: the case file, the restart directory, a directory that is not a run
# command-line options out of range: a plain message, not CLI11's range up to DBL_MAX
expect_bad option-threads "--threads: expected a whole number from 0 (all cores) to 1024, got -2" -- "$PFSPH" run "$CASE" --out out-option-threads --threads -2
# more threads than the OpenMP runtime starts (it crashed from 65257 on); --ranks 0
expect_bad threads-huge "--threads: expected a whole number from 0 (all cores) to 1024, got 99999" -- "$PFSPH" check "$CASE" --threads 99999
expect_bad out-empty "--out: expected a non-empty value" -- "$PFSPH" run "$CASE" --out "" --quiet
expect_bad export-out-empty "--out: expected a non-empty value" -- "$PFSPH" export "$CASE" --out ""
expect_bad ranks-zero "--ranks: expected a whole number from 1 to 65536, got 0" -- "$PFSPH" check "$CASE" --ranks 0
expect_bad option-sections "--sections: expected a whole number from 1 to 10000, got 0" -- "$PFSPH" analyze front . --sections 0
expect_bad option-core-fraction "--core-fraction: expected a number in (0, 1]" -- "$PFSPH" analyze droplet-pressure "$CASE" --core-fraction -1
expect_bad option-sliding-dx "--dx: expected a number > 0, got -1e-4" -- "$PFSPH" analyze sliding . --dx -1e-4
expect_bad option-aperture "--aperture: expected a number, got 'wide'" -- "$PFSPH" analyze front . --aperture wide

expect_bad missing-file "no-such-case.toml: no such file (expected a case file (TOML))" -- run no-such-case.toml --out out-missing-file
expect_bad check-missing-file "no-such-case.toml: no such file (expected a case file (TOML))" -- "$PFSPH" check no-such-case.toml
expect_bad restart-missing-dir "--restart no-such-run: no such directory (expected the output directory of an earlier run)" -- "$PFSPH" run --restart no-such-run --quiet
mkdir not-a-run
expect_bad restart-not-a-run "not-a-run" "case.toml" -- "$PFSPH" run --restart not-a-run --quiet
# a run directory without a checkpoint (e.g. killed -9 before the first one)
mkdir no-checkpoint && cp "$CASE" no-checkpoint/case.toml && : > no-checkpoint/overrides.txt
expect_bad restart-no-checkpoint "no-checkpoint" -- "$PFSPH" run --restart no-checkpoint --quiet
# a damaged checkpoint
mkdir bad-checkpoint && cp "$CASE" bad-checkpoint/case.toml && : > bad-checkpoint/overrides.txt
printf 'PFSPHCKP\002\000\000\000garbage' > bad-checkpoint/checkpoint.bin
expect_bad restart-bad-checkpoint "checkpoint" -- "$PFSPH" run --restart bad-checkpoint --quiet

# a run's case.toml edited after its checkpoint (dx sets the particles' mass): refused
"$PFSPH" run "$CASE" --out edited-run --quiet --threads 1 --set time.max_steps=5 > /dev/null 2>&1
sed -i 's/^dx = 2.0e-4/dx = 2.5e-4/' edited-run/case.toml
grep -q '^dx = 2.5e-4' edited-run/case.toml || bad restart-edited "test setup: the edit did not apply"
expect_bad restart-edited "'particles.dx' differs from the case that wrote the checkpoint" -- "$PFSPH" run --restart edited-run --quiet

# Memory running out inside a parallel pass (the range table's buffers, at address-space
# limits around where this 4-million-particle case's build meets it; the binary before the
# fix aborted at each) is exit 2 with a message, not an abort: an exception that leaves an
# OpenMP region would end the process (std::terminate). Found by scripts/fuzz_cases.py
# --target sets --seed 11. (timeout: should a limit let the build through, the check times
# a step of 4 million particles, a few seconds.) The limits: where gdb's `catch throw` put
# the bad_alloc inside RangeTable::build's parallel region (since its buffers are reserved
# for the particles they hold, session 32; at 1.7 GiB the case fits).
for limit_kib in 1250000 1310720 1450000; do
  expect_bad "out-of-memory-$limit_kib" "out of memory while checking" -- \
    bash -c "ulimit -v $limit_kib && exec timeout 120 \"\$0\" check \"\$1\" --threads 2 --set particles.dx=2e-5 --set particles.h=6.84e-5" "$PFSPH" "$CASE"
done

# Text that is not UTF-8, in a --set and in a run's overrides.txt: named, not the TOML
# parser's bare "Encountered invalid utf-8 sequence" (found by fuzz_cases.py --target restart)
expect_bad set-not-utf8 "--set fluid.c=3?: not valid UTF-8 (byte 0xb0 at position 10" -- \
  "$PFSPH" check "$CASE" --set $'fluid.c=3\xb0'
"$PFSPH" run "$CASE" --out utf8-run --quiet --threads 1 --set time.max_steps=5 > /dev/null 2>&1
printf 'time.max_steps=2\xb0\n' > utf8-run/overrides.txt
expect_bad overrides-not-utf8 "utf8-run/overrides.txt:1: not valid UTF-8" -- "$PFSPH" run --restart utf8-run --quiet

# A --set with a line break (overrides.txt holds one a line: it would come back as several),
# a damaged overrides.txt line (named there, not as case.toml's --set), and a float for an
# integer key (shown as the float it is: "got 10" had contradicted "expected an integer")
expect_bad set-line-break "--set fluid.c=3?[time]?max_steps=3: holds a line break (shown as ?)" -- \
  "$PFSPH" run "$CASE" --out set-line-break --quiet --set $'fluid.c=3\n[time]\nmax_steps=3'
printf 'garbage line\n' > utf8-run/overrides.txt
expect_bad overrides-damaged "utf8-run/overrides.txt:1: expected key=value (the run's --set values, one a line), got 'garbage line'" -- \
  "$PFSPH" run --restart utf8-run --quiet
expect_bad integer-float "key 'output.series_every': expected a non-negative integer" "got 10.0" -- \
  "$PFSPH" check "$CASE" --set output.series_every=10.0

# command-line misuse is bad input too
expect_bad run-nothing "pfsph run: give a case file (pfsph run CASE.toml) or --restart DIR" -- "$PFSPH" run --quiet
expect_bad run-both "give a case file or --restart DIR, not both" -- "$PFSPH" run "$CASE" --restart somewhere --quiet
expect_bad run-empty-restart "--restart: an empty path (expected the output directory of an earlier run)" -- \
  "$PFSPH" run --restart '' --quiet
expect_bad unknown-option "--bogus" -- "$PFSPH" run "$CASE" --out out-unknown-option --bogus
expect_bad unknown-command "pfsph frobnicate: no such command; expected one of: run, check, export, analyze" -- \
  "$PFSPH" frobnicate
expect_bad unknown-top-option "pfsph --frob: no such option; expected a command first: run, check, export, analyze" -- \
  "$PFSPH" --frob
expect_bad unknown-analysis "pfsph analyze bogus: no such command; expected one of: contact-angle," -- \
  "$PFSPH" analyze bogus run1
# --out at a file, or below one: said so, not as the library's "filesystem error" text
touch out-is-file
expect_bad out-file "--out out-is-file: it is a file, not a directory: choose another --out" -- \
  "$PFSPH" run "$CASE" --quiet --out out-is-file
expect_bad out-below-file "--out out-is-file/run: out-is-file is a file, not a directory" -- \
  "$PFSPH" run "$CASE" --quiet --out out-is-file/run
expect_bad empty-case "an empty path (expected a case file (TOML))" -- "$PFSPH" check ''
expect_bad empty-particle-file "an empty path (expected a particle file" -- "$PFSPH" analyze roughness ''
# (an unset variable in a batch script: no limit would be no checkpoint before the kill)
expect_bad empty-wall-time "--max-wall-time: expected a non-empty value" -- \
  "$PFSPH" run "$CASE" --out empty-wall-time --quiet --max-wall-time ''

if [[ $failures -ne 0 ]]; then
  echo "FAIL: cli_errors: $failures check(s) failed" >&2
  exit 1
fi
echo "PASS: cli_errors"

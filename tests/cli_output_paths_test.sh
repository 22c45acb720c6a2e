#!/usr/bin/env bash
# End to end: where outputs go. export (like analyze) follows a symbolic link and writes a
# FIFO or /dev/stdout in place; `--csv /dev/stdout | cat` (stdout a pipe) works; names of up
# to 255 bytes can be written (the temp name is shortened) and export's errors name the
# user's file, and one that cannot be written (no such folder, /dev/full) is exit 5, as for analyze
# and check --json; non-UTF-8 bytes in a path do not crash run or analyze --json; a newline in the
# case path does not break export's comment line; analyze's axis errors name the option.
#
# Usage (ctest does this): bash tests/cli_output_paths_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-output-paths "$@"

failures=0
bad() { echo "FAIL [$1]: $2" >&2; failures=$((failures + 1)); }
ok() { echo "ok   [$1]"; }
E() { "$PFSPH" export "$CASE" "$@"; }

E --out ref.xyz > /dev/null
N=$(($(head -1 ref.xyz) + 2))  # lines of an XYZ file

# 1. export through a symlink (the link stays), into a FIFO, to /dev/stdout through a pipe
echo old > target.xyz && ln -s target.xyz link.xyz
E --out link.xyz --force > /dev/null
[[ -L link.xyz ]] && cmp -s target.xyz ref.xyz && ok export-symlink || bad export-symlink "link replaced or target not written"
mkfifo ff.xyz
cat ff.xyz > ff.got &
E --out ff.xyz > /dev/null
wait
[[ -p ff.xyz ]] && cmp -s ff.got ref.xyz && ok export-fifo || bad export-fifo "the FIFO was replaced or got $(wc -c < ff.got) bytes"
E --out /dev/stdout --format xyz 2> e.err | head -n "$N" > piped.xyz || true
[[ -L /dev/stdout || -c /dev/stdout ]] || bad export-stdout "/dev/stdout is no longer a link or device"
cmp -s piped.xyz ref.xyz && ok export-stdout || bad export-stdout "$(head -c 300 piped.xyz) $(cat e.err)"
# /dev/stdout redirected to a file (written through fd 1, not reopened at offset 0): the data
# whole and in order, appended with >>, the summary on stderr; through a pipe, the whole stream
E --out /dev/stdout --format xyz > so.xyz 2> so.err
cmp -s so.xyz ref.xyz && grep -q '^wrote .* to /dev/stdout as xyz' so.err && ok export-stdout-file \
  || bad export-stdout-file "$(head -c 300 so.xyz) / $(cat so.err)"
echo first > app.xyz
E --out /dev/stdout --format xyz >> app.xyz 2> /dev/null
[[ $(head -1 app.xyz) == first ]] && cmp -s <(tail -n +2 app.xyz) ref.xyz && ok export-stdout-append \
  || bad export-stdout-append "$(head -c 300 app.xyz)"
E --out /dev/stdout --format xyz 2> /dev/null | cat > pipe_all.xyz
cmp -s pipe_all.xyz ref.xyz && ok export-stdout-pipe-whole || bad export-stdout-pipe-whole "$(tail -2 pipe_all.xyz)"

# 2. analyze --csv /dev/stdout (and /dev/fd/1) when stdout is a pipe
"$PFSPH" run "$CASE" --out tiny --quiet --threads 1 --set time.max_steps=4 --set time.end=0 > run.log 2>&1 \
  || bad run "$(cat run.log)"
for dev in /dev/stdout /dev/fd/1; do
  rc=0
  "$PFSPH" analyze sliding tiny --direction x --csv "$dev" 2> s.err | cat > s.out || rc=$?
  [[ $rc -eq 0 ]] && grep -q '^time,n,cx' s.out && ok "analyze-pipe-$dev" || bad "analyze-pipe-$dev" "exit $rc: $(cat s.err)"
done

# analyze --csv /dev/stdout with stdout a file: its report and then the CSV, nothing overwritten
"$PFSPH" analyze sliding tiny --direction x --csv /dev/stdout > s.file 2> s.err
head -1 s.file | grep -q '^run: tiny' && grep -q '^time,n,cx' s.file && ok analyze-stdout-file \
  || bad analyze-stdout-file "$(head -c 400 s.file) / $(cat s.err)"

# 3. names of 250 and 255 bytes: written (the temp name is cut short); errors name the file
long250=$(printf 'a%.0s' $(seq 246)).xyz
long255=$(printf 'b%.0s' $(seq 251)).csv
E --out "$long250" > /dev/null && cmp -s "$long250" ref.xyz && ok export-long250 || bad export-long250 "not written"
E --out "$long255" > /dev/null && [[ -s $long255 ]] && ok export-long255 || bad export-long255 "not written"
"$PFSPH" analyze sliding tiny --direction x --csv "$long255" > /dev/null && grep -q '^time,n,cx' "$long255" \
  && ok analyze-long255 || bad analyze-long255 "not written"
ls | grep -q '\.tmp\.' && bad long-temp "a temp file was left: $(ls | grep '\.tmp\.')" || ok long-temp
# (an output that cannot be written is exit 5, as analyze's and run's: not 2, bad input)
rc=0
E --out nodir/x.csv > /dev/null 2> nd.err || rc=$?
[[ $rc -eq 5 ]] && grep -q "nodir/x.csv'" nd.err && ! grep -q '\.tmp\.' nd.err && ok export-error-names-file \
  || bad export-error-names-file "exit $rc: $(cat nd.err)"
rc=0
E --out /dev/full --format csv > /dev/null 2> full.err || rc=$?
[[ $rc -eq 5 ]] && grep -q "^pfsph: error: .*/dev/full" full.err && ok export-full-exit5 \
  || bad export-full-exit5 "exit $rc: $(cat full.err)"
rc=0
"$PFSPH" check "$CASE" --threads 1 --json nodir/c.json > /dev/null 2> cj.err || rc=$?
[[ $rc -eq 5 ]] && grep -q "nodir/c.json" cj.err && ok check-json-exit5 || bad check-json-exit5 "exit $rc: $(cat cj.err)"

# 4. non-UTF-8 bytes in paths: run.json and analyze --json are written (U+FFFD in their place)
cp "$CASE" $'caf\xe9.toml'
rc=0
"$PFSPH" run $'caf\xe9.toml' --out $'r\xe9' --quiet --threads 1 --set time.max_steps=3 --set time.end=0 > u.log 2>&1 || rc=$?
[[ $rc -eq 0 ]] && /usr/bin/python3 -c "import json,sys; json.load(open(sys.argv[1], encoding='utf-8'))" $'r\xe9/run.json' \
  && ok run-non-utf8 || bad run-non-utf8 "exit $rc: $(cat u.log)"
rc=0
"$PFSPH" analyze sliding $'r\xe9' --direction x --json u.json > /dev/null 2> u.err || rc=$?
[[ $rc -eq 0 ]] && /usr/bin/python3 -c "import json; json.load(open('u.json', encoding='utf-8'))" && ok analyze-non-utf8 \
  || bad analyze-non-utf8 "exit $rc: $(cat u.err)"
rc=0
"$PFSPH" run --restart $'r\xe9' --quiet --threads 1 --set time.max_steps=5 > ur.log 2>&1 || rc=$?
[[ $rc -eq 0 ]] && ok restart-non-utf8 || bad restart-non-utf8 "exit $rc: $(cat ur.log)"

# 5. a newline in the case path: each format's comment stays one line (the files read back)
cp "$CASE" $'nl\nfile.toml'
for f in xyz csv data; do
  "$PFSPH" export $'nl\nfile.toml' --out "nl.$f" > /dev/null
done
[[ $(wc -l < nl.xyz) -eq $N ]] && head -2 nl.xyz | tail -1 | grep -q '^pfsph export' && ok export-newline-xyz \
  || bad export-newline-xyz "$(head -3 nl.xyz)"
head -2 nl.csv | tail -1 | grep -q '^x,y,z,type' && ok export-newline-csv || bad export-newline-csv "$(head -3 nl.csv)"
sed -n 3p nl.data | grep -q 'atoms' && ok export-newline-data || bad export-newline-data "$(head -4 nl.data)"

# 6. axis errors name the option, with the usual prefix
chk() {  # chk LABEL NEEDLE -- COMMAND...
  local label=$1 needle=$2 rc=0
  shift 3
  "$@" > ax.out 2> ax.err || rc=$?
  [[ $rc -eq 2 ]] && grep -qF -- "$needle" ax.err && grep -q '^pfsph: error:' ax.err && ok "$label" \
    || bad "$label" "exit $rc: $(cat ax.err)"
}
chk flow-axis "--flow-axis q" -- "$PFSPH" analyze front tiny --flow-axis q --no-tips
chk width-axis "--width-axis w" -- "$PFSPH" analyze front tiny --width-axis w --no-tips
chk hp-axis "--axis up" -- "$PFSPH" analyze head-profile tiny --axis up
# (a run without a porous material: said before any table is printed)
chk hp-no-matrix "the run's case has no porous [[material]]: head-profile reads the matrix's psi" -- \
  "$PFSPH" analyze head-profile tiny
[[ ! -s ax.out ]] && ok hp-no-matrix-stdout || bad hp-no-matrix-stdout "printed before the error: $(cat ax.out)"
chk vb-axis "--axis" -- "$PFSPH" analyze velocity-bands tiny/snapshots/snap_000000.vtu --plane 0 --edges 0,1e-3 --axis k

if [[ $failures -ne 0 ]]; then
  echo "FAIL: cli_output_paths: $failures check(s) failed" >&2
  exit 1
fi
echo "PASS: cli_output_paths"

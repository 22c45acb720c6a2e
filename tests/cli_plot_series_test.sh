#!/usr/bin/env bash
# End to end: scripts/plot_series.py on a run of the tiny case (its series.csv): the default
# panels, named columns and a glob write a PNG (written whole: no temporary file left);
# --list prints the columns (into a closed pipe: quietly); an unknown column, a missing file and a malformed series.csv
# exit 2 naming what is wrong.
#
# Usage (ctest does this): bash tests/cli_plot_series_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-plot-series "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
PLOT=(/usr/bin/python3 "$SRC/scripts/plot_series.py")
is_png() { [[ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" == 89504e470d0a1a0a ]]; }

expect_rc 0 run "$PFSPH" run "$CASE" --out r --threads 1 --quiet --set time.max_steps=60 --set output.series_every=5
expect_rc 0 default "${PLOT[@]}" r
is_png r/series.png || fail "no PNG at r/series.png"
grep -q "3 panels of 13 rows -> .*r/series.png" default.out || fail "default panels: $(cat default.out)"
expect_rc 0 named "${PLOT[@]}" r/series.csv 'momentum_*' max_speed -o named.png
is_png named.png || fail "no PNG from named columns"
grep -q "2 panels of 13 rows" named.out || fail "named panels: $(cat named.out)"
# (a glob's matches by unit: the balance's volumes in one panel, the dimensionless drift in another)
expect_rc 0 water "${PLOT[@]}" r 'water_*' -o water.png
grep -q "2 panels of 13 rows" water.out || fail "water_* panels: $(cat water.out)"
# (the volumes, buffered_volume among them, share their m^3 panel)
expect_rc 0 volumes "${PLOT[@]}" r '*ed_volume' -o volumes.png
grep -q "1 panel of 13 rows" volumes.out || fail "*ed_volume panels: $(cat volumes.out)"
ls | grep -q "tmp" && fail "a temporary file was left: $(ls)"
expect_rc 0 list "${PLOT[@]}" r --list
grep -qx "kinetic_energy" list.out || fail "--list: $(cat list.out)"
# stdout closed by its reader (`--list | head`): quiet, exit 0 (it ended in a BrokenPipeError
# traceback; the sleep lets the reader exit first, so the write always meets a closed pipe)
rc=0
( sleep 0.5; exec "${PLOT[@]}" r --list ) 2> pipe.err | true || rc=$?
[[ $rc -eq 0 && ! -s pipe.err ]] || fail "--list into a closed pipe: exit $rc, stderr: $(cat pipe.err)"
expect_rc 2 unknown "${PLOT[@]}" r nope
grep -q "no column 'nope' in series.csv; it has: time, step" unknown.err || fail "unknown column: $(cat unknown.err)"
expect_rc 2 missing "${PLOT[@]}" nowhere/series.csv
grep -q "cannot read 'nowhere/series.csv'" missing.err || fail "missing file: $(cat missing.err)"
printf 'time,kinetic_energy\n0,1\n1e-3,x\n' > bad.csv
expect_rc 2 bad "${PLOT[@]}" bad.csv
grep -q "'bad.csv':3: column 'kinetic_energy': 'x' is not a number" bad.err || fail "malformed: $(cat bad.err)"
# A last row cut while written (a kill, a full disk): left out with a warning, as the engine's
# reader leaves it out (it had failed the whole plot).
head -c -40 r/series.csv > cut.csv
expect_rc 0 cut "${PLOT[@]}" cut.csv -o cut.png
grep -q "its last line is cut" cut.err || fail "cut last line: $(cat cut.err)"
echo "cli_plot_series_test: OK"

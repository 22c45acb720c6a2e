#!/usr/bin/env bash
# End to end: what every `pfsph analyze` command gives a script (docs/analysis.md, "Outputs for
# scripts"), on a short run of the tiny case (a water block in a box with flat walls):
# - an output `-` (`--json -`, `--csv -`) goes to stdout, the text summary to stderr, so that
#   stdout parses as JSON (CSV); two outputs `-` are refused; no file named `-` is made;
# - an output that cannot be written (/dev/full, a missing directory) exits 5, not 2;
# - every JSON has `warnings`, a list, and `warning` is that list joined by "; ";
# - droplet-pressure's empty virial sphere names the snapshot and the options to change;
# - roughness of a snapshot of a run on a flat slab: a user error naming the file;
# - the run-mode JSONs share `run`, `t_from`, `t_to`.
#
# Usage (ctest does this): bash tests/cli_analyze_script_outputs_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-script-outputs "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
PY=/usr/bin/python3
A() { "$PFSPH" analyze "$@"; }

expect_rc 0 run "$PFSPH" run "$CASE" --out tiny --threads 1 --quiet --set time.max_steps=20
SNAP=tiny/snapshots/snap_000000.vtu
[[ -f $SNAP ]] || fail "no first snapshot: $(ls tiny/snapshots)"

# 1. --json - and --csv -: stdout holds only the output; the summary goes to stderr.
is_json() { $PY -c "import json, sys; json.load(open(sys.argv[1]))" "$1"; }
expect_rc 0 bands-json A velocity-bands "$SNAP" --plane 1e-3 --edges 0,1e-3,2e-3 --json -
is_json bands-json.out || fail "velocity-bands --json -: stdout is not the JSON: $(cat bands-json.out)"
err_has bands-json "snapshot: $SNAP"
expect_rc 0 bands-csv A velocity-bands "$SNAP" --plane 1e-3 --edges 0,1e-3,2e-3 --csv -
[[ $(head -1 bands-csv.out) == near* && $(wc -l < bands-csv.out) -eq 3 ]] || fail "velocity-bands --csv -: $(cat bands-csv.out)"
expect_rc 0 slide-json A sliding tiny --direction x --json -
is_json slide-json.out || fail "sliding --json -: $(cat slide-json.out)"
err_has slide-json "run: tiny"
# (a pipe, as a script reads it)
"$PFSPH" analyze sliding tiny --direction x --csv - 2> pipe.err | $PY -c "import csv, sys; r = list(csv.DictReader(sys.stdin)); sys.exit(0 if r and 'time' in r[0] else 1)" ||
  fail "sliding --csv - | python: $(cat pipe.err)"
expect_rc 0 dp-json A droplet-pressure tiny --json -
is_json dp-json.out || fail "droplet-pressure RUN --json -: $(cat dp-json.out)"
# (without -, the summary stays on stdout)
expect_rc 0 plain A velocity-bands "$SNAP" --plane 1e-3 --edges 0,1e-3 --json plain.json
grep -q "^snapshot: " plain.out || fail "the summary left stdout without a -: $(cat plain.out)"
[[ ! -e - ]] || fail "a file named - was made"
expect_error two-dash "--json - and --csv -: both would write to standard output" -- \
  A velocity-bands "$SNAP" --plane 1e-3 --edges 0,1e-3 --json - --csv -
# (every output option's help says so)
for cmd in contact-angle droplet-pressure front sliding roughness velocity-bands infiltration head-profile wetting-state; do
  n_out=$("$PFSPH" analyze $cmd --help | grep -cE -- "--(json|csv|fronts-csv|tips-csv|series-csv) ")
  n_dash=$("$PFSPH" analyze $cmd --help | grep -cF -- "(-: stdout, the text summary then on stderr)")
  [[ $n_out -ge 1 && $n_out -eq $n_dash ]] || fail "$cmd --help: $n_dash of its $n_out output options say - is stdout"
done

# 2. An output that cannot be written: exit 5, naming it; bad input stays 2.
expect_rc 5 full A velocity-bands "$SNAP" --plane 1e-3 --edges 0,1e-3 --json /dev/full
err_has full "/dev/full" "No space left"
expect_rc 5 nodir A sliding tiny --direction x --csv nodir/s.csv
err_has nodir "nodir/s.csv"
rc=0
A velocity-bands "$SNAP" --plane 1e-3 --edges 0,1e-3 --csv - > /dev/full 2> full-dash.err || rc=$?
[[ $rc -eq 5 ]] && grep -qF "standard output" full-dash.err || fail "--csv - to a full stdout: exit $rc: $(cat full-dash.err)"
expect_error bad-input "--plane" -- A velocity-bands "$SNAP" --plane nan --edges 0,1e-3 --json /dev/full

# 3. `warnings` is a list in every JSON, `warning` the list joined.
$PY - <<'PY' || fail "warnings and warning disagree"
import json
for f in ["bands-json.out", "slide-json.out", "dp-json.out", "plain.json"]:
    j = json.load(open(f))
    w = j["warnings"]
    assert isinstance(w, list) and all(isinstance(x, str) for x in w), (f, w)
    assert ("warning" in j) == bool(w) and j.get("warning", "") == "; ".join(w), (f, j.get("warning"), w)
# (droplet-pressure of the block beside the walls warns: one entry per warning)
assert json.load(open("dp-json.out"))["warnings"], "droplet-pressure gave no warning"
PY

# 4. droplet-pressure over a run with a virial sphere too small to hold a particle: the
# snapshot, its time and the options to change; the table printed so far said to be cut short.
expect_error core "pfsph: error: tiny/snapshots/snap_000000.vtu (t = 0 s): no particle inside the virial sphere: its radius r_v = " \
  "(--core-fraction 0.01): no P_virial to measure; a larger --core-fraction (default 0.5, at most 1) or a --core-radius (m, at most R_eq)" \
  "[the series stopped there: the table above holds 0 rows, of the window's 2 snapshots; no --csv or --json was written]" -- \
  A droplet-pressure tiny --core-fraction 0.01 --csv core.csv
[[ ! -e core.csv ]] || fail "a stopped series wrote its CSV"
expect_error core-one "tiny/snapshots/snap_000000.vtu (t = 0 s): no particle inside the virial sphere" -- \
  A droplet-pressure tiny/snapshots/snap_000000.vtu --core-radius 1e-5
err_has core-one "(--core-radius 1e-05): no P_virial to measure; a larger --core-radius (at most R_eq)"
err_lacks core-one "series stopped"

# 5. roughness of a snapshot of a run on a flat slab (the tiny case's walls cut to a floor):
# the file and what it measured, not the fit's internal name.
expect_rc 0 slab "$PFSPH" run "$CASE" --out slab --threads 1 --quiet --set time.max_steps=2 \
  --set 'body.walls.lo=[-8.0e-4, -8.0e-4, -8.0e-4]' --set 'body.walls.hi=[2.8e-3, 0.0, 2.8e-3]'
expect_error flat "pfsph: error: slab/snapshots/snap_000000.vtu: the surface is flat: its 18 x 18 column heights (face first, along y) are all y = -0.0001 m (range 0 m): a flat wall has no roughness to fit a Hurst exponent to" \
  "pfsph export --body BODY" -- A roughness slab/snapshots/snap_000000.vtu
err_lacks flat "hdc_hurst" "roughness: the height field" "--type"

# 6. The run-mode JSONs' common keys: `run`, and the window as `t_from`, `t_to` (sliding's t0, t1).
$PY - <<'PY' || fail "run-mode JSON keys"
import json
for f in ["slide-json.out", "dp-json.out"]:
    j = json.load(open(f))
    assert j["run"] == "tiny" and j["t_from"] <= j["t_to"], (f, j.get("run"), j.get("t_from"), j.get("t_to"))
s = json.load(open("slide-json.out"))
assert (s["t_from"], s["t_to"]) == (s["t0"], s["t1"]), s
PY

echo "cli-analyze-script-outputs: ok"

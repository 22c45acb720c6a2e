#!/usr/bin/env bash
# End to end: `pfsph analyze infiltration` on a short run of the water-column study's case
# (validation/cases/water-column-infiltration.toml: 10 mm of water ponded on sandstone,
# 0.6 s): the surface found at the matrix top (y = 0), the initial level exactly the pond's
# 10 mm, the level falling and the front advancing while the matrix takes up water, no
# outflow and no eta without a source; a run without a porous matrix exits 2 with a message;
# the JSON's series[] gives each series row's outflow and eta (null while nothing is requested).
#
# Usage (ctest does this): bash tests/cli_infiltration_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-infiltration "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
COLUMN="$SRC/validation/cases/water-column-infiltration.toml"

# (check's estimate of a coupled case is of the dry start: it says so)
"$PFSPH" check "$COLUMN" --threads 1 --set time.end=0.01 > col-check.out 2>&1 || fail "check of the column exited $?"
grep -q "^estimated run time: .* or more (at the initial state: the Richards stage runs more often as the matrix wets" \
  col-check.out || { cat col-check.out >&2; fail "check's estimate of a coupled case does not say it is the least"; }
"$PFSPH" run "$COLUMN" --out col --quiet --threads 1 --set time.end=0.6 --set output.snapshot_every=0.2 \
    > run.log 2>&1 || fail "run exited $?: $(tail -3 run.log)"
"$PFSPH" analyze infiltration col --wet 0.627 --json inf.json --csv inf.csv --series-csv out.csv > inf.log \
    || fail "analyze exited $?: $(cat inf.log)"
grep -q "depth axis: -y into the matrix, surface at y = 0 m;" inf.log || fail "unexpected surface: $(cat inf.log)"
grep -q "no outflow" inf.log || fail "unexpected outflow line: $(cat inf.log)"
python3 - <<'PY' || fail "measured: $(cat inf.log)"
import csv, json
j = json.load(open("inf.json"))
s = j["snapshots"]
assert len(s) == 4, len(s)
assert j["depth_axis"] == "-y" and j["surface"] == 0, (j["depth_axis"], j["surface"])  # (exactly: 1e-19 is 0)
assert j["run"] == "col" and isinstance(j["warnings"], list), (j.get("run"), j.get("warnings"))  # (as the other run-mode JSONs)
assert j["arrival"] is None and j["eta_final"] is None, (j["arrival"], j["eta_final"])
assert abs(s[0]["level"] - 0.010) < 1e-12, s[0]["level"]          # 5 layers of 2 mm
assert s[0]["depth_max"] == 0 and s[0]["n_porous"] == 1536, s[0]
for a, b in zip(s, s[1:]):
    assert b["level"] < a["level"], (a["level"], b["level"])         # the pond drains...
    assert b["water_matrix_theta"] > a["water_matrix_theta"]          # ...into the matrix
assert s[-1]["depth_mean"] >= 0.002, s[-1]                            # the front is in
assert j["max_abs_drift"] < 1e-12, j["max_abs_drift"]
rows = list(csv.DictReader(open("inf.csv")))
assert len(rows) == 4 and abs(float(rows[-1]["level"]) - s[-1]["level"]) < 1e-9 * s[-1]["level"]
# (V0 sum Theta is water_matrix_theta: the name water_matrix is series.csv's V0 sum W alone)
assert all("water_matrix" not in x for x in s) and "water_matrix" not in rows[0], (s[0], rows[0])
assert float(rows[-1]["water_matrix_theta"]) == s[-1]["water_matrix_theta"] > 0, rows[-1]
series = list(csv.DictReader(open("out.csv")))
assert series and all(float(r["outflow_volume"]) == 0 for r in series)
# The carried remainder (issue 4's balance terms): less than one particle's water (V0 = dx^3,
# dx = 2 mm), and not always zero while the pond's particles desaturate.
carried = [float(r["water_carried"]) for r in csv.DictReader(open("col/series.csv"))]
V0 = 0.002 ** 3
assert all(0 <= c < V0 for c in carried), (min(carried), max(carried))
assert any(c > 0 for c in carried), carried
# --series-csv carries it on, row for row
got = [float(r["water_carried"]) for r in series]
assert len(got) == len(carried) and all(abs(a - b) <= 1e-9 * abs(b) for a, b in zip(got, carried)), "--series-csv"
PY

# A run without porous material: a clear error, exit 2.
"$PFSPH" run "$CASE" --out dry --quiet --threads 1 > dry.log 2>&1 || fail "tiny run exited $?"
set +e
"$PFSPH" analyze infiltration dry > err.log 2>&1
rc=$?
set -e
[[ $rc -eq 2 ]] || fail "expected exit 2 without a porous matrix, got $rc: $(cat err.log)"
grep -q "porous" err.log || fail "unexpected message: $(cat err.log)"
grep -q -- "--no-snapshots gives the outflow, eta and the arrival from series.csv alone" err.log ||
  fail "no --no-snapshots hint: $(cat err.log)"

# What eta counts, said: a source that fell short of its Q t, a --Q far from the sources' rate
# (mL/s typed for m^3/s), eta < 0; --Q 0 is refused (it had been taken as "not given").
"$PFSPH" run "$SRC/tests/data/e2e-inflow.toml" --out pour --quiet --threads 1 --set inflow.top.Q=4.8e-7 \
  > pour.log 2>&1 || fail "the inflow run exited $?"
"$PFSPH" analyze infiltration pour --no-snapshots --json pour.json > pour.out 2> pour.err || fail "pour: exit $?"
grep -q "warning: the sources placed .* of the .* m^3 asked for by t = .* eta counts the water never injected" pour.err ||
  fail "no shortfall warning: $(cat pour.err; grep -i 'free sites' pour.log)"
# The JSON's series[]: each series.csv row's outflow and eta (Eq. 6.29: 1 - removed/requested),
# null while nothing was requested (step 0), as eta_final is; the last row's eta is eta_final.
# The column (no source) has rows, every eta null.
python3 - <<'PY' || fail "the JSON's per-row outflow and eta"
import csv, json
for run, src in (("pour", True), ("col", False)):
    j = json.load(open(f"{run}.json" if run == "pour" else "inf.json"))
    rows = list(csv.DictReader(open(f"{run}/series.csv")))
    got = j["series"]
    assert len(got) == len(rows) > 1, (run, len(got), len(rows))
    for g, r in zip(got, rows):
        req, out = float(r["requested_volume"]), float(r["removed_volume"])
        assert g["time"] == float(r["time"]) and g["outflow_volume"] == out and g["requested_volume"] == req, (run, g, r)
        assert g["injected_volume"] == float(r["injected_volume"]) and abs(g["outflow_mass"] - 1000 * out) <= 1e-12 * out, g
        assert (g["eta"] is None) if req == 0 else abs(g["eta"] - (1 - out / req)) < 1e-12, (run, g)
    assert got[0]["eta"] is None and (got[-1]["eta"] == j["eta_final"]), (run, got[0], got[-1], j["eta_final"])
    assert (got[-1]["eta"] is not None) == src, (run, got[-1])
    if src: assert any(g["outflow_volume"] > 0 and g["eta"] < 1 for g in got), [g["outflow_volume"] for g in got]
PY
# (the share below 90 % printed below 90: 89.96 % is "89.96 %", not "(90 %)")
cp -r pour pour896
python3 - <<'PY'
import csv
rows = list(csv.reader(open("pour896/series.csv")))
h = rows[0]; last = rows[-1]
last[h.index("injected_volume")] = repr(0.8996 * float(last[h.index("requested_volume")]))
csv.writer(open("pour896/series.csv", "w", newline=""), lineterminator="\n").writerows(rows)
PY
"$PFSPH" analyze infiltration pour896 --no-snapshots > p896.out 2> p896.err || fail "pour896: exit $?"
grep -q "m^3 asked for by t = .* s (89.96 %, less than 90 %)" p896.err || fail "89.96 % not printed so: $(cat p896.err)"
"$PFSPH" analyze infiltration pour --no-snapshots --Q 1.6 > q16.out 2> q16.err || fail "--Q 1.6: exit $?"
grep -q "warning: --Q 1.6 m^3/s gives Q t = .* times the .* m^3 the sources were asked for" q16.err ||
  fail "no --Q unit warning: $(cat q16.err)"
"$PFSPH" analyze infiltration pour --no-snapshots --Q 1e-12 > qs.out 2> qs.err || fail "--Q 1e-12: exit $?"
grep -q "warning: eta = .* < 0: more water left" qs.err || fail "no eta < 0 warning: $(cat qs.err)"
set +e; "$PFSPH" analyze infiltration pour --no-snapshots --Q 0 > q0.out 2> q0.err; rc=$?; set -e
[[ $rc -eq 2 ]] || fail "--Q 0: exit $rc, expected 2"
# series.csv's rows in order: a restarted run's (rewritten by the restart, then appended to)
# is read; one with two rows swapped (an edit) is refused, naming the file, the line and the
# two times (it had been computed on without a word).
"$PFSPH" run --restart pour --quiet --threads 1 --set time.max_steps=160 > pour-restart.log 2>&1 ||
  fail "the inflow run's restart exited $?: $(tail -3 pour-restart.log)"
"$PFSPH" analyze infiltration pour --no-snapshots > pour2.out 2> pour2.err || fail "restarted pour: exit $?: $(cat pour2.err)"
grep -q "(0 snapshots, 17 series rows)" pour2.out || fail "restarted pour's rows: $(head -1 pour2.out)"
mkdir swapped
cp pour/run.json pour/snapshots.pvd swapped/
python3 - <<'PY'
lines = open("pour/series.csv").read().splitlines(True)
lines[3], lines[4] = lines[4], lines[3]  # (the data rows of steps 20 and 30)
open("swapped/series.csv", "w").write("".join(lines))
PY
set +e; "$PFSPH" analyze infiltration swapped --no-snapshots > sw.out 2> sw.err; rc=$?; set -e
[[ $rc -eq 2 ]] || fail "swapped series rows: exit $rc, expected 2: $(cat sw.err)"
grep -q "swapped/series.csv:5: time .* s is before line 4's .* s: expected the rows in time order" sw.err ||
  fail "swapped series rows: $(cat sw.err)"
echo "cli-infiltration: ok"

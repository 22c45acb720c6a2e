#!/usr/bin/env bash
# End to end: a prescribed-flux water source/sink of the matrix ([[matrix_source]],
# docs/case-format.md) on tests/data/e2e-matrix-source.toml: a 5 cm sand column at
# psi = -0.6 m over a free-drainage slab, rain q = K(-0.4 m) on its top two layers.
#  (a) the water given is rate t to round-off at every row (nothing limits a positive
#      rate), the balance drift stays below 1e-9, and the column tends to the steady
#      state with K(psi) = q (van Genuchten-Mualem, computed here): psi below the source
#      and above the drain within 1 mm of -0.4 m at 4000 s, the drain taking the rain
#      within 0.1 %; 1 and 2 threads give the same series.csv (500 steps);
#  (b) a rate schedule gives its exact integral;
#  (c) evaporation (rate < 0) stops at psi_min: applied less than requested, reported in
#      run.json and warned of, no source particle below psi_min; analyze infiltration
#      reports it;
#  (d) a restart mid-way writes the uninterrupted run's series.csv byte for byte;
#  (e) 2 ranks (slabs along z) agree with one process to 1e-9 of the water given; a 2-rank
#      checkpoint restarts on 2 ranks byte for byte and on one process with the water kept;
#  (f) check prints the count and the flux; bad input exits 2 naming file, key and
#      expectation (a box outside the domain says so); psi_min on rain is warned of;
#  (g) rain above the K_s of the box's material (a loam over the sand) is warned of, naming it;
#  (h) analyze infiltration gives the water as mm over the plan and the storage change.
#
# Usage (ctest does this): bash tests/cli_matrix_source_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-matrix-source "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
RAIN="$SRC/tests/data/e2e-matrix-source.toml"
RATE=1.71933e-9

step "(a) rate t, the balance, the steady state K(psi) = q"
expect_rc 0 ref "$PFSPH" run "$RAIN" --out ref --threads 1 --quiet --set output.checkpoint_every=1000
/usr/bin/python3 - ref "$PFSPH_TEST_DATA" "$RATE" <<'PY' || fail "(a) rain"
import csv, glob, math, sys
sys.path.insert(0, sys.argv[2])
from vtu_reader import read_vtu
def die(m): sys.exit(m)
rate = float(sys.argv[3])
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
for r in rows:
    t, given, req = float(r["time"]), float(r["water_source_in"]), float(r["water_source_requested"])
    assert abs(given - rate * t) <= 1e-13 * rate * max(t, 1.0), (t, given, rate * t)
    assert abs(req - rate * t) <= 1e-13 * rate * max(t, 1.0), (t, req, rate * t)
    assert r["water_source_in.rain"] == r["water_source_in"], r
    assert abs(float(r["water_drift"])) < 1e-9, (t, r["water_drift"])
# K(psi) of the sand (theta_s 0.35, theta_r 0.05, K_s 1e-4 m/s, alpha 3 1/m, n 2)
n, a, Ks = 2.0, 3.0, 1e-4
m = 1 - 1 / n
def K(psi):
    se = (1 + (a * abs(psi)) ** n) ** -m
    return Ks * math.sqrt(se) * (1 - (1 - se ** (1 / m)) ** m) ** 2
q = rate / (0.02 * 0.02)
lo, hi = -1.0, -1e-6  # the head whose K is q (K rises with psi): bisection
for _ in range(200):
    mid = 0.5 * (lo + hi)
    lo, hi = (mid, hi) if K(mid) < q else (lo, mid)
psi_q = 0.5 * (lo + hi)
last = sorted(glob.glob(sys.argv[1] + "/snapshots/snap_*.vtu"))[-1]
npts, time, stepno, arr = read_vtu(last, die)
pts = arr["Points"]
h = 3.42 * 5e-3
bulk = [arr["psi"][k] for k in range(npts) if h < pts[3 * k + 2] < 0.05 - h]
dev = max(abs(p - psi_q) for p in bulk)
r0, r1 = rows[-2], rows[-1]
drain = -(float(r1["water_boundary_in.drain"]) - float(r0["water_boundary_in.drain"])) / (float(r1["time"]) - float(r0["time"]))
print(f"K(psi) = q at psi = {psi_q:.6f} m; at t = {time:g} s the column's psi within {dev * 1e3:.3f} mm of it "
      f"({min(bulk):.6f} to {max(bulk):.6f} m); the drain takes {drain / rate:.5f} of the rain")
assert abs(psi_q + 0.4) < 1e-4, psi_q
assert len(bulk) == 16 * 4 and dev < 1e-3, (len(bulk), dev)
assert abs(drain / rate - 1) < 1e-3, drain / rate
PY
# (the first 500 steps: two threads on a shared machine can take far longer than one)
expect_rc 0 threads "$PFSPH" run "$RAIN" --out threads --threads 2 --quiet --set time.max_steps=500
head -n "$(wc -l < threads/series.csv)" ref/series.csv | cmp - threads/series.csv ||
  fail "(a) 2 threads give another series.csv than 1"

step "(b) a rate schedule: its exact integral"
expect_rc 0 sched "$PFSPH" run "$RAIN" --out sched --threads 1 --quiet --set time.end=600 \
  --set 'matrix_source.rain.rate={ schedule = [[100.0, 0.0], [300.0, 2.0e-9], [500.0, -1.0e-9]] }'
/usr/bin/python3 - sched <<'PY' || fail "(b) schedule"
import csv, sys
pts = [(100.0, 0.0), (300.0, 2.0e-9), (500.0, -1.0e-9)]
def rate(t):
    if t <= pts[0][0]: return pts[0][1]
    if t >= pts[-1][0]: return pts[-1][1]
    for (t0, v0), (t1, v1) in zip(pts, pts[1:]):
        if t0 <= t <= t1: return v0 + (v1 - v0) * (t - t0) / (t1 - t0)
def integral(t):  # trapezoids between the points (exact for a piecewise-linear rate)
    cuts = [0.0] + [p for p, _ in pts if 0 < p < t] + [t]
    return sum(0.5 * (rate(x) + rate(y)) * (y - x) for x, y in zip(cuts, cuts[1:]))
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
assert float(rows[-1]["time"]) == 600.0
for r in rows:
    t = float(r["time"])
    want = integral(t)
    assert abs(float(r["water_source_requested"]) - want) <= 1e-12 * 3e-7, (t, r["water_source_requested"], want)
    assert abs(float(r["water_source_in"]) - want) <= 1e-12 * 3e-7, (t, r["water_source_in"], want)
    assert abs(float(r["water_drift"])) < 1e-9
print(f"requested {float(rows[-1]['water_source_requested']):.9g} m^3 by 600 s, the integral {integral(600.0):.9g}")
PY

step "(c) evaporation stops at psi_min"
expect_rc 0 evap "$PFSPH" run "$RAIN" --out evap --threads 1 --quiet --set time.end=400 \
  --set matrix_source.rain.rate=-1e-8 --set matrix_source.rain.psi_min=-2.0
err_has evap "matrix_source 'rain' took " " of the 4e-06 m^3 requested (" "met the floor, the storage at psi_min = -2 m"
/usr/bin/python3 - evap "$PFSPH_TEST_DATA" <<'PY' || fail "(c) evaporation"
import csv, glob, json, sys
sys.path.insert(0, sys.argv[2])
from vtu_reader import read_vtu
def die(m): sys.exit(m)
j = json.load(open(sys.argv[1] + "/run.json"))
s = j["matrix_source"][0]
print(f"evaporation: requested {s['requested_volume']:.6g}, taken {s['applied_volume']:.6g} m^3, "
      f"{s['limited_updates']} limited updates, {s['particles']} particles")
assert s["particles"] == 32 and s["limited_updates"] > 0
assert abs(s["requested_volume"] + 4e-6) < 1e-18
assert -4e-6 < s["applied_volume"] < -1e-7, s
assert abs(s["deficit_volume"] - (s["requested_volume"] - s["applied_volume"])) < 1e-20
assert any("matrix_source 'rain' took" in w for w in j["warnings"])
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
assert all(abs(float(r["water_drift"])) < 1e-9 for r in rows)
assert float(rows[-1]["water_source_in"]) == s["applied_volume"]
last = sorted(glob.glob(sys.argv[1] + "/snapshots/snap_*.vtu"))[-1]
npts, time, stepno, arr = read_vtu(last, die)
pts = arr["Points"]
top = [arr["psi"][k] for k in range(npts) if pts[3 * k + 2] > 0.04]
assert len(top) == 32 and min(top) >= -2.0 - 1e-4, (len(top), min(top))
print(f"the source layers' psi from {min(top):.5f} to {max(top):.5f} m")
PY

expect_rc 0 evap-inf "$PFSPH" analyze infiltration evap --json evap-inf.json
grep -qF "matrix sources ([[matrix_source]]): gave -1.26" evap-inf.out || fail "(c) analyze infiltration: $(cat evap-inf.out)"
/usr/bin/python3 -c "import json,sys; j=json.load(open('evap-inf.json')); sys.exit(0 if j['water_source_requested']==-4e-06 and j['water_source_in_by_source']['rain']==j['water_source_in'] else 1)" ||
  fail "(c) analyze infiltration's JSON"

step "(d) restarted at step 1000 against uninterrupted"
expect_rc 0 part "$PFSPH" run "$RAIN" --out part --threads 1 --quiet --set output.checkpoint_every=1000 --set time.max_steps=1000
expect_rc 0 part-restart "$PFSPH" run --restart part --threads 1 --quiet --set time.max_steps=0
cmp ref/series.csv part/series.csv || fail "(d) series.csv differs after the restart"

step "(e) 2 ranks against one process"
command -v mpirun >/dev/null || fail "mpirun not found (scripts/install-deps.sh installs openmpi-bin)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
expect_rc 0 ranks mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2 \
  "$PFSPH" run "$RAIN" --out ranks --threads 1 --quiet --set run.decomposition_axis=z
/usr/bin/python3 - ref ranks <<'PY' || fail "(e) 2 ranks"
import csv, json, sys
a, b = (list(csv.DictReader(open(p + "/series.csv"))) for p in sys.argv[1:3])
assert len(a) == len(b), (len(a), len(b))
assert json.load(open(sys.argv[2] + "/run.json"))["matrix_source"][0]["particles"] == 32
for n in ["water_source_in", "water_boundary_in.drain", "water_matrix"]:
    scale = max(abs(float(r[n])) for r in a)
    worst = max(abs(float(x[n]) - float(y[n])) for x, y in zip(a, b))
    print(f"{n}: 2 ranks within {worst / scale:.2g} of its largest value")
    assert worst <= 1e-9 * scale, (n, worst, scale)
assert all(abs(float(r["water_drift"])) < 1e-9 for r in b)
PY
# (a 2-rank checkpoint: restarted on 2 ranks it writes the 2-rank series.csv byte for byte;
# on one process the root takes the sums, and the water given stays rate t)
expect_rc 0 ranks-part mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2 \
  "$PFSPH" run "$RAIN" --out ranks-part --threads 1 --quiet --set run.decomposition_axis=z \
  --set output.checkpoint_every=1000 --set time.max_steps=1000
cp -r ranks-part ranks-one
expect_rc 0 ranks-restart mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2 \
  "$PFSPH" run --restart ranks-part --threads 1 --quiet --set time.max_steps=0
cmp ranks/series.csv ranks-part/series.csv || fail "(e) the 2-rank restart's series.csv differs"
expect_rc 0 ranks-one-restart "$PFSPH" run --restart ranks-one --threads 1 --quiet --set time.max_steps=0
/usr/bin/python3 - ranks-one "$RATE" <<'PY' || fail "(e) a 2-rank checkpoint on one process"
import csv, sys
rate = float(sys.argv[2])
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
assert float(rows[-1]["time"]) == 4000.0
for r in rows:
    t = float(r["time"])
    assert abs(float(r["water_source_in"]) - rate * t) <= 1e-13 * rate * max(t, 1.0), (t, r["water_source_in"])
    assert abs(float(r["water_drift"])) < 1e-9, (t, r["water_drift"])
PY

step "(f) check, and bad input"
expect_rc 0 check "$PFSPH" check "$RAIN" --threads 1 --json check.json
# (the flux over the box's 2 x 2 cm, as a soil physicist quotes it: q = 4.298e-6 m/s, 15.47 mm/h)
grep -qF "matrix source 'rain': gives 1.71933e-09 m^3/s (a flux of 4.298e-06 m/s, 15.47 mm/h, over the box's 0.0004 m^2 across gravity) over 32 free porous particles" check.out ||
  fail "(f) check's line: $(grep -i 'matrix' check.out)"
/usr/bin/python3 -c "import json,sys; s=json.load(open('check.json'))['matrix_source'][0]; sys.exit(0 if s['particles']==32 and s['name']=='rain' and abs(s['area']-4e-4)<1e-18 and abs(s['flux']-1.71933e-9/4e-4)<1e-18 else 1)" ||
  fail "(f) check.json's matrix_source: $(cat check.json)"
# (a schedule: its range as fluxes; 4e-10 m^3/s over 4e-4 m^2 is 3.6 mm/h)
expect_rc 0 check-sched "$PFSPH" check "$RAIN" --threads 1 \
  --set 'matrix_source.rain.rate={ schedule = [[0.0, 0.0], [600.0, 4.0e-10], [900.0, -2.0e-10]] }'
grep -qF "matrix source 'rain': gives 0 m^3/s (a flux of 0 m/s, 0 mm/h, over the box's 0.0004 m^2 across gravity) at t = 0 (its rate varies in time, from -1.8 to 3.6 mm/h)" check-sched.out ||
  fail "(f) check's line for a schedule: $(grep -i 'matrix' check-sched.out)"
# (with the Navier-Stokes part: check's fluid-cost probe, a fluid block, has no matrix for it)
expect_rc 0 coupled "$PFSPH" check "$RAIN" --threads 1 --set physics.navier_stokes=true --set fluid.c=1.0
grep -qF "matrix source 'rain': gives 1.71933e-09 m^3/s (a flux of 4.298e-06 m/s" coupled.out ||
  fail "(f) check of the coupled case: $(cat coupled.err)"
# (a rate meant as a flux in m/s: far above K_s over the 2 x 2 cm)
expect_rc 0 flux "$PFSPH" check "$RAIN" --threads 1 --set matrix_source.rain.rate=4.3e-6
err_has flux "[[matrix_source]] 'rain': its largest rate, 4.3e-06 m^3/s over the box's 0.0004 m^2 across gravity, is a flux of 0.01075 m/s (3.87e+04 mm/h), above the K_s of 'sand' (0.0001 m/s, 360 mm/h)"
no_warning check
# (a box reaching into the free-drainage slab: its 32 particles there get none of the rate)
expect_rc 0 over-drain "$PFSPH" check "$RAIN" --threads 1 --set 'matrix_source.rain.lo=[0,0,-0.01]'
err_has over-drain "[[matrix_source]] 'rain': its box holds 32 held porous particles (a fixed_head or free_drainage body), which get none of its rate: its 160 free porous particles share all of it"
expect_error lohi "e2e-matrix-source.toml" "matrix_source.rain.hi" "expected hi > lo on every axis" -- \
  "$PFSPH" check "$RAIN" --set 'matrix_source.rain.hi=[0.02, 0.02, 0.03]'
expect_error text "matrix_source.rain.rate" "expected a number (volumetric rate, m^3/s" -- \
  "$PFSPH" check "$RAIN" --set 'matrix_source.rain.rate="lots"'
expect_error norate "matrix_source.rain.rate" "expected { schedule = [[t, value], ...] }" -- \
  "$PFSPH" check "$RAIN" --set 'matrix_source.rain.rate={ schedule = [] }'
expect_error order "matrix_source.rain.rate" "times must increase" -- \
  "$PFSPH" check "$RAIN" --set 'matrix_source.rain.rate={ schedule = [[10.0, 1e-9], [5.0, 0.0]] }'
expect_error psimin "matrix_source.rain.psi_min" "expected a suction from -1e+06 m" -- \
  "$PFSPH" check "$RAIN" --set matrix_source.rain.psi_min=0.5
expect_error held "[[matrix_source]] 'rain'" "holds the centre of no free porous particle" -- \
  "$PFSPH" check "$RAIN" --set 'matrix_source.rain.lo=[0, 0, -0.02]' --set 'matrix_source.rain.hi=[0.02, 0.02, -0.01]'
err_lacks held "outside the domain"
# (a box above the column, e.g. given in cm: the message says it misses the domain)
expect_error outside "[[matrix_source]] 'rain'" "[0, 0, 4]-[2, 2, 5] (it lies outside the domain [0, 0, -0.02]-[0.02, 0.02, 0.05])" -- \
  "$PFSPH" check "$RAIN" --set 'matrix_source.rain.lo=[0, 0, 4]' --set 'matrix_source.rain.hi=[2, 2, 5]'
# (psi_min on a source that never takes water: no effect, said; not said for evaporation, (c))
expect_rc 0 psimin-rain "$PFSPH" check "$RAIN" --threads 1 --set matrix_source.rain.psi_min=-2
err_has psimin-rain "key 'matrix_source.rain.psi_min': psi_min limits an extraction only, but the rate is never negative"
err_lacks evap "psi_min limits an extraction only"
expect_error key "matrix_source" "flux" -- "$PFSPH" check "$RAIN" --set matrix_source.rain.flux=1
{ cat "$RAIN"; printf '[[matrix_source]]\nname = "pump"\nlo = [0.0, 0.0, 0.0]\nhi = [0.02, 0.02, 0.041]\nrate = -1e-9\n'; } > two.toml
expect_error overlap "two.toml" "matrix_source.pump.lo" "meets that of [[matrix_source]] 'rain'" -- "$PFSPH" check two.toml
{ cat "$CASE"; printf '[[matrix_source]]\nname = "rain"\nlo = [0.0, 0.0, 0.0]\nhi = [0.001, 0.001, 0.001]\nrate = 1e-9\n'; } > tiny.toml
expect_error nomatrix "tiny.toml" "[[matrix_source]] 'rain'" "no porous [[material]]" -- "$PFSPH" check tiny.toml

step "(g) rain above the K_s of the box's material: a loam over the sand"
# (20 mm of loam, K_s = 24.96 cm/day = 2.889e-6 m/s, Carsel and Parrish's, on the sand's
# column: the rain, q = 4.298e-6 m/s, is below the sand's K_s but above the loam's, so the
# loam saturates; the warning names it. Rain into the sand under it: no warning)
{ cat "$RAIN"; printf '[[material]]\nname = "loam"\nporous = true\ntheta_s = 0.43\ntheta_r = 0.078\nK_s = 2.8889e-6\nS_s = 1.0e-6\nvg_alpha = 3.6\nvg_n = 1.56\n'
  printf '[[body]]\nname = "loam"\nkind = "solid"\nmaterial = "loam"\nlo = [0.0, 0.0, 0.03]\nhi = [0.02, 0.02, 0.05]\npsi = -0.6\n'; } > layered.toml
LAYERS=(--set 'body.column.hi=[0.02, 0.02, 0.03]')
PONDS="[[matrix_source]] 'rain': its largest rate, 1.71933e-09 m^3/s over the box's 0.0004 m^2 across gravity, is a flux of 4.29833e-06 m/s (15.47 mm/h), above the K_s of 'loam' (2.8889e-06 m/s, 10.4 mm/h)"
expect_rc 0 loam "$PFSPH" check layered.toml --threads 1 "${LAYERS[@]}"
err_has loam "$PONDS" "the model has no ponding or runoff" "time step of the matrix saturated throughout"
# (a box across the interface: the loam's particles take their share, and pass it on through it)
expect_rc 0 straddle "$PFSPH" check layered.toml --threads 1 "${LAYERS[@]}" \
  --set 'matrix_source.rain.lo=[0.0, 0.0, 0.02]' --set 'matrix_source.rain.hi=[0.02, 0.02, 0.04]'
err_has straddle "above the K_s of 'loam'"
grep -qF "over 64 free porous particles" straddle.out || fail "(g) the straddling box's count: $(grep -i matrix straddle.out)"
expect_rc 0 sandbox "$PFSPH" check layered.toml --threads 1 "${LAYERS[@]}" \
  --set 'matrix_source.rain.lo=[0.0, 0.0, 0.0]' --set 'matrix_source.rain.hi=[0.02, 0.02, 0.025]'
no_warning sandbox
expect_rc 0 loam-run "$PFSPH" run layered.toml --out loam-run --threads 1 --quiet "${LAYERS[@]}" --set time.max_steps=5
err_has loam-run "$PONDS"
/usr/bin/python3 -c "import json,sys; sys.exit(0 if any(\"above the K_s of 'loam'\" in w for w in json.load(open('loam-run/run.json'))['warnings']) else 1)" ||
  fail "(g) run.json's warnings"
# (a restart says it again; one that lowers the rate below the loam's K_s does not)
expect_rc 0 loam-restart "$PFSPH" run --restart loam-run --threads 1 --quiet --set time.max_steps=8
err_has loam-restart "$PONDS"
expect_rc 0 loam-slower "$PFSPH" run --restart loam-run --threads 1 --quiet --set time.max_steps=10 --set matrix_source.rain.rate=1e-9
err_lacks loam-slower "above the K_s of 'loam'"

step "(h) analyze infiltration: the water as mm over the plan, the storage change"
expect_rc 0 ref-inf "$PFSPH" analyze infiltration ref --json ref-inf.json --series-csv ref-series.csv
# (the rain, rate t = 6.87732e-6 m^3 by 4000 s, is 17.1933 mm over the 2 x 2 cm plan)
grep -qF "matrix sources ([[matrix_source]]): gave 6.87732e-06 m^3 (17.1933 mm over the plan)" ref-inf.out ||
  fail "(h) the source's line: $(cat ref-inf.out)"
grep -qF "matrix storage change since t = 0 s: " ref-inf.out || fail "(h) the storage line: $(cat ref-inf.out)"
# (the sand starts at psi = -0.6 m, Se = 0.486: at --wet 0.45 it is "wetted" before any rain)
err_lacks ref-inf "already wetted"
expect_rc 0 ref-wet "$PFSPH" analyze infiltration ref --wet 0.45
err_has ref-wet "at the first snapshot (t = 0 s) 160 of the 160 porous particles are already wetted (Se >= 0.45; the largest Se 0.4856)"
/usr/bin/python3 - ref ref-inf.json ref-series.csv <<'PY' || fail "(h) analyze's balance"
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
j = json.load(open(sys.argv[2]))
gain = float(rows[-1]["water_matrix"]) - float(rows[0]["water_matrix"])
given = j["water_source_in"] + j["water_boundary_in"]
print(f"storage change {j['water_matrix_change']:.9g} m^3, rain + drain {given:.9g} m^3, plan {j['plan_area']:g} m^2")
assert j["water_matrix_change"] == gain and abs(j["plan_area"] - 4e-4) < 1e-18
assert abs(gain - given) < 1e-9 * j["water_source_in"], (gain, given)
out = list(csv.DictReader(open(sys.argv[3])))
assert len(out) == len(rows) and all(a["water_source_in"] and float(a["water_source_in"]) == float(b["water_source_in"]) for a, b in zip(out, rows))
PY
echo "PASS"

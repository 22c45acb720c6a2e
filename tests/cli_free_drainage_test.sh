#!/usr/bin/env bash
# End to end: a free-drainage boundary (a porous body with free_drainage = true,
# docs/case-format.md) on a Richards-only sand column, tests/data/e2e-free-drainage.toml:
# the column at psi = -0.5 m under a top slab held at -0.5 m, the drain below starting at
# psi = -3 m.
#  (a) the drain takes the column's head at once (not its own -3 m, which a fixed head
#      would keep): from t = 25 s on the drain takes what the top gives, and that flux is
#      the unit-gradient one, K(-0.5 m) A (van Genuchten-Mualem, computed here), within
#      2 %; the column keeps psi = -0.5 m; the balance stays exact;
#  (b) a restart mid-way writes the uninterrupted run's series.csv byte for byte;
#  (c) on 2 ranks (slabs along z) the same flux as one process, to 1e-5;
#  (d) free_drainage with fixed_head, with a psi schedule, or on an impermeable material:
#      exit 2 naming the key;
#  (e) a drain thinner than h and one with a gap to the matrix: check and run warn.
#
# Usage (ctest does this): bash tests/cli_free_drainage_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-free-drainage "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
DRAIN="$SRC/tests/data/e2e-free-drainage.toml"

step "(a) the unit-gradient flux"
expect_rc 0 ref "$PFSPH" run "$DRAIN" --out ref --threads 2 --quiet --set output.checkpoint_every=30
/usr/bin/python3 - ref "$PFSPH_TEST_DATA" <<'PY' || fail "(a) free drainage"
import csv, glob, math, sys
sys.path.insert(0, sys.argv[2])
from vtu_reader import read_vtu
def die(m): sys.exit(m)
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
# K(psi) of the sand (theta_s 0.35, theta_r 0.05, K_s 1e-4 m/s, alpha 3 1/m, n 2) at -0.5 m
n, a, Ks, psi = 2.0, 3.0, 1e-4, -0.5
m = 1 - 1 / n
se = (1 + (a * abs(psi)) ** n) ** -m
K = Ks * math.sqrt(se) * (1 - (1 - se ** (1 / m)) ** m) ** 2
flux = K * 0.02 * 0.02  # m^3/s through the 2 x 2 cm section
late = [r for r in rows if float(r["time"]) >= 25.0]
t0, t1 = float(late[0]["time"]), float(late[-1]["time"])
top = (float(late[-1]["water_boundary_in.top"]) - float(late[0]["water_boundary_in.top"])) / (t1 - t0)
drain = (float(late[-1]["water_boundary_in.drain"]) - float(late[0]["water_boundary_in.drain"])) / (t1 - t0)
print(f"K A = {flux:.5g} m^3/s; top gives {top:.5g}, drain takes {-drain:.5g} m^3/s")
assert abs(top / flux - 1) < 0.02, (top, flux)
assert abs(-drain / top - 1) < 1e-3, (drain, top)
assert all(abs(float(r["water_drift"])) < 1e-9 for r in rows)
last = sorted(glob.glob(sys.argv[1] + "/snapshots/snap_*.vtu"))[-1]
npts, time, stepno, arr = read_vtu(last, die)
pts = arr["Points"]
z = [pts[3 * k + 2] for k in range(npts)]
col = [arr["psi"][k] for k in range(npts) if 0.0 < z[k] < 0.3]
drained = [arr["psi"][k] for k in range(npts) if z[k] < 0.0]
assert max(abs(p + 0.5) for p in col) < 1e-3, (min(col), max(col))
assert max(abs(p + 0.5) for p in drained) < 1e-3, (min(drained), max(drained))
PY

step "(b) restarted at step 40 against uninterrupted"
expect_rc 0 part "$PFSPH" run "$DRAIN" --out part --threads 2 --quiet --set output.checkpoint_every=30 --set time.max_steps=40
expect_rc 0 part-restart "$PFSPH" run --restart part --threads 2 --quiet --set time.max_steps=0
cmp ref/series.csv part/series.csv || fail "(b) series.csv differs after the restart"

step "(c) 2 ranks against one process"
command -v mpirun >/dev/null || fail "mpirun not found (scripts/install-deps.sh installs openmpi-bin)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
expect_rc 0 ranks mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2 \
  "$PFSPH" run "$DRAIN" --out ranks --threads 1 --quiet --set run.decomposition_axis=z
/usr/bin/python3 - ref/series.csv ranks/series.csv <<'PY' || fail "(c) 2 ranks"
import csv, sys
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:3])
assert len(a) == len(b), (len(a), len(b))
for n in ["water_boundary_in.drain", "water_boundary_in.top"]:
    scale = max(abs(float(r[n])) for r in a)
    for x, y in zip(a, b):
        assert abs(float(x[n]) - float(y[n])) <= 1e-5 * scale, (x["step"], n, x[n], y[n])
PY

step "(c2) a drain that only drains reports no peak of its water at t = 0 (its maximum is its start, 0)"
expect_rc 0 drains "$PFSPH" run "$DRAIN" --out drains --threads 1 --quiet --set body.top.fixed_head=false \
  --set body.drain.psi=-0.5 --set time.max_steps=40
expect_rc 0 drains-infiltration "$PFSPH" analyze infiltration drains
grep -q "boundary: water in -" drains-infiltration.out || fail "(c2) the drain took no water: $(cat drains-infiltration.out)"
! grep -q "after a peak" drains-infiltration.out || fail "(c2) a peak at the start reported: $(grep peak drains-infiltration.out)"

step "(d) bad input"
expect_error both "free_drainage" "fixed_head" -- "$PFSPH" check "$DRAIN" --set body.drain.fixed_head=true
expect_error sched "body.drain" "psi" "free-drainage" -- \
  "$PFSPH" check "$DRAIN" --set 'body.drain.psi={ schedule = [[0, -3.0], [10, -1.0]] }'
expect_error imperm "free_drainage" "impermeable" -- \
  "$PFSPH" check "$SRC/tests/data/e2e-tiny.toml" --set body.walls.free_drainage=true
step "(e) a drain thinner than h, and one with a gap to the matrix, are warned of; the shipped one not"
expect_rc 0 shipped "$PFSPH" check "$DRAIN" --threads 1
! grep -q "free_drainage)" shipped.err || fail "(e) the 4-layer drain warned of: $(cat shipped.err)"
expect_rc 0 thin "$PFSPH" check "$DRAIN" --threads 1 --set 'body.drain.lo=[0,0,-0.005]' --set 'domain.lo=[0,0,-0.005]'
err_has thin "body 'drain' (line 33, free_drainage): every one of its 16 particles has free matrix within h = 0.0171 m, so it is thinner than h"
expect_rc 0 gap "$PFSPH" check "$DRAIN" --threads 1 --set 'body.column.lo=[0,0,0.02]'
err_has gap "body 'drain' (line 33, free_drainage): none of its 64 particles has a free porous particle within h = 0.0171 m: it drains nothing"
expect_rc 0 gap-run "$PFSPH" run "$DRAIN" --out gap-run --threads 1 --quiet --set 'body.column.lo=[0,0,0.02]' --set time.max_steps=2
/usr/bin/python3 -c "import json,sys; w=json.load(open('gap-run/run.json'))['warnings']; sys.exit(0 if any('drains nothing' in x for x in w) else 1)" ||
  fail "(e) run.json lacks the gap warning"
echo "PASS"

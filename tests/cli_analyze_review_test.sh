#!/usr/bin/env bash
# End to end: fixes from a review of `pfsph analyze`.
#  - a restart's --set values apply after its time: overrides.txt gets a marker line, and
#    contact-angle's s_sf, droplet-pressure's s_ff, sliding's mu and front's K_s of the
#    snapshots before the restart use the values before it; a comment line is accepted;
#  - droplet-pressure (and contact-angle's surface) of a later snapshot of a run with
#    output.solids_every_snapshot = false takes the solids from the run's first snapshot (or
#    warns when there is none), walls read from a file whose Masses comments name them too;
#  - sliding leaves out snapshots without fluid;
#  - sliding's Bo_measured volume is N m0/rho_core (the droplet's core density);
#  - --from after --to is refused up front (contact-angle over a run, front, sliding);
#  - front: an uphill --flow-axis in an inclined fracture is refused;
#  - front: --no-tips holds with --min-cluster;
#  - infiltration: a plan of 1e8 columns or an inverted plan names --lateral-lo/--lateral-hi;
#  - head-profile's and infiltration's default axis follow a gravity.g_schedule (static g = 0).
#
# Usage (ctest does this): bash tests/cli_analyze_review_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-review "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3
RUN=(--threads 1 --quiet --set output.snapshot_every=1e-4)
# expect_error LABEL TEXT COMMAND...: exit 2 and TEXT in its stderr
expect_error() {
  local label=$1 text=$2
  shift 2
  expect_rc 2 "$label" "$@"
  grep -qF -- "$text" "$label.err" || fail "$label: expected '$text' in: $(cat "$label.err")"
}
num() { $PY -c "import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

# ------------------------------------------------------------------------------------ (a)
step "(a) a restart's --set values apply after the restart's time"
expect_rc 0 run "$PFSPH" run "$CASE" --out r "${RUN[@]}" --set time.max_steps=20
cp r/overrides.txt before.overrides
expect_rc 0 restart "$PFSPH" run --restart r --threads 1 --quiet --set time.max_steps=40 \
  --set material.wall.s_sf=3e-5 --set fluid.s_ff=4e-5 --set fluid.mu=2.592e-3
# the marker: the checkpoint's time and step (the last snapshot before the restart)
T=$($PY - <<'PY'
import re, xml.etree.ElementTree as ET
ov = open("r/overrides.txt").read().splitlines()
assert sorted(ov[:2]) == ["output.snapshot_every=1e-4", "time.max_steps=20"], ov
m = re.fullmatch(r"# restart at t = (\S+) s, step 20: the values below apply after this time", ov[2])
assert m, ov[2]
assert ov[3:] == ["time.max_steps=40", "material.wall.s_sf=3e-5", "fluid.s_ff=4e-5", "fluid.mu=2.592e-3"], ov
t = float(m.group(1))
times = [float(d.get("timestep")) for d in ET.parse("r/snapshots.pvd").getroot().iter("DataSet")]
assert t in times and any(x < t for x in times) and any(x > t for x in times), (t, times)
print(repr(t))
PY
) || fail "(a) r/overrides.txt: $(cat r/overrides.txt)"

# contact-angle over the run: s_sf 1e-5 up to the restart (its own snapshot too), 3e-5 after
expect_rc 0 ca "$PFSPH" analyze contact-angle r --surface-y 0 --csv ca.csv
$PY - "$T" <<'PY' || fail "(a) contact-angle's s_sf: $(cat ca.csv)"
import csv, sys
T = float(sys.argv[1])
rows = list(csv.DictReader(open("ca.csv")))
before = [float(r["s_sf_wall"]) for r in rows if float(r["time"]) <= T]
after = [float(r["s_sf_wall"]) for r in rows if float(r["time"]) > T]
assert before and after, rows
assert all(v == 1e-5 for v in before) and all(v == 3e-5 for v in after), (before, after)
PY

# droplet-pressure of a snapshot before the restart: as in a run directory holding only the
# values before it (and not as with the values after it: the s_ff change shows)
mkdir -p old/snapshots new/snapshots
cp r/case.toml old/ && cp before.overrides old/overrides.txt
cp r/case.toml new/ && grep -v '^#' r/overrides.txt > new/overrides.txt
cp r/snapshots/snap_000002.vtu old/snapshots/ && cp r/snapshots/snap_000002.vtu new/snapshots/
expect_rc 0 dp "$PFSPH" analyze droplet-pressure r/snapshots/snap_000002.vtu --json dp.json
expect_rc 0 dp-old "$PFSPH" analyze droplet-pressure old/snapshots/snap_000002.vtu --json dp-old.json
expect_rc 0 dp-new "$PFSPH" analyze droplet-pressure new/snapshots/snap_000002.vtu --json dp-new.json
[[ $(num dp.json P_virial) == $(num dp-old.json P_virial) ]] ||
  fail "(a) droplet-pressure before the restart: P_virial $(num dp.json P_virial), expected the old s_ff's $(num dp-old.json P_virial)"
[[ $(num dp.json P_virial) != $(num dp-new.json P_virial) ]] || fail "(a) the s_ff change does not show in P_virial"

# sliding's mu and front's K_s (from run.json's case: the values after the restart) at --from
expect_rc 0 sl-before "$PFSPH" analyze sliding r --direction x --from 1e-4 --to 4e-4 --json sl-before.json
expect_rc 0 sl-all "$PFSPH" analyze sliding r --direction x --json sl-all.json
[[ $(num sl-before.json mu) == 0.001296 && $(num sl-all.json mu) == 0.002592 ]] ||
  fail "(a) sliding's mu: $(num sl-before.json mu) from before the restart, $(num sl-all.json mu) without --from"
expect_rc 0 fr-before "$PFSPH" analyze front r --no-tips --aperture 1e-3 --from 1e-4 --json fr-before.json
expect_rc 0 fr-all "$PFSPH" analyze front r --no-tips --aperture 1e-3 --json fr-all.json
$PY -c "
import json, sys
a, b = (json.load(open(f))['K_s'] for f in ('fr-before.json', 'fr-all.json'))
sys.exit(0 if abs(a / b - 2) < 1e-12 else 1)" || fail "(a) front's K_s before the restart (mu halved): not twice the K_s after"

# a comment in overrides.txt is not a --set value (a restart reads past it)
echo "# a note of the user's" >> r/overrides.txt
expect_rc 0 restart-comment "$PFSPH" run --restart r --threads 1 --quiet --set time.max_steps=42

# ------------------------------------------------------------------------------------ (b)
step "(b) droplet-pressure with output.solids_every_snapshot = false"
expect_rc 0 run2 "$PFSPH" run "$CASE" --out r2 "${RUN[@]}" --set time.max_steps=20 \
  --set output.solids_every_snapshot=false
expect_rc 0 dp-r2 "$PFSPH" analyze droplet-pressure r2/snapshots/snap_000002.vtu --json dp-r2.json
[[ $(num dp-r2.json P_virial) == $(num dp.json P_virial) ]] ||
  fail "(b) P_virial $(num dp-r2.json P_virial) without the walls, expected $(num dp.json P_virial) (walls from the first snapshot)"
grep -q "warning: .* solid particles lie within" dp-r2.err || fail "(b) no near-wall warning: $(cat dp-r2.err)"
# contact-angle of that snapshot takes its surface from the first snapshot's solids too (the
# top of the box's lid here, where no droplet sits: the same failure as with the walls in the
# snapshot, where it had found no solid particles at all)
expect_rc 2 ca-r "$PFSPH" analyze contact-angle r/snapshots/snap_000002.vtu
expect_rc 2 ca-r2 "$PFSPH" analyze contact-angle r2/snapshots/snap_000002.vtu
grep -q "the surface y = 0.0028 m (the top of all solid particles' cells) lies above the droplet" ca-r.err ||
  fail "(b) contact-angle r: $(cat ca-r.err)"
grep -q "the surface y = 0.0028 m (the top of all solid particles' cells) lies above the droplet" ca-r2.err ||
  fail "(b) contact-angle without the walls in the snapshot: $(cat ca-r2.err)"
cp r2/snapshots/snap_000002.vtu lone.vtu
expect_rc 0 dp-lone "$PFSPH" analyze droplet-pressure lone.vtu --case r2/case.toml --json dp-lone.json
grep -q "warning: lone.vtu holds no solid particles, but the case has solid bodies" dp-lone.err ||
  fail "(b) a snapshot without its walls and no run to take them from: no warning: $(cat dp-lone.err)"
# (the walls read from a LAMMPS file whose Masses comments name the types, no `types` or
# `kind`: solids all the same, which the first snapshot has; they had been missed)
expect_rc 0 export-all "$PFSPH" export "$CASE" --out all.data
sed -e '/^\[\[body\]\]/,$d' "$CASE" > from-file.toml
printf '[[body]]\nname = "all"\nshape = "file"\nfile = "%s/all.data"\n' "$PWD" >> from-file.toml
expect_rc 0 run3 "$PFSPH" run from-file.toml --out r3 "${RUN[@]}" --set time.max_steps=20 \
  --set output.solids_every_snapshot=false
expect_rc 0 dp-r3 "$PFSPH" analyze droplet-pressure r3/snapshots/snap_000002.vtu --json dp-r3.json
[[ $(num dp-r3.json P_virial) == $(num dp.json P_virial) ]] ||
  fail "(b) file walls: P_virial $(num dp-r3.json P_virial), expected $(num dp.json P_virial) (walls from the first snapshot)"

# ------------------------------------------------------------------------------------ (c), (d)
cat > make_runs.py <<'PY'
import json, math, os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_writer import vtu

def write_run(out, frames, case):
    os.makedirs(os.path.join(out, "snapshots"), exist_ok=True)
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for k, (t, pos, typ, vel) in enumerate(frames):
        name = f"snapshots/snap_{k:06d}.vtu"
        vtu(os.path.join(out, name), t, pos, typ, vel)
        lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    open(os.path.join(out, "snapshots.pvd"), "w").write("\n".join(lines))
    json.dump({"status": "finished", "case": case}, open(os.path.join(out, "run.json"), "w"), indent=2)

dx = 1e-3
base = {"particles": {"dx": dx, "h": 3.4 * dx, "rho0": 1000.0}, "fluid": {"mu": 1.0e-3},
        "gravity": {"g": [0, -9.81, 0]}}
# sliding: a 5 x 4 x 5 block at 0.02 m/s along x, from t = 0.1 s on; before, the droplet was
# not in yet (no fluid, the surface's particles only), and at 0.3 s a snapshot without fluid
surface = [((i + 0.5) * dx, -0.5 * dx, (k + 0.5) * dx) for i in range(10) for k in range(5)]
def slide_frame(t, fluid=True):
    pos = list(surface); typ = [1] * len(pos); vel = [(0, 0, 0)] * len(pos)
    if fluid:
        for i in range(5):
            for j in range(4):
                for k in range(5):
                    pos.append(((i + 0.5) * dx + 0.02 * t, (j + 0.5) * dx, (k + 0.5) * dx)); typ.append(0); vel.append((0.02, 0, 0))
    return (t, pos, typ, vel)
case = dict(base, domain={"lo": [0, -0.01, 0], "hi": [0.02, 0.01, 0.005], "periodic": [False, False, False]}, body=[])
write_run("slide", [slide_frame(0.0, fluid=False)] + [slide_frame(t, fluid=(t != 0.3)) for t in (0.1, 0.2, 0.3, 0.4, 0.5)], case)

# an inclined fracture (30 deg about x; v = y cos phi - z sin phi up its plane): a column of
# water down the plane from the walls' top, and a detached slug further down
phi = math.radians(30)
e_v = (0.0, math.cos(phi), -math.sin(phi)); e_w = (0.0, math.sin(phi), math.cos(phi))
def at(u, v, w): return (u, v * e_v[1] + w * e_w[1], v * e_v[2] + w * e_w[2])
wall = [at((i + 0.5) * dx, (j + 0.5) * dx, w) for i in range(20) for j in range(100) for w in (-0.5e-3, 2.5e-3)]
def inclined_frame(t):
    pos = list(wall); typ = [1] * len(pos); vel = [(0, 0, 0)] * len(pos)
    for m in range(int(round(0.1 * t / dx)) + 1):
        for i in range(20):
            pos.append(at((i + 0.5) * dx, 99.5e-3 - m * dx, 1e-3)); typ.append(0); vel.append((0, -0.1 * e_v[1], -0.1 * e_v[2]))
    for m in range(10):  # the slug, 20 mm below the column's front, at 0.2 m/s
        for i in (4, 5):
            pos.append(at((i + 0.5) * dx, 99.5e-3 - 0.1 * t - 20e-3 - 0.1 * t - m * dx, 1e-3)); typ.append(0)
            vel.append((0, -0.2 * e_v[1], -0.2 * e_v[2]))
    return (t, pos, typ, vel)
frac = {"name": "fracture", "kind": "solid", "shape": "fracture",
        "fracture": {"origin": [0, 0, 0], "width": 0.02, "length": 0.1, "aperture": 2e-3, "inclination_deg": 30.0}}
case = dict(base, domain={"lo": [0, -0.1, -0.1], "hi": [0.02, 0.1, 0.1], "periodic": [True, False, False]}, body=[frac])
write_run("inclined", [inclined_frame(t) for t in (0.0, 0.05, 0.1, 0.15, 0.2)], case)
PY
$PY make_runs.py

step "(c) sliding: snapshots without fluid are left out"
expect_rc 0 sl-empty "$PFSPH" analyze sliding slide --direction x --from 0.1 --json sl-empty.json
$PY -c "
import json, sys
j = json.load(open('sl-empty.json'))
sys.exit(0 if abs(j['v'] - 0.02) < 1e-6 and j['n_window'] == 4 and len(j['series']) == 4 else 1)" ||
  fail "(c) sliding over the snapshots with fluid: $(cat sl-empty.out)"
grep -q "snap_000000.vtu (t = 0 s): no fluid particles; left out (outside the window)" sl-empty.err &&
  grep -q "snap_000003.vtu (t = 0.3 s): no fluid particles; left out$" sl-empty.err ||
  fail "(c) no note of the snapshots left out: $(cat sl-empty.err)"

step "(c) sliding's Bo_measured: V from the droplet's core density"
# (the R = 0.5 mm droplet at rest: sum m0/rho_i over all particles was 16 % above N dx^3)
expect_rc 0 flat "$PFSPH" run "$SRC/cases/droplet-flat.toml" --out flat --threads 1 --quiet --set time.max_steps=2 \
  --set time.end=0 --set output.snapshot_every=1e-9
expect_rc 0 sl-flat "$PFSPH" analyze sliding flat --direction x --json sl-flat.json
$PY -c "
import json, sys
j = json.load(open('sl-flat.json'))
sys.exit(0 if abs(j['volume_measured'] / j['volume'] - 1) < 0.01 else 1)" ||
  fail "(c) volume_measured $(num sl-flat.json volume_measured) m^3, N dx^3 = $(num sl-flat.json volume) m^3"

step "(c) --from after --to"
expect_error from-to-ca "--from 1 is after --to 0" "$PFSPH" analyze contact-angle r --from 1 --to 0
expect_error from-to-front "--from 1 is after --to 0" "$PFSPH" analyze front inclined --from 1 --to 0
expect_error from-to-sliding "--from 1 is after --to 0" "$PFSPH" analyze sliding slide --direction x --from 1 --to 0

step "(d) front: an uphill --flow-axis in an inclined fracture"
expect_error uphill "--flow-axis +y: the flow direction (0, 1, 0) points uphill" \
  "$PFSPH" analyze front inclined --flow-axis +y --sections 4
grep -qF "gravity (0, -9.81, 0)" uphill.err || fail "(d) the uphill message does not give the gravity: $(cat uphill.err)"

step "(d) front: --no-tips with --min-cluster"
expect_rc 0 tips "$PFSPH" analyze front inclined --sections 4 --min-cluster 3 --json tips.json
expect_rc 0 no-tips "$PFSPH" analyze front inclined --sections 4 --min-cluster 3 --no-tips --json no-tips.json
[[ $(num tips.json n_tips) -gt 0 ]] || fail "(d) the slug is no fingertip without --no-tips: $(cat tips.out)"
[[ $(num no-tips.json n_tips) -eq 0 ]] && ! grep -q "fingertips" no-tips.out ||
  fail "(d) --no-tips --min-cluster 3 still found $(num no-tips.json n_tips) fingertips"

# ------------------------------------------------------------------------------------ (e)
step "(e) infiltration's plan options"
COLUMN="$SRC/validation/cases/water-column-infiltration.toml"
expect_rc 0 col "$PFSPH" run "$COLUMN" --out col --quiet --threads 1 --set time.max_steps=2 --set time.end=0
expect_error plan-huge "--lateral-lo/--lateral-hi: the plan [-10, 10] x [-10, 10] m spans 1e+08 columns" \
  "$PFSPH" analyze infiltration col --lateral-lo -10 -10 --lateral-hi 10 10
grep -q "bad_alloc" plan-huge.err && fail "(e) std::bad_alloc: $(cat plan-huge.err)"
expect_error plan-inverted "--lateral-lo 1 1 --lateral-hi 0 0: expected hi > lo" \
  "$PFSPH" analyze infiltration col --lateral-lo 1 1 --lateral-hi 0 0

step "(e) the default axis of head-profile and infiltration under a gravity schedule"
# static g = 0, the schedule's g from t = 1 s on (after the last snapshot): its first nonzero point
cp -r col colg
$PY - <<'PY'
import json
j = json.load(open("colg/run.json"))
j["case"]["gravity"] = {"g": [0, 0, 0], "g_schedule": [[0.5, [0, 0, 0]], [1.0, [0, -9.81, 0]]]}
json.dump(j, open("colg/run.json", "w"))
PY
expect_rc 0 hp-sched "$PFSPH" analyze head-profile colg
grep -q "elevation e along +y" hp-sched.out || fail "(e) head-profile's axis: $(cat hp-sched.out)"
expect_rc 0 inf-sched "$PFSPH" analyze infiltration colg
grep -q "depth axis: -y into the matrix" inf-sched.out || fail "(e) infiltration's axis: $(cat inf-sched.out)"

echo "cli-analyze-review: ok"

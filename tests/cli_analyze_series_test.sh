#!/usr/bin/env bash
# End to end: `pfsph analyze front`, `pfsph analyze sliding` and `pfsph analyze contact-angle`
# over a run, on small generated run directories (snapshots.pvd + VTU files + run.json written
# here in the pfsph layout) with known answers: section fronts moving at 0.1, 0.2, 0.3, 0.4 m/s
# in a periodic 2 cm wide fracture, a rigid droplet sliding at 0.02 m/s down a 30-degree
# surface, and sessile caps of 90, 120 and 60 degrees under an s_sf schedule. Checks the printed summary, the
# CSV and JSON files, the defaults taken from run.json, and the errors (exit code 2).
#
# Usage (ctest does this): bash tests/cli_analyze_series_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-series "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3

# Writer of pfsph-layout VTU files (appended raw, UInt64 headers) and .pvd collections.
cat > make_runs.py <<'PY'
import json, math, os, struct, sys

def write_vtu(path, t, pos, typ, vel, rho):
    n = len(pos)
    arrays = []  # (section, xml attributes, bytes)
    arrays.append(("FieldData", 'type="Float64" Name="TIME" NumberOfTuples="1"', struct.pack("<d", t)))
    arrays.append(("PointData", 'type="UInt8" Name="type" NumberOfComponents="1"', struct.pack(f"<{n}B", *typ)))
    arrays.append(("PointData", 'type="Float32" Name="velocity" NumberOfComponents="3"',
                   struct.pack(f"<{3*n}f", *[c for v in vel for c in v])))
    arrays.append(("PointData", 'type="Float32" Name="density" NumberOfComponents="1"', struct.pack(f"<{n}f", *rho)))
    arrays.append(("Points", 'type="Float64" Name="Points" NumberOfComponents="3"',
                   struct.pack(f"<{3*n}d", *[c for p in pos for c in p])))
    head, data, off = [], b"", 0
    head.append('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" '
                'byte_order="LittleEndian" header_type="UInt64">\n<UnstructuredGrid>\n')
    section = None
    def close():
        if section: head.append(f"</{section}>\n")
    for sec, attrs, raw in arrays:
        if sec != section:
            close()
            if sec == "PointData": head.append(f'<Piece NumberOfPoints="{n}" NumberOfCells="0">\n')
            section = sec
            head.append(f"<{sec}>\n")
        head.append(f'<DataArray {attrs} format="appended" offset="{off}"/>\n')
        block = struct.pack("<Q", len(raw)) + raw
        data += block
        off += len(block)
    close()
    head.append('</Piece>\n</UnstructuredGrid>\n<AppendedData encoding="raw">\n_')
    with open(path, "wb") as f:
        f.write("".join(head).encode() + data + b"\n</AppendedData>\n</VTKFile>\n")

def write_run(out, frames, case):
    os.makedirs(os.path.join(out, "snapshots"), exist_ok=True)
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for k, (t, pos, typ, vel, rho) in enumerate(frames):
        name = f"snapshots/snap_{k:06d}.vtu"
        write_vtu(os.path.join(out, name), t, pos, typ, vel, rho)
        lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    open(os.path.join(out, "snapshots.pvd"), "w").write("\n".join(lines))
    if case is not None:
        json.dump({"status": "finished", "case": case}, open(os.path.join(out, "run.json"), "w"), indent=2)

dx = 1e-3
# --- fracture: walls at z = +-1.5 mm, x in [0, 20) mm (periodic), y from -0.5 mm down to -99.5 mm.
solid = [((i + 0.5) * dx, -(j + 0.5) * dx, zs) for i in range(20) for j in range(100) for zs in (-1.5e-3, 1.5e-3)]
speeds = [0.1, 0.2, 0.3, 0.4]          # per 5 mm section
origin = -0.5e-3                        # top of the walls (default inlet)
def fracture_frame(t, with_solid=True, fluid=True):
    pos, typ, vel = [], [], []
    if with_solid:
        pos += solid; typ += [1] * len(solid); vel += [(0, 0, 0)] * len(solid)
    for k, v in enumerate(speeds if fluid else []):
        front = v * t
        m = 0
        while front - m * dx >= -1e-12:
            s = front - m * dx
            for i in range(5 * k, 5 * k + 5):
                pos.append(((i + 0.5) * dx, origin - s, 0.0)); typ.append(0); vel.append((0, -v, 0))
            m += 1
    return (t, pos, typ, vel, [1000.0] * len(pos))
case = {"particles": {"dx": dx, "h": 3.4 * dx, "rho0": 1000.0}, "fluid": {"mu": 1.0e-3},
        "gravity": {"g": [0, -9.81, 0]},
        "domain": {"lo": [0, -0.1, -0.003], "hi": [0.02, 0.01, 0.003], "periodic": [True, False, False]},
        "body": []}
times = [0.0, 0.05, 0.1, 0.15, 0.2]
write_run("fracture", [fracture_frame(t, with_solid=(t == 0)) for t in times], case)
write_run("dry", [fracture_frame(t, fluid=False) for t in times], case)

# --- droplet: a 10 x 6 x 8 block sliding at 0.02 m/s along (cos 30, -sin 30, 0).
a = math.radians(30)
e = (math.cos(a), -math.sin(a), 0.0)
block = [(i * 1e-4, j * 1e-4, k * 1e-4) for i in range(10) for j in range(6) for k in range(8)]
def drop_frame(t):
    d = [0.02 * t * c for c in e]
    pos = [(p[0] + d[0], p[1] + d[1], p[2] + d[2]) for p in block]
    return (t, pos, [0] * len(pos), [tuple(0.02 * c for c in e)] * len(pos), [1000.0] * len(pos))
dcase = {"particles": {"dx": 1e-4, "h": 3.4e-4, "rho0": 1000.0}, "fluid": {"mu": 1.0e-3},
         "gravity": {"g": [0, -9.81, 0]},
         "body": [{"name": "incline", "kind": "solid", "shape": "surface",
                   "surface": {"type": "flat", "inclination_deg": 30.0}}]}
write_run("droplet", [drop_frame(1e-3 * k) for k in range(6)], dcase)

# --- the same droplet moving along +x on a horizontal surface, gravity vertical at t = 0 and
# tilted 30 degrees towards +x by a gravity schedule (time-dependent g) from 1 ms on.
def flat_frame(t):
    pos = [(p[0] + 0.02 * t, p[1], p[2]) for p in block]
    return (t, pos, [0] * len(pos), [(0.02, 0.0, 0.0)] * len(pos), [1000.0] * len(pos))
gt = [9.81 * math.sin(a), -9.81 * math.cos(a), 0.0]
# mu doubles over the first ms by a schedule too (the window's mu counts).
tcase = {"particles": {"dx": 1e-4, "h": 3.4e-4, "rho0": 1000.0},
         "fluid": {"mu": 1.0e-3, "mu_schedule": [[0.0, 1.0e-3], [1e-3, 2.0e-3]]},
         "gravity": {"g": [0, -9.81, 0], "g_schedule": [[0.0, [0, -9.81, 0]], [1e-3, gt]]},
         "body": [{"name": "floor", "kind": "solid", "shape": "surface",
                   "surface": {"type": "flat", "inclination_deg": 0.0}}]}
write_run("tilted", [flat_frame(1e-3 * k) for k in range(6)], tcase)
# --- sessile caps on a slab (dx = 50 um): 90, 120 and 60 degrees at 0, 1 and 2 ms, with the
# substrate's s_sf ramped 0 -> 2e-6 over the 2 ms by a schedule in the run's case.toml.
cdx, cR = 5e-5, 8e-4
slab = [((i + 0.5) * cdx, -(j + 0.5) * cdx, (k + 0.5) * cdx)
        for i in range(-30, 30) for j in range(3) for k in range(-30, 30)]
def cap_frame(t, theta):
    yc = -cR * math.cos(math.radians(theta))
    n = int(cR / cdx) + 2
    cap = [(i * cdx, (j + 0.5) * cdx, k * cdx) for i in range(-n, n + 1) for j in range(2 * n + 3)
           for k in range(-n, n + 1) if i * i * cdx ** 2 + ((j + 0.5) * cdx - yc) ** 2 + k * k * cdx ** 2 < cR ** 2]
    pos = slab + cap
    typ = [1] * len(slab) + [0] * len(cap)
    return (t, pos, typ, [(0, 0, 0)] * len(pos), [1000.0] * len(pos))
write_run("sessile", [cap_frame(0.0, 90.0), cap_frame(1e-3, 120.0), cap_frame(2e-3, 60.0)], None)
open("sessile/case.toml", "w").write("""
[case]
name = "sessile-test"
[domain]
lo = [-1.6e-3, -1.6e-4, -1.6e-3]
hi = [1.6e-3, 1.7e-3, 1.6e-3]
[particles]
dx = 5.0e-5
h = 1.71e-4
[fluid]
c = 4.5
gamma = 3.0
mu = 1.296e-3
s_ff = 3.5e-6
[[material]]
name = "substrate"
s_sf = { schedule = [[0.0, 0.0], [2.0e-3, 2.0e-6]] }
[time]
end = 2.0e-3
[[body]]
name = "slab"
kind = "solid"
shape = "box"
material = "substrate"
lo = [-1.5e-3, -1.5e-4, -1.5e-3]
hi = [1.5e-3, 0.0, 1.5e-3]
""")
# --- the same with the droplet falling at first: a sphere 0.3 mm above the slab at t = 0
# (180 degrees, no base: listed, but not in the window's mean), then the 120 and 60 degree caps.
def falling_frame(t):
    t0, pos, typ, v, rho = cap_frame(t, 180.0)
    n = len(slab)
    lifted = pos[:n] + [(x, y + 3e-4 + 2 * cR, z) for (x, y, z) in pos[n:]]
    return (t0, lifted, typ, v, rho)
write_run("landing", [falling_frame(0.0), cap_frame(1e-3, 120.0), cap_frame(2e-3, 60.0)], None)
open("landing/case.toml", "w").write(open("sessile/case.toml").read().replace("hi = [1.6e-3, 1.7e-3, 1.6e-3]",
                                                                                "hi = [1.6e-3, 3.0e-3, 1.6e-3]"))
PY
$PY make_runs.py

cat > check.py <<'PY'
import csv, json, math, sys
def fail(m): print("FAIL: " + m, file=sys.stderr); sys.exit(1)
def near(a, b, tol, what):
    if a is None or not math.isfinite(a) or abs(a - b) > tol: fail(f"{what}: {a}, expected {b} (+-{tol})")
what = sys.argv[1]
if what == "front":
    j = json.load(open("front.json"))
    near(j["width_lo"], 0.0, 1e-15, "width_lo (periodic domain)"); near(j["width_hi"], 0.02, 1e-15, "width_hi")
    near(j["origin"], -0.5e-3, 1e-12, "origin (top of the walls)")
    near(j["v_mean"], 0.25, 1e-6, "v_mean (Eq. 5.25)")
    near(j["s"], math.sqrt(0.0125), 1e-6, "s")
    near(j["q"], 4e-6 / (2e-3 * 0.02), 1e-9, "q (Eq. 5.26)")
    near(j["v_norm"], 0.25 / 2e-3, 1e-3, "v* (Eq. 5.27)")
    near(j["K_s"], 2e-3**2 / 12 * 1000 * 9.81 / 1.0e-3, 1e-9, "K_s with mu from run.json")
    near(j["arrival"], 0.125, 1e-6, "arrival at 50 mm")
    arr = [s["arrival"] for s in j["section"]]
    if arr[0] is not None or arr[1] is not None: fail(f"slow sections should not arrive: {arr}")
    near(arr[2], 0.15 + 0.005 / 0.015 * 0.05, 1e-6, "section 3 arrival"); near(arr[3], 0.125, 1e-6, "section 4 arrival")
    rows = list(csv.DictReader(open("front.csv")))
    if len(rows) != 4: fail(f"front.csv has {len(rows)} rows")
    for r, v in zip(rows, [0.1, 0.2, 0.3, 0.4]): near(float(r["v_sec"]), v, 1e-6, f"v_sec of section {r['section']}")
    fr = list(csv.DictReader(open("fronts.csv")))
    if len(fr) != 5 or list(fr[0].keys())[-1] != "z_4": fail("fronts.csv: expected 5 rows and columns up to z_4")
    near(float(fr[-1]["front_max"]), 0.08, 1e-9, "front_max at 0.2 s")
    if len(j["series"]) != 5: fail("json series length")
    # sections holding 5 particles or more 12.5-37.5 mm below the inlet (the middle half of
    # the 50 mm to the plane), each a 5-wide column down to its front v t
    wet = [s["wet_fraction"] for s in j["series"]]
    if wet != [0.0, 0.5, 0.75, 1.0, 1.0]: fail(f"wet_fraction per snapshot: {wet}")
    if [float(r["wet_fraction"]) for r in fr] != wet: fail("fronts.csv's wet_fraction differs from the JSON's")
    for r, s in zip(fr, j["series"]):  # (the JSON's series holds the --fronts-csv counts too)
        if [int(r["n_fluid"]), int(r["n_counted"])] != [s.get("n_fluid"), s.get("n_counted")]:
            fail(f"json series counts {s.get('n_fluid')}, {s.get('n_counted')} against fronts.csv's {r['n_fluid']}, {r['n_counted']}")
elif what == "sliding":
    j = json.load(open("sliding.json"))
    near(j["alpha_deg"], 30.0, 1e-9, "alpha from the surface's inclination")
    near(j["direction"][0], math.cos(math.radians(30)), 1e-9, "downhill x")
    near(j["v"], 0.02, 1e-6, "steady velocity"); near(j["v_centroid_fit"], 0.02, 1e-6, "centroid fit")
    near(j["Ca"], 1.0e-3 * 0.02 / 0.07314, 1e-9, "Ca (Eq. 4.29) with mu from run.json")
    V = 480 * 1e-12
    Bo = 1000 * 9.81 * V ** (2 / 3) / 0.07314
    near(j["Bo"], Bo, 1e-9 * Bo, "Bo (Eq. 4.30)"); near(j["Bo_sin_alpha"], Bo / 2, 1e-9 * Bo, "Bo sin(alpha)")
    rows = list(csv.DictReader(open("sliding.csv")))
    if len(rows) != 6: fail(f"sliding.csv has {len(rows)} rows")
    for r in rows: near(float(r["v_centroid"]), 0.02, 1e-5, "differenced centroid velocity")
elif what == "sessile":
    rows = list(csv.DictReader(open("angles.csv")))
    if len(rows) != 3: fail(f"angles.csv has {len(rows)} rows, expected 3")
    for r, th, ssf in zip(rows, [90.0, 120.0, 60.0], [0.0, 1e-6, 2e-6]):
        near(float(r["theta_mean_deg"]), th, 3.0, f"theta_mean at t = {r['time']}")
        near(float(r["s_sf_substrate"]), ssf, 1e-12, f"s_sf from the schedule at t = {r['time']}")
    j = json.load(open("angles.json"))
    if j["n_fitted"] != 2 or len(j["series"]) != 2: fail(f"--from 1e-3 should keep 2 snapshots: {j['n_fitted']}")
    near(j["theta_mean_deg"], 90.0, 3.0, "window mean of 120 and 60")
    near(j["drift_deg"], -60.0, 6.0, "drift over the window")
    near(j["surface_y"], 0.0, 1e-12, "surface: top of the slab's lattice cells")
else:
    fail(f"check.py: unknown check {what!r}")
PY

step "analyze front: known section speeds"
"$PFSPH" analyze front fracture --sections 4 --plane -0.0505 --aperture 2e-3 --Q 4e-6 \
  --json front.json --csv front.csv --fronts-csv fronts.csv --tips-csv tips.csv > front.txt \
  || { cat front.txt; fail "analyze front exited with $?"; }
grep -q "v_mean (Eq. 5.25): 0.25 m/s" front.txt || { cat front.txt; fail "summary lacks v_mean = 0.25"; }
grep -q "arrival at y = -0.0505 m" front.txt || { cat front.txt; fail "summary lacks the arrival line"; }
grep -q "wetted sections at t = 0.2 s: 1 of the 4 (5 or more fluid particles between 0.0125 and 0.0375 m from the inlet" front.txt ||
  { cat front.txt; fail "summary lacks the wetted sections"; }
[[ -f tips.csv ]] || fail "tips.csv missing"
$PY check.py front

step "analyze front: the Eq. 5.22 verdict follows q/(K_s cos phi)"
grep -q "q/(K_s cos phi) = 0.03058 (< 1: unstable front, fingering expected, Eq. 5.22)" front.txt \
  || { cat front.txt; fail "q/(K_s cos phi) = 0.031 should read unstable"; }
"$PFSPH" analyze front fracture --sections 4 --aperture 2e-3 --Q 4e-4 > stable.txt
grep -q "q/(K_s cos phi) = 3.058 (>= 1: stable, flat front expected, Eq. 5.22)" stable.txt \
  || { cat stable.txt; fail "q/(K_s cos phi) = 3.06 should read stable"; }

step "analyze front: the fit window and the pvd path"
"$PFSPH" analyze front fracture/snapshots.pvd --sections 4 --from 0.1 --no-plane --json w.json > /dev/null
$PY -c "import json,sys; j=json.load(open('w.json')); sys.exit(0 if j['n_window']==3 and abs(j['v_mean']-0.25)<1e-6 and j['arrival'] is None and all(s['wet_fraction'] is None for s in j['series']) else 1)" \
  || fail "window [0.1, end] should hold 3 snapshots with v_mean 0.25 and no arrival"

step "analyze sliding: rigid droplet on a 30-degree surface"
"$PFSPH" analyze sliding droplet --json sliding.json --csv sliding.csv > sliding.txt \
  || { cat sliding.txt; fail "analyze sliding exited with $?"; }
grep -q "Ca = mu v/sigma (Eq. 4.29)" sliding.txt || fail "summary lacks Ca"
$PY check.py sliding

step "analyze sliding: gravity tilted and mu raised by schedules"
"$PFSPH" analyze sliding tilted --from 2e-3 --json tilted.json > tilted.txt \
  || { cat tilted.txt; fail "analyze sliding (tilted g) exited with $?"; }
$PY -c "
import json, math, sys
j = json.load(open('tilted.json'))
ok = abs(j['alpha_deg'] - 30) < 1e-6 and abs(j['direction'][0] - 1) < 1e-9 and abs(j['v'] - 0.02) < 1e-6
ok = ok and abs(j['mu'] - 2e-3) < 1e-15 and abs(j['Ca'] - 2e-3 * 0.02 / 0.07314) < 1e-9
sys.exit(0 if ok else 1)" || { cat tilted.txt; fail "tilted g, mu(t): expected alpha 30 deg along +x at 0.02 m/s, mu 2e-3 Pa s"; }

step "analyze contact-angle over a run: the angle's history and s_sf(t)"
"$PFSPH" analyze contact-angle sessile --csv angles.csv > angles.txt \
  || { cat angles.txt; fail "analyze contact-angle (run) exited with $?"; }
grep -q "theta_mean over 0..0.002 s" angles.txt || { cat angles.txt; fail "summary lacks the window line"; }
"$PFSPH" analyze contact-angle sessile/snapshots.pvd --from 1e-3 --json angles.json > /dev/null
$PY check.py sessile
"$PFSPH" analyze contact-angle landing --json landing.json --csv landing.csv > landing.txt \
  || { cat landing.txt; fail "analyze contact-angle (a landing droplet) exited with $?"; }
$PY -c "
import json, sys
j = json.load(open('landing.json'))
ok = j['n_fitted'] == 2 and j['n_not_touching'] == 1 and abs(j['theta_mean_deg'] - 90) < 3 and len(j['series']) == 3
ok = ok and abs(j['t_from'] - 1e-3) < 1e-12 and j['series'][0]['base_radius_x'] == 0
sys.exit(0 if ok else 1)" || { cat landing.txt; fail "a droplet before it touches the surface (180 deg) joined the window's mean"; }
# (each row says whether the droplet touches the surface: the 180-degree row before landing does not)
$PY -c "
import csv, json, sys
j = json.load(open('landing.json'))
rows = list(csv.DictReader(open('landing.csv')))
ok = [r['touching'] for r in j['series']] == [False, True, True] and [r['unreliable'] for r in j['series']][0] is False
ok = ok and [r['touching'] for r in rows] == ['0', '1', '1'] and list(csv.reader(open('landing.csv')))[0][-1] == 'touching'
sys.exit(0 if ok else 1)" || { cat landing.csv; fail "the row before landing is not marked touching = 0/false"; }
grep -q "2 snapshots fitted on the surface, 1 before the droplet touched it (180 deg, not in the mean)" landing.txt ||
  { cat landing.txt; fail "the summary does not count the snapshot before the droplet touched the surface"; }
"$PFSPH" analyze contact-angle sessile/snapshots/snap_000001.vtu --json one.json > /dev/null
$PY -c "import json,sys; sys.exit(0 if abs(json.load(open('one.json'))['theta_mean_deg']-120)<3 else 1)" \
  || fail "a single snapshot of the run should still give 120 degrees"

step "errors: exit code 2 with a message"
expect_error() {  # expect_error <message part> <args...>
  local msg=$1; shift
  set +e; "$PFSPH" "$@" > err.out 2> err.txt; local rc=$?; set -e
  [[ $rc -eq 2 ]] || { cat err.txt; fail "'$*' exited with $rc, expected 2"; }
  grep -q -- "$msg" err.txt || { cat err.txt; fail "'$*': message lacks '$msg'"; }
}
expect_error "no snapshots.pvd" analyze front droplet/snapshots
expect_error "sessile/snapshots/snap_000001.vtu: expected a run directory or its snapshots.pvd (this command reads the run's snapshots over time), got a .vtu file" \
  analyze sliding sessile/snapshots/snap_000001.vtu
expect_error "need a run directory" analyze contact-angle sessile/snapshots/snap_000001.vtu --from 1e-3
expect_error "axis 'w'" analyze front fracture --flow-axis w
expect_error "must differ from the flow axis" analyze front fracture --flow-axis -y --width-axis y
expect_error "no fluid particle" analyze front dry
expect_error "the window (--from 0.3 s) holds no snapshot: the run's 5 snapshots span t = 0 .. 0.2 s" analyze front fracture --from 0.3
expect_error "the window (--from 0.2 s) holds 1 snapshot (t = 0.2 s), and the section velocities are fits over two or more: the run's 5 snapshots span t = 0 .. 0.2 s" analyze front fracture --from 0.2
expect_error "no fluid particles" analyze sliding dry --direction x
expect_error "zero vector" analyze sliding droplet --direction 0,0,0

echo "PASS: analyze front, sliding and contact-angle over a run"

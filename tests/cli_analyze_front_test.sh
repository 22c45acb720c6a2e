#!/usr/bin/env bash
# End to end: `pfsph analyze front` on generated run directories (snapshots.pvd, VTUs written by
# tests/data/vtu_writer.py, run.json) where the fracture studies' frame matters:
#  - a periodic width: a slug straddling the periodic face x = 0 / 20 mm is one fingertip (its
#    width and centre those of the one slug) and --min-cluster keeps it;
#  - an inclined fracture (inclination_deg = 30 in run.json): phi comes from the fracture body,
#    positions run down the fracture's plane; --flow-axis -y measures along y with a warning;
#    --phi overrides; differently inclined fracture bodies need --phi and --flow-axis;
#  - the Eq. 5.22 verdict printed matches q/(K_s cos phi) on either side of 1;
#  - a time-dependent g enters K_s at the window's start;
#  - water in an inflow box is not a detached fingertip; a plane above the inlet is refused;
#  - a vertical fracture: --width-axis / --flow-axis along the walls' normal refused, b and Q
#    from run.json (or why not), the inlet's reference and the source's face printed, an
#    --aperture far from the fracture's and an arrival plane inside a sink warned of.
#
# Usage (ctest does this): bash tests/cli_analyze_front_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-front "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3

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
times = [0.0, 0.05, 0.1, 0.15, 0.2]
base = {"particles": {"dx": dx, "h": 3.4 * dx, "rho0": 1000.0}, "fluid": {"mu": 1.0e-3},
        "gravity": {"g": [0, -9.81, 0]}}

# --- periodic: vertical walls at z = +-1.5 mm, x in [0, 20) mm (periodic), y from -0.5 mm to
# -99.5 mm; a slug two columns wide at x = 0.5 and 19.5 mm (across the face), 11 rows from
# s = 20 mm on, moving at 0.2 m/s.
solid = [((i + 0.5) * dx, -(j + 0.5) * dx, zs) for i in range(20) for j in range(100) for zs in (-1.5e-3, 1.5e-3)]
def periodic_frame(t):
    pos = list(solid) if t == 0 else []
    typ = [1] * len(pos); vel = [(0, 0, 0)] * len(pos)
    for j in range(11):
        for x in (0.5e-3, 19.5e-3):
            pos.append((x, -0.5e-3 - (20e-3 + 0.2 * t + j * dx), 0.0)); typ.append(0); vel.append((0, -0.2, 0))
    return (t, pos, typ, vel)
case = dict(base, domain={"lo": [0, -0.1, -0.003], "hi": [0.02, 0.01, 0.003], "periodic": [True, False, False]},
            body=[])
write_run("periodic", [periodic_frame(t) for t in times], case)
# --- a source: water placed in an inflow box 1.5-4.5 mm below the inlet (a pour source fills
# its box from the bottom up), the first snapshot dry; with the box in run.json it is water at
# its source, not a detached fingertip
def source_frame(t):
    pos = list(solid); typ = [1] * len(pos); vel = [(0, 0, 0)] * len(pos)
    if t > 0:
        for i in range(4):
            for j in range(4):
                pos.append(((i + 0.5) * dx, -0.5e-3 - (2e-3 + 0.01 * t + j * dx), 0.0)); typ.append(0); vel.append((0, -0.01, 0))
    return (t, pos, typ, vel)
src = {"name": "top", "lo": [0, -8e-3, -1e-3], "hi": [0.02, -1e-3, 1e-3]}
write_run("source", [source_frame(t) for t in times], dict(case, inflow=[src]))
write_run("nosource", [source_frame(t) for t in times], case)
# the box at x in [0, 5) mm and the slug at 16.5-19.5 mm: 0.5 mm from it across the periodic face
def wrap_frame(t):
    f = list(source_frame(t))
    f[1] = [((p[0] + 16e-3) if ty == 0 else p[0], p[1], p[2]) for p, ty in zip(f[1], f[2])]
    return tuple(f)
write_run("sourcewrap", [wrap_frame(t) for t in times], dict(case, inflow=[dict(src, hi=[5e-3, -1e-3, 1e-3])]))
# snapshots alone (no run.json): the spacing is unknown
write_run("nojson", [source_frame(t) for t in times], case)
os.remove(os.path.join("nojson", "run.json"))
# the same with gravity that grows in time (gravity.g_schedule in run.json): K_s takes g at --from
write_run("gsched", [periodic_frame(t) for t in times],
          dict(case, gravity={"g": [0, -9.81, 0], "g_schedule": [[0.0, [0, -9.81, 0]], [1.0, [0, -19.62, 0]]]}))

# --- inclined: a fracture inclined by 30 deg about x (docs/case-format.md, [body.fracture]):
# v = y cos phi - z sin phi up the plane, w = y sin phi + z cos phi across the 2 mm aperture;
# walls at w = -0.5 and 2.5 mm for 0 < v < 100 mm; in 4 sections of 5 mm fluid columns from the
# inlet (the walls' top, v = 99.5 mm) down the plane to fronts moving at 0.1 .. 0.4 m/s.
phi = math.radians(30)
e_v = (0.0, math.cos(phi), -math.sin(phi)); e_w = (0.0, math.sin(phi), math.cos(phi))
def at(u, v, w): return (u, v * e_v[1] + w * e_w[1], v * e_v[2] + w * e_w[2])
wall = [at((i + 0.5) * dx, (j + 0.5) * dx, w) for i in range(20) for j in range(100) for w in (-0.5e-3, 2.5e-3)]
speeds = [0.1, 0.2, 0.3, 0.4]
def inclined_frame(t):
    pos = list(wall); typ = [1] * len(pos); vel = [(0, 0, 0)] * len(pos)
    for k, sp in enumerate(speeds):
        m = 0
        while sp * t - m * dx >= -1e-12:
            s = sp * t - m * dx
            for i in range(5 * k, 5 * k + 5):
                pos.append(at((i + 0.5) * dx, 99.5e-3 - s, 1e-3)); typ.append(0)
                vel.append((0, -sp * e_v[1], -sp * e_v[2]))
            m += 1
    return (t, pos, typ, vel)
frac = {"name": "fracture", "kind": "solid", "shape": "fracture",
        "fracture": {"origin": [0, 0, 0], "width": 0.02, "length": 0.1, "aperture": 2e-3, "inclination_deg": 30.0}}
case = dict(base, domain={"lo": [0, -0.1, -0.1], "hi": [0.02, 0.1, 0.1], "periodic": [True, False, False]},
            body=[frac])
frames = [inclined_frame(t) for t in times]
write_run("inclined", frames, case)
flat = dict(frac, name="other", fracture=dict(frac["fracture"], inclination_deg=0.0))
write_run("two", frames, dict(case, body=[frac, flat]))

# --- vertical: a fracture at inclination 0, walls normal to z at z = -0.5 and 2.5 mm (the
# periodic run's), y from 0 down to -100 mm; fed by one inflow within it (Q = 4e-6 m^3/s,
# q = Q/(b d) = 0.1 m/s), drained below y = -100 mm; fluid columns in 4 sections as above.
def vertical_frame(t):
    pos = list(solid); typ = [1] * len(pos); vel = [(0, 0, 0)] * len(pos)
    for k, sp in enumerate(speeds):
        m = 0
        while sp * t - m * dx >= -1e-12:
            for i in range(5 * k, 5 * k + 5):
                pos.append(((i + 0.5) * dx, -0.5e-3 - (sp * t - m * dx), 1e-3)); typ.append(0); vel.append((0, -sp, 0))
            m += 1
    return (t, pos, typ, vel)
vfrac = {"name": "vfrac", "kind": "solid", "shape": "fracture",
         "fracture": {"origin": [0, -0.1, 0], "width": 0.02, "length": 0.1, "aperture": 2e-3, "inclination_deg": 0.0}}
vin = {"name": "feed", "lo": [0, -6e-3, -1e-3], "hi": [0.02, -2e-3, 3e-3], "schedule": [[0.0, 4e-6]], "within": "vfrac"}
vout = {"name": "drain", "shape": "plane", "axis": "y", "position": -0.1, "side": "below"}
vcase = dict(base, domain={"lo": [0, -0.1, -0.003], "hi": [0.02, 0.01, 0.003], "periodic": [True, False, False]},
             body=[vfrac], inflow=[vin], outflow=[vout])
vframes = [vertical_frame(t) for t in times]
write_run("vertical", vframes, vcase)
write_run("vsched", vframes, dict(vcase, inflow=[dict(vin, schedule=[[0.0, 0.0], [0.1, 4e-6]])]))
write_run("vtwo", vframes, dict(vcase, inflow=[vin, dict(vin, name="feed2")]))
write_run("vbox", vframes, dict(vcase, outflow=[{"name": "pit", "shape": "box", "lo": [-1, -0.1, -1], "hi": [1, -0.08, 1]}]))
# the flow axis periodic: clear of the periodic face y = -0.1 m in every snapshot (the lowest
# fluid at y = -80.5 mm) the positions are the unwrapped ones; with the face at y = -0.081 m
# the last snapshot's fluid is 0.5 mm from it (it would come back in at the top): refused
yper = dict(vcase, domain=dict(vcase["domain"], periodic=[True, True, False]))
write_run("yper", vframes, yper)
write_run("yperface", vframes, dict(yper, domain=dict(yper["domain"], lo=[0, -0.081, -0.003])))
# from t = 0.05 s on, section 4 (x >= 15 mm) dry: sections 1-3 at 5, 10, 15 mm in the first snapshot
def first_frame(t):
    t, pos, typ, vel = vertical_frame(t)
    keep = [k for k in range(len(pos)) if typ[k] != 0 or pos[k][0] < 15e-3]
    return (t, [pos[k] for k in keep], [typ[k] for k in keep], [vel[k] for k in keep])
write_run("vfirst", [first_frame(t) for t in times[1:]], vcase)
# a flat front: all 4 sections at 0.25 m/s (s = 0), fed at q = 0.1 m/s (q/(K_s cos phi) = 0.03)
def flat_frame(t):
    pos = list(solid); typ = [1] * len(pos); vel = [(0, 0, 0)] * len(pos)
    m = 0
    while 0.25 * t - m * dx >= -1e-12:
        for i in range(20):
            pos.append(((i + 0.5) * dx, -0.5e-3 - (0.25 * t - m * dx), 1e-3)); typ.append(0); vel.append((0, -0.25, 0))
        m += 1
    return (t, pos, typ, vel)
write_run("vflat", [flat_frame(t) for t in times], vcase)
# the source over half the width (x < 10 mm) and one reaching beyond the fracture's (x < 30 mm)
write_run("vhalf", vframes, dict(vcase, inflow=[dict(vin, hi=[0.01, -2e-3, 3e-3])]))
# a source that delivered half its Q (series.csv: injected 2e-6 t of the requested 4e-6 t m^3,
# rows every 30 ms, off the snapshots' times), and one that delivered 95 % of it
def write_series(out, share):
    rows = ["time,step,injected_volume,requested_volume"]
    for k in range(8):
        t = 0.03 * k
        rows.append(f"{t!r},{k},{share * 4e-6 * t!r},{4e-6 * t!r}")
    open(os.path.join(out, "series.csv"), "w").write("\n".join(rows) + "\n")
write_run("vshort", vframes, vcase); write_series("vshort", 0.5)
write_run("v95", vframes, vcase); write_series("v95", 0.95)
write_run("vwide", vframes, dict(vcase, inflow=[dict(vin, lo=[-0.01, -6e-3, -1e-3], hi=[0.03, -2e-3, 3e-3])]))
# a Q schedule (0 at t = 0 rising to 4e-6 m^3/s at 0.1 s, then constant) with its series: all of
# it delivered; over 0 .. 0.2 s 6e-7 m^3, a mean of 3e-6 m^3/s
write_run("vsched2", vframes, dict(vcase, inflow=[dict(vin, schedule=[[0.0, 0.0], [0.1, 4e-6]])]))
rows = ["time,step,injected_volume,requested_volume"]
for k in range(9):
    t = 0.025 * k
    v = 2e-5 * t * t if t < 0.1 else 2e-7 + 4e-6 * (t - 0.1)
    rows.append(f"{t!r},{k},{v!r},{v!r}")
open(os.path.join("vsched2", "series.csv"), "w").write("\n".join(rows) + "\n")
PY
$PY make_runs.py

step "periodic width: a slug across the face is one fingertip"
"$PFSPH" analyze front periodic --sections 4 --json p.json > p.txt || { cat p.txt; fail "analyze front exited with $?"; }
$PY - <<'PY' || { cat p.txt; exit 1; }
import json, math, sys
j = json.load(open("p.json"))
def fail(m): print("FAIL: " + m, file=sys.stderr); sys.exit(1)
if j["n_tips"] != 5: fail(f"{j['n_tips']} fingertips in 5 snapshots: the slug across the periodic face counts as one")
for t in j["tips"]:
    if t["n"] != 22 or abs(t["width"] - 2e-3) > 1e-12: fail(f"tip of {t['n']} particles, width {t['width']}: expected 22, 2 mm")
    c = t["centre_width"]
    if not (abs(c) < 1e-12 or abs(c - 0.02) < 1e-12): fail(f"tip centre {c}: expected the face, x = 0")
    if abs(t["velocity"] - 0.2) > 1e-6: fail(f"tip velocity {t['velocity']}")
PY
"$PFSPH" analyze front periodic --sections 4 --min-cluster 15 --json pm.json > pm.txt \
  || { cat pm.txt; fail "--min-cluster 15 dropped the halves of the slug across the face"; }
$PY -c "
import json, sys
j = json.load(open('pm.json')); v = [s['v_sec'] for s in j['section']]
sys.exit(0 if abs(v[0] - 0.2) < 1e-6 and abs(v[3] - 0.2) < 1e-6 and j['n_tips'] == 5 else 1)" \
  || { cat pm.txt; fail "--min-cluster 15: sections 1 and 4 should follow the slug at 0.2 m/s"; }

step "a time-dependent g: K_s takes its value at --from"
"$PFSPH" analyze front gsched --sections 4 --aperture 2e-3 --from 0.1 --json g.json > g.txt \
  || { cat g.txt; fail "analyze front (g schedule) exited with $?"; }
$PY -c "
import json, sys
j = json.load(open('g.json')); want = 2e-3**2 / 12 * 1000 * 9.81 * 1.1 / 1e-3
sys.exit(0 if abs(j['K_s'] - want) < 1e-9 * want else 1)" \
  || { cat g.txt; fail "K_s should use g at t = 0.1 s (1.1 times 9.81 m/s^2)"; }

step "water in an inflow box is joined to its source; a plane above the inlet is refused"
"$PFSPH" analyze front source --sections 4 --json s.json > s.txt || { cat s.txt; fail "analyze front (source) exited with $?"; }
"$PFSPH" analyze front nosource --sections 4 --json ns.json > ns.txt || { cat ns.txt; fail "analyze front (nosource) exited with $?"; }
$PY -c "
import json, sys
a = json.load(open('s.json')); b = json.load(open('ns.json'))
sys.exit(0 if a['n_tips'] == 0 and b['n_tips'] == 4 else 1)" \
  || fail "fingertips: $(grep -c . s.txt) lines; water in the source's box should give none, without the box 4"
"$PFSPH" analyze front sourcewrap --sections 4 --json sw.json > sw.txt || { cat sw.txt; fail "analyze front (sourcewrap) exited with $?"; }
$PY -c "import json, sys; sys.exit(0 if json.load(open('sw.json'))['n_tips'] == 0 else 1)" \
  || fail "water 0.5 mm from the inflow box across the periodic face was counted as fingertips"
set +e; "$PFSPH" analyze front nojson --sections 4 --origin -5e-4 --link 1.5e-3 > nj.out 2> nj.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -q "pass --dx" nj.err || { cat nj.err; fail "no run.json, --link alone: exit $rc, expected 2 asking for --dx"; }
"$PFSPH" analyze front nojson --sections 4 --origin -5e-4 --dx 1e-3 > /dev/null || fail "no run.json with --dx: exit $?"
set +e; "$PFSPH" analyze front source --sections 4 --plane 0.0 > above.out 2> above.err; rc=$?; set -e
[[ $rc -eq 2 ]] || { cat above.out above.err; fail "a plane above the inlet: exit $rc, expected 2"; }
grep -q "not downstream of it" above.err || { cat above.err; fail "the message does not say the plane is not downstream"; }

step "inclined fracture: phi from the fracture body, positions down its plane"
"$PFSPH" analyze front inclined --sections 4 --aperture 2e-3 --Q 1.25e-4 --json i.json > i.txt 2> i.err \
  || { cat i.txt i.err; fail "analyze front (inclined) exited with $?"; }
[[ ! -s i.err ]] || { cat i.err; fail "unexpected warning"; }
grep -q "phi = 30 deg (cos phi = 0.866025), from fracture 'fracture' (inclination_deg = 30)" i.txt \
  || { cat i.txt; fail "summary lacks phi from the fracture body"; }
grep -q "positions along its plane" i.txt || { cat i.txt; fail "summary lacks the plane's coordinate"; }
# q = 3.125 m/s, K_s = 3.27 m/s: q/K_s = 0.956 but q/(K_s cos 30) = 1.10: stable.
grep -q "q/(K_s cos phi) = 1.103 (>= 1: stable, flat front expected, Eq. 5.22)" i.txt \
  || { cat i.txt; fail "summary lacks the stable verdict for q/(K_s cos phi) = 1.10"; }
$PY - <<'PY' || { cat i.txt; exit 1; }
import json, math, sys
j = json.load(open("i.json"))
def fail(m): print("FAIL: " + m, file=sys.stderr); sys.exit(1)
c30 = math.cos(math.radians(30))
if abs(j["cos_phi"] - c30) > 1e-12 or abs(j["phi_deg"] - 30) > 1e-9: fail(f"cos_phi {j['cos_phi']}")
if j["flow_coordinate"] != "v" or j["flow_axis"] != "-v": fail(f"flow axis {j['flow_axis']} {j['flow_coordinate']}")
d = j["flow_direction"]
if abs(d[1] + c30) > 1e-12 or abs(d[2] - 0.5) > 1e-12: fail(f"flow direction {d}")
if abs(j["origin"] - 99.5e-3) > 1e-9: fail(f"origin {j['origin']}: expected the walls' top, v = 99.5 mm")
if abs(j["plane"] - 0.5e-3) > 1e-9: fail(f"plane {j['plane']}: expected the walls' bottom, v = 0.5 mm")
if abs(j["v_mean"] - 0.25) > 1e-6: fail(f"v_mean {j['v_mean']}: expected 0.25 m/s along the plane")
for s, v in zip(j["section"], [0.1, 0.2, 0.3, 0.4]):
    if abs(s["v_sec"] - v) > 1e-6: fail(f"v_sec {s['v_sec']}, expected {v}")
Ks = 2e-3**2 / 12 * 1000 * 9.81 / 1e-3
if abs(j["q_over_Ks_cos_phi"] - 1.25e-4 / (2e-3 * 0.02) / (Ks * c30)) > 1e-9: fail("q/(K_s cos phi)")
PY

step "inclined fracture: --flow-axis -y measures along y, with a warning; --phi overrides"
"$PFSPH" analyze front inclined --sections 4 --flow-axis -y --json y.json > y.txt 2> y.err \
  || { cat y.txt y.err; fail "analyze front --flow-axis -y exited with $?"; }
grep -q "warning: fracture 'fracture' is inclined (inclination_deg = 30) but the front is measured along --flow-axis -y" y.err \
  || { cat y.err; fail "no warning that -y is not the fracture's plane"; }
$PY -c "
import json, math, sys
j = json.load(open('y.json')); c = math.cos(math.radians(30))
sys.exit(0 if abs(j['v_mean'] - 0.25 * c) < 1e-6 and abs(j['cos_phi'] - c) < 1e-12 and 'warning' in j else 1)" \
  || fail "--flow-axis -y: v_mean should be 0.25 cos 30 with cos_phi still cos 30"
"$PFSPH" analyze front inclined --sections 4 --phi 0 --aperture 2e-3 --Q 1.25e-4 > z.txt
grep -q "from --phi" z.txt || { cat z.txt; fail "--phi should override the fracture's inclination"; }
grep -q "q/(K_s cos phi) = 0.9557 (< 1: unstable front, fingering expected, Eq. 5.22)" z.txt \
  || { cat z.txt; fail "summary lacks the unstable verdict for 0.956"; }

step "two fracture bodies inclined differently"
set +e; "$PFSPH" analyze front two --sections 4 > two.out 2> two.err; rc=$?; set -e
[[ $rc -eq 2 ]] || { cat two.err; fail "differently inclined fractures: exit $rc, expected 2"; }
grep -q "'fracture' (30 deg), 'other' (0 deg) are inclined differently: pass --phi and --flow-axis" two.err \
  || { cat two.err; fail "message lacks the bodies and the options"; }
"$PFSPH" analyze front two --sections 4 --phi 30 --flow-axis -y --json two.json > /dev/null \
  || fail "--phi and --flow-axis should settle two differently inclined fractures"

step "vertical fracture: neither axis may be the walls' normal (z, the aperture's axis)"
set +e; "$PFSPH" analyze front vertical --width-axis z > wz.out 2> wz.err; rc=$?; set -e
[[ $rc -eq 2 ]] || { cat wz.out wz.err; fail "--width-axis z across the aperture: exit $rc, expected 2"; }
grep -q "error: --width-axis z: fracture 'vfrac' (inclination_deg = 0) has its walls normal to z" wz.err \
  || { cat wz.err; fail "the message should name --width-axis, the fracture and its normal"; }
set +e; "$PFSPH" analyze front vertical --flow-axis -z > fz.out 2> fz.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -q "error: --flow-axis -z: fracture 'vfrac' .* walls normal to z" fz.err \
  || { cat fz.err; fail "--flow-axis -z across the aperture: exit $rc, expected 2 naming the option"; }
set +e; "$PFSPH" analyze front vertical --width-axis y > wy.out 2> wy.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -q "error: --width-axis y is the flow axis (-y, the default without --flow-axis): the width axis must differ from the flow axis; pass a --width-axis across the fracture's width (x)" wy.err \
  || { cat wy.err; fail "--width-axis y along the flow: exit $rc; the message should name the options and a fix"; }
set +e; "$PFSPH" analyze front vertical --flow-axis -x --width-axis y > mx.out 2> mx.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -q "flow direction (-1, 0, 0)" mx.err || { cat mx.err; fail "expected (-1, 0, 0), no -0"; }

step "vertical fracture: b from the fracture, Q from its one constant inflow; the inlet named"
"$PFSPH" analyze front vertical --sections 4 --json v.json > v.txt 2> v.err || { cat v.txt v.err; fail "exit $?"; }
[[ ! -s v.err ]] || { cat v.err; fail "unexpected warning"; }
grep -q "fracture numbers: b = 0.002 m (from fracture 'vfrac' in run.json), Q = 4e-06 m^3/s (from inflow 'feed' in run.json)" v.txt \
  || { cat v.txt; fail "the summary should say b and Q came from run.json"; }
grep -q "from the inlet at y = -0.0005 m (the walls' upstream end, the upstream-most solid particle)" v.txt \
  || { cat v.txt; fail "the summary should name the inlet's reference"; }
grep -q "inlet: inflow 'feed' (within 'vfrac') feeds from y = -0.006 .. -0.002 m: its downstream face, y = -0.006 m, lies 0.0055 m downstream of the inlet; --origin -0.006 measures from it" v.txt \
  || { cat v.txt; fail "the summary should give the inflow's downstream face"; }
$PY - <<'PY' || { cat v.txt; exit 1; }
import json, sys
j = json.load(open("v.json"))
def fail(m): print("FAIL: " + m, file=sys.stderr); sys.exit(1)
if abs(j["q"] - 0.1) > 1e-12 or j["aperture"] != 2e-3 or j["Q"] != 4e-6: fail(f"q {j['q']}, b {j['aperture']}, Q {j['Q']}")
if j["aperture_from"] != "fracture 'vfrac' in run.json" or j["Q_from"] != "inflow 'feed' in run.json": fail("*_from")
if abs(j["inflow_face"] + 6e-3) > 1e-12 or not j["origin_from"].startswith("the walls' upstream end"): fail("inlet")
if j["flow_direction"] != [0, -1, 0] or "warning" in j: fail(f"{j['flow_direction']} {j.get('warning')}")
PY
"$PFSPH" analyze front vertical --sections 4 --origin -6e-3 --json vo.json > vo.txt
grep -q "from the inlet at y = -0.006 m (--origin)" vo.txt && ! grep -q "^inlet:" vo.txt \
  || { cat vo.txt; fail "--origin: the summary should say so, with no inflow note"; }
"$PFSPH" analyze front vsched --sections 4 --json vs.json > vs.txt 2> vs.err
grep -q "no q: inflow 'feed' has a Q schedule (its rate changes in time) and series.csv gives no requested volume over the window: pass --Q" vs.txt || { cat vs.txt; fail "schedule: no --Q hint"; }
python3 -c "import json, sys; j = json.load(open('vs.json')); sys.exit(0 if j['Q'] is None and j['q'] is None else 1)" ||
  fail "no Q: the JSON's Q is not null: $(grep '"Q"' vs.json)"
# (with series.csv: Q is the schedule's mean over the fit window, q that of the rate delivered)
"$PFSPH" analyze front vsched2 --sections 4 --json vs2.json > vs2.txt 2> vs2.err || { cat vs2.err; fail "vsched2: exit $?"; }
grep -qF "Q = 3e-06 m^3/s (from inflow 'feed' in run.json, its Q schedule's mean over the fit window)" vs2.txt &&
  ! grep -q "no q" vs2.txt || { cat vs2.txt; fail "a Q schedule with its series: Q should be the mean over the window"; }
python3 -c "
import json, sys
j = json.load(open('vs2.json'))
sys.exit(0 if abs(j['Q'] - 3e-6) < 1e-15 and abs(j['q'] - 3e-6 / (2e-3 * 0.02)) < 1e-12 and abs(j['delivered_share'] - 1) < 1e-12 else 1)" ||
  fail "vsched2: Q, q or delivered_share: $(grep -E '\"(Q|q|delivered_share)\"' vs2.json)"
[[ ! -s vs2.err ]] || { cat vs2.err; fail "vsched2: unexpected warning"; }
"$PFSPH" analyze front vtwo --sections 4 > vt.txt 2> vt.err
grep -q "no q: the run has 2 inflows: pass --Q" vt.txt || { cat vt.txt; fail "two inflows: no --Q hint"; }
"$PFSPH" analyze front vertical --sections 4 --aperture 2 --Q 1e-6 --json va.json > va.txt 2> va.err
grep -q "warning: --aperture 2 m differs by more than a factor of 2 from the aperture of the run's fracture ('vfrac' b = 0.002 m" va.err \
  || { cat va.err; fail "--aperture 2 (for 2e-3): no warning"; }
grep -q "b = 2 m (from --aperture), Q = 1e-06 m^3/s (from --Q)" va.txt || { cat va.txt; fail "given b and Q"; }
$PY -c "import json, sys; sys.exit(0 if 'factor of 2' in json.load(open('va.json'))['warning'] else 1)" || fail "JSON warning"
for bad in "--aperture 0" "--Q 0"; do
  set +e; "$PFSPH" analyze front vertical $bad > bad.out 2> bad.err; rc=$?; set -e
  [[ $rc -eq 2 ]] && grep -q -- "${bad% *}: expected a number > 0, got 0" bad.err || { cat bad.err; fail "$bad: exit $rc, expected 2"; }
done
"$PFSPH" analyze front periodic --sections 4 --Q 1e-6 > pq.txt 2> pq.err
grep -q "warning: --Q 1e-06 without --aperture: q = Q/(b d) needs the aperture b, and the run has no fracture body" pq.err \
  || { cat pq.err; fail "--Q without a b: no warning"; }

step "an arrival plane inside a sink is never reached: warned of"
"$PFSPH" analyze front vertical --sections 4 --plane -0.1 --json vp.json > vp.txt 2> vp.err
grep -q "warning: --plane: the arrival plane y = -0.1 m lies in outflow 'drain' (the region y < -0.1 m, its boundary included)" vp.err \
  || { cat vp.err; fail "a plane at the drain: no warning"; }
$PY -c "import json, sys; sys.exit(0 if 'outflow' in json.load(open('vp.json'))['warning'] else 1)" || fail "JSON warning"
"$PFSPH" analyze front vertical --sections 4 --plane -0.05 > vn.txt 2> vn.err
[[ ! -s vn.err ]] || { cat vn.err; fail "a plane above the drain: unexpected warning"; }
"$PFSPH" analyze front vbox --sections 4 --plane -0.085 > vb.txt 2> vb.err
grep -q "lies in outflow 'pit' (the box" vb.err || { cat vb.err; fail "a plane in a box sink: no warning"; }

step "a window past the run's end, or of one snapshot: the run's snapshot times named"
set +e; "$PFSPH" analyze front vertical --from 0.07 --to 0.09 > late.out 2> late.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -qF "vertical: the window (--from 0.07 s --to 0.09 s) holds no snapshot: the run's 5 snapshots span t = 0 .. 0.2 s" late.err \
  || { cat late.err; fail "an empty window: exit $rc, expected 2 naming the run's snapshot times"; }
set +e; "$PFSPH" analyze front vertical --from 0.2 > one.out 2> one.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -qF "vertical: the window (--from 0.2 s) holds 1 snapshot (t = 0.2 s), and the section velocities are fits over two or more: the run's 5 snapshots span t = 0 .. 0.2 s" one.err \
  || { cat one.err; fail "a window of one snapshot: exit $rc, expected 2 naming the run's snapshot times"; }

step "a window of two snapshots: s/v_mean warned of"
"$PFSPH" analyze front vertical --sections 4 --from 0.15 --json two.json > tw.txt 2> tw.err || { cat tw.err; fail "exit $?"; }
grep -qF "warning: the fit window t = 0.15 .. 0.2 s holds only 2 snapshots: each section's v_sec is the chord between two fronts (no fit), and s/v_mean = " tw.err \
  && grep -qF "widen the window (--from, --to) to 3 snapshots or more (the run's 5 snapshots span t = 0 .. 0.2 s)" tw.err \
  || { cat tw.err; fail "a window of 2 snapshots: no warning"; }
$PY -c "import json, sys; sys.exit(0 if 'only 2 snapshots' in json.load(open('two.json'))['warning'] else 1)" || fail "JSON warning"
"$PFSPH" analyze front vertical --sections 4 --from 0.1 > th.txt 2> th.err
[[ ! -s th.err ]] || { cat th.err; fail "a window of 3 snapshots: unexpected warning"; }

step "the Eq. 5.22 verdict against the front measured: what the measurement shows where they disagree"
"$PFSPH" analyze front vflat --sections 4 --json fl.json > fl.txt 2> fl.err || { cat fl.err; fail "vflat: exit $?"; }
grep -qF "(< 1: unstable front, fingering expected, Eq. 5.22)" fl.txt \
  && grep -qF "measured: the measured front is flat here (s/v_mean = 0, below the 0.05 of a flat front): Eq. 5.22 expects fingers" fl.txt \
  && grep -qF "see docs/validation.md, sections 6 and 15 (short fractures)" fl.txt \
  || { cat fl.txt; fail "a flat front under the unstable verdict: no note of what was measured"; }
$PY -c "import json, sys; sys.exit(0 if 'flat here' in json.load(open('fl.json'))['measured_note'] else 1)" || fail "JSON measured_note"
# (the spread vertical run, s/v_mean = 0.45: unstable expected and measured, no note; stable expected, a note)
"$PFSPH" analyze front vertical --sections 4 --json ve.json > ve.txt
! grep -q "^measured:" ve.txt || { cat ve.txt; fail "verdict and measurement agree: unexpected note"; }
$PY -c "import json, sys; sys.exit(0 if json.load(open('ve.json'))['measured_note'] is None else 1)" || fail "JSON measured_note not null"
"$PFSPH" analyze front vertical --sections 4 --Q 4e-4 > vst.txt
grep -qF "(>= 1: stable, flat front expected, Eq. 5.22)" vst.txt \
  && grep -qF "measured: the measured front is not flat here (s/v_mean = 0.4472, above the 0.1 of a spread, fingering front)" vst.txt \
  || { cat vst.txt; fail "a spread front under the stable verdict: no note"; }

step "q = Q/(b d): d is the width the source feeds, not the width range analysed"
"$PFSPH" analyze front vertical --sections 2 --width-lo 0 --width-hi 0.01 --json wh.json > wh.txt
grep -qF "(d = 0.01 m)" wh.txt && grep -qF "q = Q/(b d) (Eq. 5.26; d = 0.02 m, the width inflow 'feed' feeds, x = 0 .. 0.02 m): 0.1 m/s;" wh.txt \
  || { cat wh.txt; fail "half the width analysed, the whole width fed: q should be Q/(b 20 mm) = 0.1 m/s"; }
"$PFSPH" analyze front vhalf --sections 4 --json hf.json > hf.txt
grep -qF "q = Q/(b d) (Eq. 5.26; d = 0.01 m, the width inflow 'feed' feeds, x = 0 .. 0.01 m): 0.2 m/s;" hf.txt \
  || { cat hf.txt; fail "a source over half the width: q should be Q/(b 10 mm) = 0.2 m/s"; }
"$PFSPH" analyze front vwide --sections 4 > vw.txt
grep -qF "q = Q/(b d) (Eq. 5.26; d = 0.02 m, the width inflow 'feed' feeds, x = 0 .. 0.02 m): 0.1 m/s;" vw.txt \
  || { cat vw.txt; fail "a box beyond the fracture's width: d should be clipped to it"; }
"$PFSPH" analyze front periodic --sections 4 --aperture 2e-3 --Q 4e-6 --width-lo 0 --width-hi 0.01 --json pr.json > pr.txt
grep -qF "q = Q/(b d) (Eq. 5.26; d = 0.01 m, the width range): 0.2 m/s;" pr.txt || { cat pr.txt; fail "no inflow: d the width range"; }
$PY - <<'PY' || exit 1
import json, sys
def fail(m): print("FAIL: " + m, file=sys.stderr); sys.exit(1)
a, b, c = json.load(open("wh.json")), json.load(open("hf.json")), json.load(open("pr.json"))
if abs(a["q"] - 0.1) > 1e-12 or a["d_q"] != 0.02 or a["width"] != 0.01 or not a["d_q_from"].startswith("the width inflow 'feed'"): fail(f"wh: {a['q']} {a['d_q']}")
if abs(b["q"] - 0.2) > 1e-12 or b["d_q"] != 0.01: fail(f"hf: {b['q']} {b['d_q']}")
if c["d_q_from"] != "the width range" or c["d_q"] != 0.01: fail(f"pr: {c['d_q_from']}")
PY

step "q from what the source delivered over the window (series.csv), the requested Q beside it"
"$PFSPH" analyze front vshort --sections 4 --from 0.05 --to 0.15 --json sh.json > sh.txt 2> sh.err || { cat sh.err; fail "vshort: exit $?"; }
grep -qF "warning: inflow 'feed' delivered 2e-07 of the 4e-07 m^3 requested over the fit window t = 0.05 .. 0.15 s (50 %, less than 90 %; series.csv injected_volume, requested_volume): q = 0.05 m/s is the delivered rate's, 2e-06 m^3/s; the requested Q = 4e-06 m^3/s would give 0.1 m/s" sh.err \
  || { cat sh.err; fail "a source 50 % short: no warning naming the shortfall"; }
grep -qF "Q = 4e-06 m^3/s (from inflow 'feed' in run.json); delivered over the fit window 2e-06 m^3/s (50 % of the requested; series.csv)" sh.txt \
  && grep -qF "0.05 m/s from the delivered rate (the requested Q: 0.1 m/s); q/(K_s cos phi) = 0.01529 (< 1" sh.txt \
  || { cat sh.txt; fail "the summary should give the delivered rate and its q, the requested one beside"; }
"$PFSPH" analyze front vshort --sections 4 --Q 4e-6 --json sq.json > sq.txt 2> sq.err || { cat sq.err; fail "vshort --Q: exit $?"; }
grep -qF "warning: the sources delivered 4e-07 m^3 over the fit window t = 0 .. 0.2 s, 50 % (less than 90 %) of --Q 4e-06 m^3/s over it (series.csv injected_volume): q = 0.1 m/s is --Q's, the delivered rate 2e-06 m^3/s gives q = 0.05 m/s" sq.err \
  && grep -qF "0.1 m/s from --Q (the delivered rate: 0.05 m/s);" sq.txt \
  || { cat sq.err sq.txt; fail "--Q above what the run delivered: no warning, or no delivered q"; }
# (--Q at the delivered rate: the sources still fell short of what they were asked for)
"$PFSPH" analyze front vshort --sections 4 --Q 2e-6 > sq2.txt 2> sq2.err || { cat sq2.err; fail "vshort --Q 2e-6: exit $?"; }
grep -qF "warning: the sources delivered 4e-07 of the 8e-07 m^3 they were requested over the fit window t = 0 .. 0.2 s (50 %, less than 90 %; series.csv injected_volume, requested_volume)" sq2.err \
  && ! grep -qF "of --Q" sq2.err || { cat sq2.err; fail "--Q 2e-6: the sources' own shortfall should be warned of, not --Q's"; }
"$PFSPH" analyze front v95 --sections 4 --json v95.json > v95.txt 2> v95.err
[[ ! -s v95.err ]] || { cat v95.err; fail "95 % delivered: unexpected warning"; }
$PY - <<'PY' || exit 1
import json, sys
def fail(m): print("FAIL: " + m, file=sys.stderr); sys.exit(1)
a, b, c = json.load(open("sh.json")), json.load(open("sq.json")), json.load(open("v95.json"))
if abs(a["q"] - 0.05) > 1e-12 or a["q_from"] != "delivered" or abs(a["q_nominal"] - 0.1) > 1e-12: fail(f"sh: {a['q']} {a['q_from']}")
if abs(a["Q_delivered"] - 2e-6) > 1e-18 or abs(a["delivered_share"] - 0.5) > 1e-12 or a["Q"] != 4e-6: fail("sh: Q_delivered")
if abs(b["q"] - 0.1) > 1e-12 or b["q_from"] != "Q" or abs(b["q_delivered"] - 0.05) > 1e-12: fail(f"sq: {b['q']} {b['q_from']}")
if abs(c["q"] - 0.095) > 1e-12 or abs(c["delivered_share"] - 0.95) > 1e-12: fail(f"v95: {c['q']}")
j = json.load(open("v.json"))  # (no series.csv: the requested Q, as before)
if j["Q_delivered"] is not None or j["q_from"] != "Q": fail(f"v: {j['Q_delivered']} {j['q_from']}")
PY

step "a plane at the inlet up to rounding is at it"
set +e; "$PFSPH" analyze front vertical --origin 0.30000000000000004 --plane 0.3 > r0.out 2> r0.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -q "the arrival plane lies 0 m from the inlet" r0.err || { cat r0.err; fail "exit $rc; expected 0 m"; }

step "a restart that changed Q: the rate in force over the window, or across the change the delivered rate's q"
# (run.json's case is the last restart's: its Q had been taken for the whole run)
"$PFSPH" run "$SRC/tests/data/e2e-inflow.toml" --out rq --quiet --threads 1 --set inflow.top.Q=2.4e-7 \
  --set time.max_steps=60 || fail "the first part of the Q run: exit $?"
"$PFSPH" run --restart rq --quiet --threads 1 --set inflow.top.Q=4.8e-7 --set time.max_steps=120 ||
  fail "the restart of the Q run: exit $?"
"$PFSPH" analyze front rq --aperture 6e-4 --sections 2 --to 1.5e-4 > rq1.txt 2> /dev/null || fail "front --to: exit $?"
grep -q "Q = 2.4e-07 m^3/s (from inflow 'top' in run.json)" rq1.txt || { cat rq1.txt; fail "before the restart: Q 2.4e-7"; }
"$PFSPH" analyze front rq --aperture 6e-4 --sections 2 --from 2e-4 > rq2.txt 2> /dev/null || fail "front --from: exit $?"
grep -q "Q = 4.8e-07 m^3/s (from inflow 'top' in run.json)" rq2.txt || { cat rq2.txt; fail "after the restart: Q 4.8e-7"; }
"$PFSPH" analyze front rq --aperture 6e-4 --sections 2 --json rq3.json > rq3.txt 2> /dev/null || fail "front: exit $?"
# (when the rate changed: the restart's time, not the window's ends; q is still given, from the
# water delivered over the window, and Q is the requested volume's mean over it)
t_re=$($PY -c "
import re; print('%.6g' % float(re.search(r'# restart at t = (\S+) s', open('rq/overrides.txt').read()).group(1)))")
grep -qF "(from inflow 'top' in run.json, its requested mean over the fit window: it changed its rate at t = $t_re s (a restart's --set: Q 2.4e-07 -> 4.8e-07 m^3/s) within the window)" rq3.txt ||
  { cat rq3.txt; fail "across the restart: Q should say that the rate changed at $t_re s"; }
grep -q "m/s from the delivered rate (the requested Q: " rq3.txt && ! grep -q "no q" rq3.txt ||
  { cat rq3.txt; fail "across the restart: q should be the delivered rate's"; }
$PY - <<'PY' || { cat rq3.txt; fail "across the restart: the JSON's Q and q"; }
import csv, json, sys
j = json.load(open("rq3.json"))
rows = list(csv.DictReader(open("rq/series.csv")))
tt = [float(r["time"]) for r in rows]
def at(col, x):  # (linear between the rows, as the command takes them)
    v = [float(r[col]) for r in rows]
    for k in range(1, len(tt)):
        if tt[k] >= x:
            return v[k - 1] + (x - tt[k - 1]) / (tt[k] - tt[k - 1]) * (v[k] - v[k - 1])
    return v[-1]
t0, t1 = j["t0"], j["t1"]
req = at("requested_volume", t1) - at("requested_volume", t0)
inj = at("injected_volume", t1) - at("injected_volume", t0)
assert abs(j["Q"] - req / (t1 - t0)) < 1e-9 * j["Q"], (j["Q"], req / (t1 - t0))
assert 2.4e-7 < j["Q"] < 4.8e-7, j["Q"]
assert j["q_from"] == "delivered" and abs(j["q"] - inj / (t1 - t0) / (6e-4 * j["d_q"])) < 1e-9 * j["q"], j
PY
# (without series.csv's volumes: no q, with the change's time and the windows on either side)
mv rq/series.csv rq.series
"$PFSPH" analyze front rq --aperture 6e-4 --sections 2 > rq4.txt 2> /dev/null || fail "front without series.csv: exit $?"
mv rq.series rq/series.csv
grep -q "no q: inflow 'top' changed its rate at t = $t_re s (a restart's --set: Q 2.4e-07 -> 4.8e-07 m^3/s) within the window t = 0 .. .* s and series.csv gives no requested volume" rq4.txt ||
  { cat rq4.txt; fail "across the restart without series.csv: no q, and the change's time ($t_re s) should be named"; }
grep -q "a window on one side of the change (--to $t_re or --from " rq4.txt || { cat rq4.txt; fail "no --to/--from hint"; }

step "a fit window by the front's position (--from-front, --to-front)"
# (vertical: the front at 0, 0.202, 0.404, 0.606, 0.808 of the 0.099 m to the plane at t = 0 .. 0.2 s)
"$PFSPH" analyze front vertical --sections 4 --from-front 0.1 --to-front 0.7 --json ff.json > ff.txt 2> ff.err ||
  { cat ff.err; fail "--from-front 0.1 --to-front 0.7: exit $?"; }
grep -qF "fit window 0.05 .. 0.15 s, 3 snapshots" ff.txt || { cat ff.txt; fail "the window by the front"; }
grep -qF "fit window by the front: 0.1 to 0.7 of the way to the plane (0.099 m from the inlet); the front is 0.202 of the way at t = 0.05 s and 0.606 at t = 0.15 s" ff.txt ||
  { cat ff.txt; fail "the window by the front's line"; }
$PY -c "
import json, sys; j = json.load(open('ff.json'))
sys.exit(0 if (j['t0'], j['t1'], j['n_window'], j['from_front'], j['to_front']) == (0.05, 0.15, 3, 0.1, 0.7) and abs(j['v_mean'] - 0.25) < 1e-9 else j)" ||
  fail "the JSON of the window by the front: $(cat ff.json | head -c 400)"
# (with a time window both apply; alone, the other end is the plane's or the inlet's)
"$PFSPH" analyze front vertical --sections 4 --from-front 0.1 --to 0.1 > ft.txt 2> /dev/null || fail "--from-front --to: exit $?"
grep -qF "fit window 0.05 .. 0.1 s, 2 snapshots" ft.txt || { cat ft.txt; fail "--from-front with --to"; }
"$PFSPH" analyze front vertical --sections 4 --to-front 0.5 > fto.txt 2> /dev/null || fail "--to-front: exit $?"
grep -qF "fit window 0 .. 0.1 s, 3 snapshots" fto.txt || { cat fto.txt; fail "--to-front alone"; }
expect_error ff-none "vertical: front tracking: 0 snapshot(s) have the front between 0.9 and 1 of the way to the plane" \
  "(the front's share of the way per snapshot: 0 s: 0, 0.05 s: 0.202, 0.1 s: 0.404, 0.15 s: 0.606, 0.2 s: 0.808)" -- \
  "$PFSPH" analyze front vertical --sections 4 --from-front 0.9
expect_error ff-empty "--from-front 0.5 is not before --to-front 0.5" -- "$PFSPH" analyze front vertical --from-front 0.5 --to-front 0.5
expect_error ff-range "--from-front: expected a number from 0 to 1" -- "$PFSPH" analyze front vertical --from-front 1.5
expect_error ff-noplane "--no-plane leaves it out" -- "$PFSPH" analyze front vertical --to-front 0.3 --no-plane
"$PFSPH" analyze front --help | grep -q -- "--from-front" || fail "--help does not list --from-front"

step "a flow along a periodic axis: refused where fluid reaches its periodic face"
"$PFSPH" analyze front vertical --sections 4 --json vy0.json > /dev/null 2>&1 || fail "front vertical: exit $?"
"$PFSPH" analyze front yper --sections 4 --json vy.json > vy.txt 2> vy.err || { cat vy.err; fail "periodic y, clear of the face: exit $?"; }
$PY -c "
import json, sys
a, b = json.load(open('vy0.json')), json.load(open('vy.json'))
sys.exit(0 if a['v_mean'] == b['v_mean'] and [s['v_sec'] for s in a['section']] == [s['v_sec'] for s in b['section']] else 1)" \
  || fail "periodic y clear of the face: not the closed run's fronts"
set +e; "$PFSPH" analyze front yperface --sections 4 > yf.out 2> yf.err; rc=$?; set -e
[[ $rc -eq 2 ]] && grep -q "snap_000004.vtu: front tracking: the flow direction runs along y, which is periodic (case key domain.periodic)" yf.err \
  && grep -q "fluid lies within 0.0015 m of its periodic face y = -0.081 m" yf.err \
  || { cat yf.err; fail "fluid at the periodic face of the flow axis: exit $rc, expected 2 naming y and domain.periodic"; }

step "a section past the plane in the first snapshot is flagged; a dry section's fronts are nan/null"
"$PFSPH" analyze front vfirst --sections 4 --plane -12.5e-3 --csv vf.csv --json vf.json > vf.txt 2> vf.err ||
  { cat vf.err; fail "front vfirst: exit $?"; }
$PY - <<'PY' || { cat vf.txt vf.csv; exit 1; }
import csv, json, math, sys
def fail(m): print("FAIL: " + m, file=sys.stderr); sys.exit(1)
rows = list(csv.DictReader(open("vf.csv")))
j = json.load(open("vf.json"))
if [r["arrived_at_first"] for r in rows] != ["0", "0", "1", "0"]: fail(f"CSV arrived_at_first {[r['arrived_at_first'] for r in rows]}")
if [s["arrived_at_first"] for s in j["section"]] != [False, False, True, False]: fail("JSON arrived_at_first")
if abs(float(rows[2]["arrival"]) - 0.05) > 1e-12: fail(f"section 3 arrival {rows[2]['arrival']}: the first snapshot's time")
if not (0.05 < float(rows[0]["arrival"]) < 0.2 and 0.05 < float(rows[1]["arrival"]) < 0.1): fail("interpolated arrivals")
if rows[3]["front_first"] != "nan" or rows[3]["front_last"] != "nan": fail(f"dry section 4: {rows[3]}")
if j["section"][3]["front_first"] is not None or j["section"][3]["front_last"] is not None: fail("dry section: JSON not null")
if abs(float(rows[0]["front_first"]) - 5e-3) > 1e-9: fail(f"section 1 front_first {rows[0]['front_first']}")
if not j["arrived_at_first"]: fail("whole fracture: arrived_at_first")
PY
grep -q "0.05 \*$" vf.txt && grep -q "already at or past the plane in the first snapshot" vf.txt || { cat vf.txt; fail "text: no flag"; }

echo "PASS: analyze front on periodic and inclined fractures"

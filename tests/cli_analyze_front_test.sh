#!/usr/bin/env bash
# End to end: `pfsph analyze front` on generated run directories (snapshots.pvd, VTUs written by
# tests/data/vtu_writer.py, run.json) where the fracture studies' frame matters:
#  - a periodic width: a slug straddling the periodic face x = 0 / 20 mm is one fingertip (its
#    width and centre those of the one slug) and --min-cluster keeps it.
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

echo "PASS: analyze front on a periodic fracture"

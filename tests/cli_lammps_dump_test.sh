#!/usr/bin/env bash
# End to end: LAMMPS custom dumps read by pfsph's analysis (validation/lammps_cross_check.py
# to-vtu, used by the study `lammps-cross-check`). A spherical cap of known contact angle on
# a slab, written as two LAMMPS dump frames (atoms shuffled, LAMMPS types 1 fluid and 2 solid),
# is converted; `pfsph analyze contact-angle` on the converted run must find the cap's angle,
# the .pvd must carry time = step * dt, and a dump without positions must be a clear error.
# Also checks the pairwise-force table the study gives LAMMPS against spec §3's formula.
#
# Usage (ctest does this): bash tests/cli_lammps_dump_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-lammps-dump "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
PY=python3
[[ -x /usr/bin/python3 ]] && PY=/usr/bin/python3  # Debian's, with numpy
CONV="$SRC/validation/lammps_cross_check.py"
CASE_CA="$SRC/validation/cases/contact-angle.toml"   # dx = 5e-5 m, h = 1.71e-4 m

mkdir run
"$PY" - run <<'PY' || fail "writing the dumps failed"
import math, random, sys
dx, R, theta = 5e-5, 1.0e-3, math.radians(120.0)
yc = -R * math.cos(theta)            # sphere centre above the surface y = 0 (cap: y > 0)
atoms = []
n = int(R / dx) + 2
for i in range(-n, n + 1):
    for j in range(0, 2 * n):
        for k in range(-n, n + 1):
            x, y, z = (i + 0.5) * dx, (j + 0.5) * dx, (k + 0.5) * dx
            if x * x + (y - yc) ** 2 + z * z <= R * R:
                atoms.append((1, x, y, z))
for i in range(-40, 40):
    for j in range(-4, 0):
        for k in range(-40, 40):
            atoms.append((2, (i + 0.5) * dx, (j + 0.5) * dx, (k + 0.5) * dx))
random.seed(3)
ids = list(range(1, len(atoms) + 1))
for step in (0, 400):
    random.shuffle(ids)
    with open(f"{sys.argv[1]}/snap.{step}.txt", "w") as f:
        f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(atoms)}\n")
        f.write("ITEM: BOX BOUNDS ff ff ff\n-2e-3 2e-3\n-2e-4 2e-3\n-2e-3 2e-3\n")
        f.write("ITEM: ATOMS id type x y z vx vy vz c_rho\n")
        for a_id in ids:
            t, x, y, z = atoms[a_id - 1]
            f.write(f"{a_id} {t} {x:.10g} {y:.10g} {z:.10g} 0 0 0 1000\n")
PY

"$PY" "$CONV" to-vtu run --dt 2.5e-6 > conv.log 2>&1 || fail "to-vtu exited $?: $(cat conv.log)"
grep -q "wrote 2 snapshots" conv.log || fail "to-vtu: $(cat conv.log)"
grep -q 'timestep="0.001" file="snapshots/snap_000400.vtu"' run/snapshots.pvd ||
  fail "snapshots.pvd lacks step 400 at t = 400 * 2.5e-6 s: $(cat run/snapshots.pvd)"

"$PFSPH" analyze contact-angle run/snapshots/snap_000400.vtu --case "$CASE_CA" --json ca.json > ca.log 2>&1 ||
  fail "analyze contact-angle exited $?: $(cat ca.log)"
"$PY" - <<'PY' || fail "contact angle of the converted cap: $(cat ca.json)"
import json
a = json.load(open("ca.json"))
assert abs(a["surface_y"]) < 1e-12, a["surface_y"]          # top of the slab's cells: y = 0
assert abs(a["theta_mean_deg"] - 120.0) < 3.0, a["theta_mean_deg"]
assert abs(a["base_radius_x"] - 1.0e-3 * 0.8660) < 1.5e-4, a["base_radius_x"]
PY

# The converted file carries the LAMMPS ids in order and the fluid/solid split.
PFSPH_TEST_DATA="$SRC/tests/data" "$PY" - <<'PY' || fail "converted snapshot's ids/types"
import os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_reader import read_vtu
def fail(m): raise SystemExit(m)
n, t, step, arr = read_vtu("run/snapshots/snap_000400.vtu", fail)
assert step == 400 and abs(t - 1e-3) < 1e-15, (t, step)
ids = list(arr["id"])
assert ids == sorted(ids) and ids[0] == 1 and ids[-1] == n, ids[:3]
nf = sum(1 for v in arr["type"] if v == 0)
assert 0 < nf < n, nf
PY

# A dump without positions: a clear error naming the file and the column.
mkdir bad
printf 'ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id type vx\n1 1 0\n' > bad/snap.0.txt
if "$PY" "$CONV" to-vtu bad --dt 1e-6 > bad.log 2>&1; then fail "a dump without x y z was accepted"; fi
grep -q "bad/snap.0.txt: dump has no column 'x'" bad.log || fail "unclear error: $(cat bad.log)"

# The pairwise-force table against spec §3 at reference points (A = 8, B = -1).
"$PY" - "$SRC/validation" <<'PY' || fail "pairwise-force table"
import sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import lammps_cross_check as L
h, s = 1.71e-4, 3.5e-6
L.write_pairwise_table("pf.table", h, [("PF_FF", s)], n=2000)
rows = [l.split() for l in open("pf.table").read().splitlines()[4:] if l.strip()]
r = np.array([float(x[1]) for x in rows]); e = np.array([float(x[2]) for x in rows])
f = np.array([float(x[3]) for x in rows])
def at(x): return float(np.interp(x, r, f))
# r -> 0: 8 W~(0) - W~(0) = 7; r = h/2: the short part ends, W~(h/2, h) = 1 - 1.5 + 0.75 = 0.25;
# r = h/4: 8 W~(h/4, h/2) = 8 * 0.25 = 2, W~(h/4, h) = 1 - 1.5/4 + 0.75/8 = 0.71875.
assert abs(f[0] / s - 7.0) < 0.02, f[0] / s
assert abs(at(h / 2) / s + 0.25) < 1e-3, at(h / 2) / s
assert abs(at(h / 4) / s - (2.0 - 0.71875)) < 1e-3, at(h / 4) / s
assert f[-1] == 0.0 and e[-1] == 0.0
# -dE/dr = F
de = -np.gradient(e, r)
assert np.abs(de[5:-5] - f[5:-5]).max() < 1e-3 * s, np.abs(de - f).max()
PY
# The mid-run state both codes start from (write_state): pfsph reads its case and data file
# back to the same particles, positions to the bit, velocities and kinds; the damped step
# count is pfsph's (the steps that start at t < until); and the symmetry-broken start.
"$PY" - "$SRC/validation" "$PFSPH" "$CASE_CA" <<'PY' || fail "mid-run state file"
import subprocess, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import lammps_cross_check as L, validate as V
pfsph, case = sys.argv[2], sys.argv[3]
s = V.read_vtu("run/snapshots/snap_000400.vtu")
fluid = s["type"] == 0
p = {"rho0": 1000.0, "dx": 5e-5}
# (the converted dump's velocities are zero: give the fluid some, Float32 as pfsph writes them)
vel = np.zeros((len(fluid), 3), np.float32)
vel[fluid] = (np.arange(3 * fluid.sum()).reshape(-1, 3) % 7 - 3) * np.float32(0.0137)
orig = V.read_vtu
V.read_vtu = lambda path: dict(orig(path), velocity=vel)
mcase = L.write_state("run/snapshots/snap_000400.vtu", case, "state", p)
V.read_vtu = orig
r = subprocess.run([pfsph, "export", mcase, "--out", "state/back.csv"], capture_output=True, text=True)
assert r.returncode == 0, r.stdout + r.stderr
rows = [l.split(",") for l in open("state/back.csv").read().splitlines() if l and not l.startswith("#")]
head, rows = rows[0], rows[1:]
col = {c: head.index(c) for c in ("x", "y", "z", "type", "vx", "vy", "vz")}
got = np.array([[float(r[col[c]]) for c in ("x", "y", "z")] for r in rows])
o = np.argsort(s["id"])
assert len(rows) == len(o), (len(rows), len(o))
assert np.array_equal(got, s["Points"][o]), np.abs(got - s["Points"][o]).max()
assert [r[col["type"]] for r in rows] == ["fluid" if f else "substrate" for f in fluid[o]]
gv = np.array([[float(r[col[c]]) for c in ("vx", "vy", "vz")] for r in rows])
assert np.array_equal(gv, vel[o].astype(float)), np.abs(gv - vel[o]).max()
dt = L.DT
assert L.damped_steps(1e-3, dt) == 316  # 315 dt = 0.9975 ms < 1 ms <= 316 dt
assert L.damped_steps(0.0, dt) == 0
# The study's start: the case's lattice with the fluid moved by at most 1e-9 m per axis; the
# solids untouched; pfsph reads it back to the bit; the lattice's mirror symmetry is exact
# before and broken after.
import types
T = types.SimpleNamespace(pf=V.Pfsph(pfsph, 1, False))
p = dict(L.case_parameters(case), sets=[])
mcase = L.symmetry_broken_start(T, case, "start", p, amplitude=1e-9, seed=3)
r = subprocess.run([pfsph, "export", case, "--out", "start/lattice.csv"], capture_output=True, text=True)
assert r.returncode == 0, r.stdout + r.stderr
r = subprocess.run([pfsph, "export", mcase, "--out", "start/back.csv"], capture_output=True, text=True)
assert r.returncode == 0, r.stdout + r.stderr
def read(path):
    rows = [l.split(",") for l in open(path).read().splitlines() if l and not l.startswith("#")]
    c = {k: rows[0].index(k) for k in ("x", "y", "z", "type")}
    return (np.array([[float(r[c[k]]) for k in ("x", "y", "z")] for r in rows[1:]]),
            np.array([r[c["type"]] == "fluid" for r in rows[1:]]))
lat, fl = read("start/lattice.csv")
back, fl2 = read("start/back.csv")
assert np.array_equal(fl, fl2) and 10000 < fl.sum() < len(fl)
d = np.abs(back - lat)
assert d[~fl].max() == 0.0, d[~fl].max()
assert 0.9e-9 < d[fl].max() <= 1e-9 and d[fl].mean() > 2e-10, (d[fl].max(), d[fl].mean())
state = open("start/state.data").read()
assert state.count("\n") > 2 * len(lat) and "Atoms # sph" in state and "Velocities" in state
partner = L.mirror_partners(lat, fl, 5e-5)
sel = partner >= 0
assert sel.sum() == fl.sum()  # (the sphere is symmetric about x = 0)
assert np.abs(lat[sel, 0] + lat[partner[sel], 0]).max() < 1e-18
asym = np.sqrt(((back[sel, 0] + back[partner[sel], 0]) ** 2).mean())
assert 3e-10 < asym < 1.2e-9, asym
PY
echo "cli_lammps_dump_test: OK"

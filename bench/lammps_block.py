#!/usr/bin/env python3
"""LAMMPS (SPH package) input for the benchmark case "water block resting in a
closed solid box", and a parser for its log.

Geometry: a simple-cubic lattice of spacing dx. The fluid is a cube of nf^3
particles at ((i+0.5) dx, (j+0.5) dx, (k+0.5) dx), i, j, k = 0 .. nf-1; the walls
are WALL_LAYERS layers of the same lattice on all six sides, so the whole set is a
cube of (nf + 2*WALL_LAYERS)^3 particles and the box is closed (an open top is
unstable in this formulation, see shared/notes/lammps-baseline.md).

Usage:
  lammps_block.py gen --nf 36 [--warmup 20] [--steps 200] [-o in.block]
  lammps_block.py counts --nf 36           # prints "fluid wall total"
  lammps_block.py parse LOG [--steps 200]  # prints one JSON object
  lammps_block.py choose --total 100000    # nf whose total count is nearest
  lammps_block.py pfsph-case --nf 36 [--steps 220] [-o block.toml]
                                           # the same block as a pfsph case file
                                           # (--pairwise: pfsph's pairwise force on)
"""
import argparse
import json
import re
import sys

# Chapters 5-6 parameters (SI units).
DX = 2e-4          # particle spacing [m]
H = 6.84e-4        # kernel cut-off radius [m] (= 3.42 dx)
RHO0 = 1000.0      # reference density [kg/m^3]
C0 = 2.5           # speed of sound [m/s]
MU = 1.296e-3      # dynamic viscosity [Pa s]
GAMMA = 7          # Tait exponent; sph/taitwater* hard-codes 7
DT = 2e-5          # time step [s]
G = 9.81           # gravity [m/s^2], along -y
WALL_LAYERS = 5    # fewer than 5 layers at h = 3.42 dx lose atoms (see the note)


def counts(nf):
    """(fluid, wall, total) particle counts for a fluid cube of nf^3."""
    total = (nf + 2 * WALL_LAYERS) ** 3
    fluid = nf ** 3
    return fluid, total - fluid, total


def choose_nf(target_total):
    """nf whose total (fluid + wall) count is nearest target_total."""
    best = None
    for nf in range(1, 2000):
        t = counts(nf)[2]
        if best is None or abs(t - target_total) < abs(counts(best)[2] - target_total):
            best = nf
        if t > 2 * target_total:
            break
    return best


def generate(nf, warmup=20, steps=200):
    fluid, wall, total = counts(nf)
    L = nf * DX
    w = WALL_LAYERS * DX
    mass = RHO0 * DX ** 3
    g = lambda x: "%.10g" % x
    return f"""\
# pfsph benchmark: water block resting in a closed solid box (LAMMPS SPH package)
# fluid {nf}^3 = {fluid}, wall {WALL_LAYERS} layers = {wall}, total {total} particles
# dx={DX} h={H} rho0={RHO0} c={C0} mu={MU} gamma={GAMMA} dt={DT} g=-{G} (y)
units           si
atom_style      sph
dimension       3
boundary        f f f
newton          on
atom_modify     map array

lattice         sc {g(DX)} origin 0.5 0.5 0.5
region          box block {g(-w)} {g(L + w)} {g(-w)} {g(L + w)} {g(-w)} {g(L + w)} units box
create_box      2 box
region          fluid block 0.0 {g(L)} 0.0 {g(L)} 0.0 {g(L)} units box
region          notfluid block 0.0 {g(L)} 0.0 {g(L)} 0.0 {g(L)} units box side out
region          wallreg intersect 2 box notfluid
create_atoms    1 region fluid
create_atoms    2 region wallreg
group           water type 1
group           walls type 2

mass            * {g(mass)}
set             group all sph/rho {g(RHO0)}

pair_style      hybrid/overlay sph/rhosum 1 sph/taitwater/morris
pair_coeff      * * sph/rhosum {g(H)}
pair_coeff      * * sph/taitwater/morris {g(RHO0)} {g(C0)} {g(MU)} {g(H)}

neighbor        {g(0.1 * H)} bin
neigh_modify    every 1 delay 0 check yes

fix             integrate_water water sph
fix             integrate_walls walls sph/stationary
fix             grav water gravity {g(G)} vector 0 -1 0

timestep        {g(DT)}
compute         rho_peratom all sph/rho/atom
compute         rho_max all reduce max c_rho_peratom
compute         rho_min water reduce min c_rho_peratom
thermo_style    custom step atoms ke c_rho_min c_rho_max
thermo_modify   lost error norm no
thermo          {max(1, steps // 4)}

# warm-up (not timed)
run             {warmup}
# timed
run             {steps}
"""


def wall_slabs(nf):
    """Six non-overlapping wall slabs (name, lo, hi) around the fluid cube [0, L]^3.

    y slabs span the whole box in x and z, x slabs span y in [0, L] and all z,
    z slabs span x and y in [0, L]; together with the fluid they tile the box."""
    L = nf * DX
    w = WALL_LAYERS * DX
    a, b = -w, L + w
    return [
        ("wall-ymin", (a, a, a), (b, 0.0, b)),
        ("wall-ymax", (a, L, a), (b, b, b)),
        ("wall-xmin", (a, 0.0, a), (0.0, L, b)),
        ("wall-xmax", (L, 0.0, a), (b, L, b)),
        ("wall-zmin", (0.0, 0.0, a), (L, L, 0.0)),
        ("wall-zmax", (0.0, 0.0, L), (L, L, b)),
    ]


# Pairwise-force strengths used with --pairwise: the placeholders of cases/bench-block.toml
# (the dissertation does not print s_ff for Chapters 5-6).
PF_S_FF = 1.0e-5
PF_S_SF = 1.0e-5


def pfsph_case(nf, steps=220, pairwise=False):
    """The same block as a pfsph case file (docs/case-format.md).

    pairwise=False matches the LAMMPS physics (no pairwise force); True switches
    pfsph's pairwise force on with the placeholder strengths above."""
    fluid, wall, total = counts(nf)
    if pairwise:
        physics_note = ("Physics: pfsph's full model, pairwise force ON (s_ff = s_sf = %g N, "
                        "placeholders); LAMMPS has no pairwise force." % PF_S_FF)
    else:
        physics_note = ("Physics as in the LAMMPS run: summation density, Tait EOS (gamma 7), "
                        "viscosity, gravity; no pairwise force.")
    s_ff = PF_S_FF if pairwise else 0.0
    s_sf = PF_S_SF if pairwise else 0.0
    L = nf * DX
    w = WALL_LAYERS * DX
    def f(x):  # always a TOML float
        t = "%.10g" % x
        return t if any(ch in t for ch in ".en") else t + ".0"
    v = lambda t: "[" + ", ".join(f(x) for x in t) + "]"
    out = [f"""\
# pfsph benchmark case: water block resting in a closed solid box.
# Generated by bench/lammps_block.py pfsph-case --nf {nf}; the LAMMPS input of
# bench/lammps_block.py gen --nf {nf} holds exactly the same particles:
# fluid {nf}^3 = {fluid}, wall {WALL_LAYERS} layers = {wall}, total {total}.
# {physics_note}
# Format: docs/case-format.md (the same as cases/bench-block.toml; the walls here are six
# non-overlapping slabs instead of "domain minus water").

[case]
name = "bench-block-nf{nf}"
description = "water block ({nf}^3) resting in a closed 5-layer solid box, for make bench"

[domain]
lo = {v((-w, -w, -w))}
hi = {v((L + w, L + w, L + w))}
periodic = [false, false, false]

[particles]
dx = {f(DX)}
h = {f(H)}
rho0 = {f(RHO0)}

[fluid]
c = {f(C0)}
gamma = {f(GAMMA)}
mu = {f(MU)}
s_ff = {f(s_ff)}

[[material]]
name = "wall"
s_sf = {f(s_sf)}

[physics]
pairwise_force = {"true" if pairwise else "false"}

[gravity]
g = [0.0, {f(-G)}, 0.0]

[time]
dt = {f(DT)}
max_steps = {steps}

[output]
snapshot_every = 0.0
series_every = {max(steps, 1)}
checkpoint_every = 0

[[body]]
name = "water"
kind = "fluid"
shape = "box"
lo = {v((0.0, 0.0, 0.0))}
hi = {v((L, L, L))}
"""]
    for name, lo, hi in wall_slabs(nf):
        out.append(f"""
[[body]]
name = "{name}"
kind = "solid"
shape = "box"
material = "wall"
lo = {v(lo)}
hi = {v(hi)}
""")
    return "".join(out)


LOOP_RE = re.compile(
    r"Loop time of\s+([0-9.eE+-]+)\s+on\s+(\d+)\s+procs\s+for\s+(\d+)\s+steps\s+with\s+(\d+)\s+atoms")


def parse(text, steps=200):
    """Metrics of the last 'Loop time' line for `steps` steps."""
    hits = [m for m in LOOP_RE.finditer(text) if int(m.group(3)) == steps]
    if not hits:
        raise ValueError(f"no 'Loop time ... for {steps} steps' line in the log")
    m = hits[-1]
    loop, procs, nsteps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    ps = atoms * nsteps / loop
    # "Per MPI rank memory allocation (min/avg/max) = a | b | c Mbytes" of the timed run
    mem = re.findall(r"memory allocation \(min/avg/max\) = \S+ \| (\S+) \| \S+ Mbytes", text[:m.start()])
    bpp = float(mem[-1]) * procs * 1048576 / atoms if mem else None
    return {
        "loop_time_s": loop, "procs": procs, "steps": nsteps, "particles": atoms,
        "particle_steps_per_s": ps, "per_core": ps / procs, "bytes_per_particle": bpp,
        "nan": bool(re.search(r"\b(nan|inf)\b", text, re.IGNORECASE)),
        "error": "ERROR" in text,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("gen"); p.add_argument("--nf", type=int, required=True)
    p.add_argument("--warmup", type=int, default=20); p.add_argument("--steps", type=int, default=200)
    p.add_argument("-o", "--output", default="-")
    p = sub.add_parser("counts"); p.add_argument("--nf", type=int, required=True)
    p = sub.add_parser("parse"); p.add_argument("log"); p.add_argument("--steps", type=int, default=200)
    p = sub.add_parser("choose"); p.add_argument("--total", type=int, required=True)
    p = sub.add_parser("pfsph-case"); p.add_argument("--nf", type=int, required=True)
    p.add_argument("--steps", type=int, default=220); p.add_argument("-o", "--output", default="-")
    p.add_argument("--pairwise", action="store_true", help="switch the pairwise force on")
    a = ap.parse_args(argv)
    if a.cmd in ("gen", "pfsph-case"):
        txt = generate(a.nf, a.warmup, a.steps) if a.cmd == "gen" else pfsph_case(a.nf, a.steps, a.pairwise)
        if a.output == "-":
            sys.stdout.write(txt)
        else:
            with open(a.output, "w") as f:
                f.write(txt)
    elif a.cmd == "counts":
        print(*counts(a.nf))
    elif a.cmd == "choose":
        print(choose_nf(a.total))
    elif a.cmd == "parse":
        with open(a.log, errors="replace") as f:
            text = f.read()
        try:
            print(json.dumps(parse(text, a.steps)))
        except ValueError as e:
            print(f"lammps_block: {e}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Study `lammps-cross-check`: the specified model run by pfsph and by an independent code,
LAMMPS's SPH package, side by side on Table 4.1's sessile droplet (docs/validation.md, section
"The same model in LAMMPS").

Why: the dissertation ran PF-SPH in a patched LAMMPS and pfsph's contact angles miss its Table
4.1. Whether pfsph solves the specified model correctly, or the miss is the model's, is
decided by running the same equations in a second code from the same particles:

- LAMMPS built from Debian's source with its two SPH pair styles patched to spec §2-3's
  Wendland C2 kernel and a Tait exponent set at run time (`PFSPH_LAMMPS_VARIANT=wendland
  bench/build_lammps.sh`, validation/lammps/patch_sph_wendland.py); its own fix sph is the
  spec's modified velocity Verlet, its sph/rhosum the summation density of fluid and solid
  particles, sph/taitwater/morris the pressure and Morris terms with the extrapolated
  velocity;
- the pairwise force (spec §3) as a `pair_style table` that this module writes from the
  spec's formula (not from pfsph's code), one section for fluid-fluid and one for
  fluid-solid pairs;
- the particles of the case as `pfsph export` writes them, the same fixed dt, gravity, and
  the start-up damping done as pfsph does it (v scaled after each step); pfsph runs with
  its wall treatment off, which LAMMPS does not have.

Two checks per parameter set: (1) the first steps particle by particle (summation density
at step 0, velocities after a few steps: the two codes must agree to float round-off, as
pfsph evaluates pairs in float), and (2) the droplet's contact angle over the last 3 ms of
the 12 ms run, measured by the same `pfsph analyze contact-angle` on both codes' snapshots
(LAMMPS dumps converted to pfsph's VTU layout). Beyond the first ~150 steps the two runs
part by chaos (a round-off difference grows tenfold every 20-40 steps in the start-up
implosion), so three more pfsph runs with dt changed by 1 part in 1e6 to 1e4 show how far
runs of one model land apart.

Each `study_*` takes the validate.py context T (pf, log, write_csv, OUT, RUNS, CASES, plt,
RunError, window_stats, snapshots, read_vtu, sha256_file) and returns (ok, fields).
"""
import json
import math
import os
import shutil
import subprocess
import sys
import time

try:
    import numpy as np
except ImportError:  # (run directly under a python3 without Debian's numpy, e.g. a pyenv shim)
    if __name__ == "__main__" and os.environ.get("PFSPH_VALIDATE_REEXEC") != "1" and os.path.exists("/usr/bin/python3"):
        os.environ["PFSPH_VALIDATE_REEXEC"] = "1"
        os.execv("/usr/bin/python3", ["/usr/bin/python3", os.path.abspath(__file__)] + sys.argv[1:])
    raise SystemExit("lammps_cross_check: numpy is missing (apt-get install python3-numpy, or scripts/install-deps.sh)")

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

CASE = "contact-angle.toml"            # Table 4.1's droplet, R0 = 0.8 mm, 12 ms
DT = 0.25 * (1.71e-4 / 3.0) / 4.5     # s: pfsph's own (sound-speed) step for this case, fixed in both
SNAP_STEPS = 158                       # dump every 158 steps (5.0e-4 s), as the case's snapshots
EARLY_STEPS = 5                        # the particle-by-particle check: steps 0..5, every step
WINDOW = 3.0e-3                        # s: angle averaged over the last 3 ms, as contact-angles
# Parameter sets: (name, s_sf in N, Tait gamma). gamma = 3 is Chapter 4's printed value; 7 is
# LAMMPS's own exponent (docs/validation.md, "The equation of state's exponent").
SETS = [("ssf0-g3", 0.0, 3.0), ("ssf1.0e-06-g3", 1.0e-6, 3.0), ("ssf0-g7", 0.0, 7.0)]
ANGLE_TOL = 3.0     # deg: |mean theta of pfsph's runs - theta_lammps| allowed (same model)
# The control runs' dt factors (pfsph's ensemble: the reference run and these three).
PERTURBATIONS = [1 - 1e-6, 1 + 1e-5, 1 - 1e-4]
RHO_TOL = 1e-5      # relative: step-0 summation density (pfsph writes Float32)
VEL_TOL = 1e-3      # relative to the largest speed: velocities after EARLY_STEPS steps
JITTER_M = 1.0e-9   # m (2e-5 dx): the random offset that breaks the start's lattice symmetry
JITTER_SEED = 1
TABLE_POINTS = 20000  # points of the pairwise-force table (file and LAMMPS's interpolation table)
MIDRUN_T = 4.0e-3   # s: the flowing state both codes start from for the viscous-term check
MIDRUN_VEL_TOL = 1e-4  # relative to the largest speed (float round-off gave 3.5e-5; a rank
                       # boundary's stale vest 3.8e-4, patch_sph_wendland.py)


# ------------------------------------------------------------------------ LAMMPS side

def lammps_binary(T):
    """The patched binary, built (about 8 min) and cached on first use."""
    env = dict(os.environ, PFSPH_LAMMPS_VARIANT="wendland")
    p = subprocess.run(["bash", os.path.join(ROOT, "bench", "build_lammps.sh")], env=env,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise T.RunError("bench/build_lammps.sh (wendland) failed: " + " | ".join(p.stderr.strip().splitlines()[-3:]))
    return p.stdout.strip().splitlines()[-1]


def force_shape(r, H):
    """Spec §2's M4 spline scaled to W~(0) = 1, support H (q = 2r/H)."""
    q = 2.0 * np.asarray(r) / H
    return np.where(q < 1.0, 1.0 - 1.5 * q ** 2 + 0.75 * q ** 3, np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))


def pairwise_force(r, h, s):
    """Spec §3: F = s (A W~(r, h/2) + B W~(r, h)), A = 8, B = -1; positive pushes apart."""
    return s * (8.0 * force_shape(r, 0.5 * h) - force_shape(r, h))


def write_pairwise_table(path, h, strengths, n=20000):
    """A LAMMPS `pair_style table` file, one section per (keyword, s), r from h/n to h.
    Energy E(r) = integral_r^h F dr (trapezoid on the same points); LAMMPS integrates the
    force column, the energy only enters its thermo output."""
    r = np.linspace(h / n, h, n)
    lines = ["# pfsph lammps-cross-check: spec §3 pairwise force, A = 8, B = -1, h = %.10g m" % h, ""]
    for key, s in strengths:
        f = pairwise_force(r, h, s)
        e = np.zeros_like(f)
        e[:-1] = np.cumsum(((f[1:] + f[:-1]) * 0.5 * np.diff(r))[::-1])[::-1]
        lines += [key, f"N {n} R {r[0]:.17g} {r[-1]:.17g}", ""]
        lines += [f"{i + 1} {r[i]:.17g} {e[i]:.17g} {f[i]:.17g}" for i in range(n)]
        lines.append("")
    with open(path, "w") as fh:
        fh.write("\n".join(lines))


def export_to_sph_data(export_path, out_path, rho0):
    """pfsph export's LAMMPS data file (atom style atomic) -> atom style sph
    (id type rho esph cv x y z), every particle at density rho0; returns the particle count."""
    with open(export_path) as f:
        lines = f.read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("Atoms"))
    head, atoms = lines[:k], []
    for l in lines[k + 1:]:
        if l.strip():
            atoms.append(l.split())
    with open(out_path, "w") as f:
        f.write("\n".join(head) + "\n")
        f.write("Atoms # sph\n\n")
        for a in atoms:
            f.write(f"{a[0]} {a[1]} {rho0!r} 0 1 {a[2]} {a[3]} {a[4]}\n")
    return len(atoms)


def lammps_input(p, data, table, dt, steps, damp_steps, damp_factor, dump_every, dump_name, dump_format):
    """The LAMMPS input: spec §3 in LAMMPS's own terms (p: case parameters). The start-up
    damping (pfsph: v *= exp(-rate dt) after each step's final kick while t < until) is done
    by the patched fix sph in one `run` (run_lammps passes damp_steps and damp_factor in
    PFSPH_LMP_DAMP_STEPS / _FACTOR); the comment line records them in the input."""
    g = lambda v: f"{v:.17g}"  # noqa: E731
    sf = ["pair_coeff      1 2 table " + table + " PF_SF " + g(p["h"])] if p["s_sf"] > 0 else []
    return "\n".join([
        "# pfsph lammps-cross-check (validation/lammps_cross_check.py): spec §3 in LAMMPS",
        f"# start-up damping by the patched fix sph: steps 1..{damp_steps}, v *= {g(damp_factor)} after the final kick",
        "units           si",
        "atom_style      sph",
        "dimension       3",
        "boundary        f f f",
        "newton          on",
        f"read_data       {data}",
        "group           fluid type 1",
        "group           solid type 2",
        f"pair_style      hybrid/overlay sph/rhosum 1 sph/taitwater/morris table linear {p.get('table_points', TABLE_POINTS)}",
        f"pair_coeff      * * sph/rhosum {g(p['h'])}",
        f"pair_coeff      * * sph/taitwater/morris {g(p['rho0'])} {g(p['c'])} {g(p['mu'])} {g(p['h'])}",
        f"pair_coeff      1 1 table {table} PF_FF {g(p['h'])}",
        *sf,
        f"neighbor        {g(0.1 * p['h'])} bin",
        "neigh_modify    every 1 delay 0 check yes",
        "compute         rho all sph/rho/atom",
        "fix             move fluid sph",
        "fix             still solid sph/stationary",
        f"fix             grav fluid gravity {g(p['g'])} vector 0 -1 0",
        f"timestep        {g(dt)}",
        "thermo_style    custom step time atoms ke",
        "thermo_modify   lost ignore norm no",
        f"thermo          {max(1, steps // 20)}",
        f"dump            snap all custom {dump_every} {dump_name}.*.txt id type x y z vx vy vz c_rho",
        f"dump_modify     snap format float {dump_format}",
        f"run             {steps}",
        ""]) + "\n"


def read_dump(path):
    """A LAMMPS custom dump (one frame): step and {column: array}."""
    with open(path) as f:
        lines = f.read().splitlines()
    step = int(lines[lines.index("ITEM: TIMESTEP") + 1])
    k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    rows = np.array([l.split() for l in lines[k + 1:] if l.strip()], dtype=float)
    return step, {c: rows[:, j] for j, c in enumerate(cols)}


def write_vtu(path, time_s, step, pos, type01, ids, vel, rho):
    """pfsph's snapshot layout (appended raw, UInt64 headers), so that `pfsph analyze` and
    ParaView read LAMMPS's frames as they read pfsph's."""
    n = len(type01)
    blocks, arrays, off = [], [], 0

    def add(section, name, vtype, arr, comps=1):
        nonlocal off
        b = np.ascontiguousarray(arr).tobytes()
        count = 'NumberOfTuples="1"' if section == "FieldData" else f'NumberOfComponents="{comps}"'
        arrays.append((section, f'<DataArray type="{vtype}" Name="{name}" {count} format="appended" offset="{off}"/>'))
        blocks.append(np.uint64(len(b)).tobytes() + b)
        off += 8 + len(b)

    add("FieldData", "TIME", "Float64", np.array([time_s], "<f8"))
    add("FieldData", "STEP", "UInt64", np.array([step], "<u8"))
    add("PointData", "type", "UInt8", np.asarray(type01, "u1"))
    add("PointData", "id", "UInt64", np.asarray(ids, "<u8"))
    add("PointData", "velocity", "Float32", np.asarray(vel, "<f4"), 3)
    add("PointData", "density", "Float32", np.asarray(rho, "<f4"))
    add("Points", "Points", "Float64", np.asarray(pos, "<f8"), 3)
    add("Cells", "connectivity", "Int64", np.arange(n, dtype="<i8"))
    add("Cells", "offsets", "Int64", np.arange(1, n + 1, dtype="<i8"))
    add("Cells", "types", "UInt8", np.ones(n, "u1"))
    sec = lambda s: "\n".join("        " + a for t, a in arrays if t == s)  # noqa: E731
    head = (f'<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
            f'header_type="UInt64">\n  <UnstructuredGrid>\n    <FieldData>\n{sec("FieldData")}\n    </FieldData>\n'
            f'    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">\n      <PointData>\n{sec("PointData")}\n'
            f'      </PointData>\n      <Points>\n{sec("Points")}\n      </Points>\n      <Cells>\n{sec("Cells")}\n'
            f'      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding="raw">\n   _')
    with open(path + ".tmp", "wb") as f:
        f.write(head.encode() + b"".join(blocks) + b"\n  </AppendedData>\n</VTKFile>\n")
    os.replace(path + ".tmp", path)


def dumps_to_run(rundir, dt, prefix="snap", fluid_types=(1,)):
    """Converts every <prefix>.<step>.txt LAMMPS custom dump in rundir (columns id type x y z,
    optionally vx vy vz and c_rho) to rundir/snapshots/*.vtu + snapshots.pvd in pfsph's layout;
    atom types in fluid_types become fluid (type 0), the others solid. Returns the frame count."""
    os.makedirs(os.path.join(rundir, "snapshots"), exist_ok=True)
    frames = []
    for f in os.listdir(rundir):
        parts = f.split(".")
        if len(parts) == 3 and parts[0] == prefix and parts[2] == "txt" and parts[1].isdigit():
            frames.append((int(parts[1]), f))
    entries = []
    for step, f in sorted(frames):
        _, d = read_dump(os.path.join(rundir, f))
        for c in ("id", "type", "x", "y", "z"):
            if c not in d:
                raise ValueError(f"{os.path.join(rundir, f)}: dump has no column '{c}' (needs id type x y z)")
        order = np.argsort(d["id"])
        pick = lambda c: d[c][order] if c in d else np.zeros(len(order))  # noqa: E731
        rel = f"snapshots/snap_{step:06d}.vtu"
        solid = ~np.isin(pick("type").astype(int), list(fluid_types))
        write_vtu(os.path.join(rundir, rel), step * dt, step,
                  np.column_stack([pick("x"), pick("y"), pick("z")]), solid.astype("u1"),
                  pick("id").astype("u8"), np.column_stack([pick("vx"), pick("vy"), pick("vz")]), pick("c_rho"))
        entries.append((step * dt, rel))
    tmp = os.path.join(rundir, "snapshots.pvd.tmp")
    with open(tmp, "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n')
        for t, rel in entries:
            f.write(f'    <DataSet timestep="{t:.17g}" file="{rel}"/>\n')
        f.write("  </Collection>\n</VTKFile>\n")
    os.replace(tmp, os.path.join(rundir, "snapshots.pvd"))
    return len(entries)


def damped_steps(until, dt):
    """How many steps pfsph damps: those that start at t < until, t summed step by step in
    double as pfsph sums it."""
    n, t = 0, 0.0
    while t < until:
        n, t = n + 1, t + dt
    return n


def write_state(snapshot, case, outdir, p):
    """A pfsph snapshot as the start of a run in both codes (write_state_arrays; the fluid's
    velocities as written, Float32, the solids' zero). Returns the case path."""
    import validate as v
    s = v.read_vtu(snapshot)
    o = np.argsort(s["id"])
    fluid = s["type"][o] == 0
    vel = np.where(fluid[:, None], s["velocity"][o].astype(float), 0.0)
    return write_state_arrays(s["Points"][o], vel, fluid, case, outdir, p, f"state of {snapshot}")


def symmetry_broken_start(T, case, outdir, p, amplitude=JITTER_M, seed=JITTER_SEED):
    """The case's particles (pfsph export) with every fluid particle moved by a uniform random
    offset of up to `amplitude` per axis (seeded), at rest, as the start of both codes
    (write_state_arrays). Why: the lattice sphere is mirror-symmetric in x and z and under
    x <-> z, and LAMMPS's double arithmetic keeps that symmetry to 1e-10 m through the
    start-up implosion (300 steps), while pfsph's float pair arithmetic breaks it at 1e-10 m
    by step 50. The symmetric start-up relaxes differently (at s_sf = 0, gamma 3, LAMMPS kept
    40 % less kinetic energy at 0.95 ms; from the same state at step 150 both codes agree), and
    that, not the model, set LAMMPS's angles 0.8-3.4 deg above pfsph's (docs/validation.md).
    Returns the case path."""
    export = os.path.join(outdir, "export.data")
    os.makedirs(outdir, exist_ok=True)
    T.pf.export(case, export, p["sets"])
    with open(export) as f:
        lines = f.read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("Atoms"))
    end = next((i for i in range(k + 2, len(lines)) if lines[i].strip() and not lines[i].strip()[0].isdigit()), len(lines))
    rows = np.array([l.split()[:5] for l in lines[k + 1:end] if l.strip()], dtype=float)
    rows = rows[np.argsort(rows[:, 0])]
    fluid = rows[:, 1] == 1
    pos = rows[:, 2:5].copy()
    rng = np.random.default_rng(seed)
    pos[fluid] += rng.uniform(-amplitude, amplitude, (int(fluid.sum()), 3))
    title = f"export of {os.path.basename(case)}, fluid moved by up to {amplitude!r} m per axis (seed {seed})"
    return write_state_arrays(pos, np.zeros_like(pos), fluid, case, outdir, p, title)


def write_state_arrays(pos, vel, fluid, case, outdir, p, title):
    """outdir/state.data (LAMMPS atom style sph, with Velocities; ids 1..n in array order, type
    1 fluid and 2 the slab) and outdir/case.toml, the validation case with its bodies replaced
    by that file (and its hash in a comment, so that validate.py --reuse sees a new state).
    Returns the case path."""
    import validate as v
    with open(case) as f:
        text = f.read()
    lo, hi = [], []
    for key in ("lo", "hi"):
        line = next(l for l in text.splitlines() if l.startswith(key + " = ["))
        (lo if key == "lo" else hi).extend(float(x) for x in line.split("[")[1].split("]")[0].split(","))
    n = len(pos)
    lines = [f"pfsph lammps-cross-check: {title}", "", f"{n} atoms", "2 atom types", ""]
    lines += [f"{lo[k]!r} {hi[k]!r} {a}lo {a}hi" for k, a in enumerate("xyz")]
    m = p["rho0"] * p["dx"] ** 3
    lines += ["", "Masses", "", f"1 {m!r} # fluid", f"2 {m!r} # substrate", "", "Atoms # sph", ""]
    rho0 = p["rho0"]
    lines += [f"{i + 1} {1 if fluid[i] else 2} {rho0!r} 0 1 {pos[i, 0]!r} {pos[i, 1]!r} {pos[i, 2]!r}" for i in range(n)]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {vel[i, 0]!r} {vel[i, 1]!r} {vel[i, 2]!r}" for i in range(n)]
    os.makedirs(outdir, exist_ok=True)
    state = os.path.join(outdir, "state.data")
    with open(state + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(state + ".tmp", state)
    body = text[:text.index("[[body]]")]
    with open(os.path.join(outdir, "case.toml"), "w") as f:
        f.write(body + f"# state.data sha256 {v.sha256_file(state)}\n[[body]]\nname = \"state\"\nshape = \"file\"\n"
                "file = \"state.data\"\ntypes = { 1 = \"fluid\", 2 = \"substrate\" }\noverlap = \"keep\"\n")
    return os.path.join(outdir, "case.toml")


def midrun_comparison(T, lmp, snap, p, case, name, first_common, ranks=1, steps=EARLY_STEPS):
    """Both codes from a pfsph snapshot (positions and velocities) for `steps` undamped steps;
    LAMMPS on `ranks` ranks, one in the study: every `run` recomputes the forces in its set-up
    with the ghost atoms' vest of the last communication, not = v as for owned atoms, and from
    a flowing state that changes the viscous force within h of a rank boundary
    (patch_sph_wendland.py). Returns early_comparison's dict at `steps`, with the state's time
    `t` and `by_z`: the largest velocity difference (relative) at |z| < 100 um and beyond."""
    study = "lammps-cross-check"
    indir = os.path.join(T.RUNS, study, f"{name}-midrun-state")
    if os.path.isdir(indir):
        shutil.rmtree(indir)
    mcase = write_state(snap, case, indir, p)
    sets = [x for x in first_common] + ["run.damping.until=0.0", f"time.end={steps * DT * (1 + 1e-9)!r}",
                                        f"output.snapshot_every={DT * (1 - 1e-6)!r}"]
    pf_dir, _, _ = T.pf.run(study, f"{name}-pfsph-midrun", mcase, sets)
    lmp_dir = os.path.join(T.RUNS, study, f"{name}-lammps-midrun")
    run_lammps(T, lmp, lmp_dir, p, ranks, steps, True, state=os.path.join(indir, "state.data"))
    out = early_comparison(T, pf_dir, lmp_dir, steps)[steps]
    # Where the differences are: near the plane z = 0 (two ranks split the slab's x-z square
    # there) or elsewhere.
    s = {int(T.read_vtu(x)["STEP"][0]): x for _, x in T.snapshots(pf_dir)}
    q = T.read_vtu(s[steps])
    _, d = read_dump(os.path.join(lmp_dir, f"early.{steps}.txt"))
    o, po = np.argsort(d["id"]), np.argsort(q["id"])
    dv = np.abs(np.column_stack([d["vx"][o], d["vy"][o], d["vz"][o]]) - q["velocity"][po].astype(float)).max(axis=1)
    near = np.abs(d["z"][o]) < 1e-4
    out["by_z"] = (float(dv[near].max() / out["speed_max"]), float(dv[~near].max() / out["speed_max"]))
    out["t"] = float(T.read_vtu(snap)["TIME"][0])
    return out


def run_lammps(T, lmp, rundir, p, threads, steps, early, dump_every=None, damped=None, state=None):
    """Writes the data, table and input into rundir and runs LAMMPS on `threads` MPI ranks.
    early: dumps early.<step>.txt at full precision, every `dump_every` steps (default 1),
    undamped unless `damped`; otherwise snap.<step>.txt every SNAP_STEPS, with the case's
    damping. state: an atom-style-sph data file to start from instead of the case's bodies."""
    kept = rundir + ".kept"
    if os.path.exists(kept):
        shutil.rmtree(kept)
    if os.path.exists(rundir):
        if getattr(T.pf, "reuse", False):
            os.replace(rundir, kept)  # a candidate for reuse below
        else:
            shutil.rmtree(rundir)
    os.makedirs(rundir)
    if state:
        shutil.copyfile(state, os.path.join(rundir, "particles.data"))
        n = next(int(l.split()[0]) for l in open(state) if l.strip().endswith(" atoms"))
    else:
        export = os.path.join(rundir, "export.data")
        T.pf.export(p["case"], export, p["sets"])
        n = export_to_sph_data(export, os.path.join(rundir, "particles.data"), p["rho0"])
    keys = [("PF_FF", p["s_ff"])] + ([("PF_SF", p["s_sf"])] if p["s_sf"] > 0 else [])
    write_pairwise_table(os.path.join(rundir, "pairwise.table"), p["h"], keys, n=p.get("table_points", TABLE_POINTS))
    damped = (not early) if damped is None else damped
    dump_every = dump_every or (1 if early else SNAP_STEPS)
    damp_steps = damped_steps(p["damp_until"], DT) if damped else 0
    damp_factor = math.exp(-p["damp_rate"] * DT)
    with open(os.path.join(rundir, "in.lmp"), "w") as f:
        f.write(lammps_input(p, "particles.data", "pairwise.table", DT, steps, damp_steps, damp_factor,
                             dump_every, "early" if early else "snap",
                             "%.17g" if early else "%.10g"))
    cmd = ["mpirun", "--allow-run-as-root", "-np", str(threads), lmp, "-in", "in.lmp", "-log", "log.lammps",
           "-screen", "none"]
    lmp_env = dict(PFSPH_LMP_GAMMA=repr(p["gamma"]), PFSPH_LMP_DAMP_STEPS=str(damp_steps),
                   PFSPH_LMP_DAMP_FACTOR=repr(damp_factor), **p.get("lmp_env", {}))
    env = dict(os.environ, OMP_NUM_THREADS="1", **lmp_env)
    # --reuse (development): a finished run with the same inputs, binary and settings is kept.
    key = {"inputs": [T.sha256_file(os.path.join(rundir, f)) for f in ("in.lmp", "pairwise.table", "particles.data")],
           "lmp": T.sha256_file(lmp), "env": lmp_env, "ranks": threads}
    stamp = os.path.join(os.path.dirname(rundir), os.path.basename(rundir) + ".done.json")
    if getattr(T.pf, "reuse", False) and os.path.exists(stamp):
        old = json.load(open(stamp))
        if old.get("key") == key and os.path.isdir(old.get("kept", "")):
            shutil.rmtree(rundir)
            os.replace(old["kept"], rundir)
            T.log("lammps-cross-check", f"{os.path.basename(rundir)}: reusing the finished LAMMPS run (same inputs)")
            _stamp(stamp, key, old["wall_s"], rundir)
            return old["wall_s"]
    T.log("lammps-cross-check", f"{os.path.basename(rundir)}: LAMMPS on {threads} ranks, {n} particles, {steps} steps")
    t0 = time.time()
    r = subprocess.run(cmd, cwd=rundir, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.time() - t0
    log_tail = ""
    if os.path.exists(os.path.join(rundir, "log.lammps")):
        log_tail = " | ".join(open(os.path.join(rundir, "log.lammps")).read().strip().splitlines()[-3:])
    if r.returncode != 0:
        raise T.RunError(f"LAMMPS in {rundir} exited {r.returncode} after {wall:.0f} s: {log_tail or r.stdout[-300:]}")
    _stamp(stamp, key, wall, rundir)
    if os.path.exists(kept):
        shutil.rmtree(kept)
    return wall


def _stamp(stamp, key, wall, rundir):
    """Records a finished LAMMPS run; run_lammps moves it aside (to <run>.kept) before it wipes
    the folder, so --reuse can put it back."""
    with open(stamp, "w") as f:
        json.dump({"key": key, "wall_s": wall, "kept": rundir + ".kept"}, f)


# ------------------------------------------------------------------------- comparison

def early_comparison(T, pf_dir, lmp_dir, early):
    """Particle by particle at steps 0 and `early`: the largest position difference, relative
    difference of the summation density, and velocity difference scaled by the largest speed."""
    pf_by_step = {}
    for _, snap in T.snapshots(pf_dir):
        s = T.read_vtu(snap)
        pf_by_step[int(s["STEP"][0])] = s
    out = {}
    for k in (0, early):
        if k not in pf_by_step:
            raise T.RunError(f"no pfsph snapshot at step {k} in {pf_dir}")
        s = pf_by_step[k]
        _, d = read_dump(os.path.join(lmp_dir, f"early.{k}.txt"))
        # pfsph export numbers the particles by id from 1 (the LAMMPS data file's atom ids).
        o = np.argsort(d["id"])
        ids = s["id"].astype(np.int64) + 1
        po = np.argsort(ids)
        if not np.array_equal(ids[po], d["id"][o].astype(np.int64)):
            raise T.RunError(f"step {k}: pfsph and LAMMPS hold different particle ids")
        pos_l = np.column_stack([d["x"][o], d["y"][o], d["z"][o]])
        vel_l = np.column_stack([d["vx"][o], d["vy"][o], d["vz"][o]])
        vel_p = s["velocity"][po].astype(float)
        vmax = max(float(np.abs(vel_l).max()), 1e-300)
        out[k] = {"pos_max_m": float(np.abs(pos_l - s["Points"][po]).max()),
                  "rho_rel_max": float(np.abs(d["c_rho"][o] / s["density"][po].astype(float) - 1).max()),
                  "vel_rel_max": float(np.abs(vel_l - vel_p).max() / vmax), "speed_max": vmax}
    return out


def angle_series(T, rundir, case, surface_y):
    """theta(t) by `pfsph analyze contact-angle` on every snapshot of a run."""
    ser = []
    for t, snap in T.snapshots(rundir):
        try:
            a = T.pf.analyze_cmd(["contact-angle", snap, "--case", case, "--surface-y", repr(surface_y)])
        except T.RunError:
            continue  # not yet touching the slab
        ser.append((t, a))
    return ser


def window_up_to(T, ser, t_end, window):
    """The window statistics of the snapshots up to t_end (the runs' common last snapshot:
    LAMMPS dumps every SNAP_STEPS steps, so its last frame can be earlier than pfsph's). A
    snapshot up to a quarter interval past t_end counts as that one: a run whose dt is a
    little shorter (the study's dt x (1 - 1e-6) and (1 - 1e-4) runs) takes each snapshot one
    step after the nominal time, and cutting at t_end exactly dropped its last one and moved
    its whole window one snapshot earlier, into the trough of the droplet's oscillation
    (0.5-0.7 deg lower; session 18)."""
    return T.window_stats([x for x in ser if x[0] <= t_end + 0.25 * SNAP_STEPS * DT], window)


def study_lammps_cross_check(T, sets=SETS, end=None, jitter=JITTER_M):
    study = "lammps-cross-check"
    lmp = lammps_binary(T)
    T.log(study, f"LAMMPS (Wendland C2 patch): {lmp}")
    case = os.path.join(T.CASES, CASE)
    params = case_parameters(case)
    end = end or params["end"]
    steps = int(math.ceil(end / DT - 1e-9))
    rows, series, wall = [], {}, 0.0
    # Every run of both codes starts from the case's particles with the lattice symmetry
    # broken by a 1e-9 m random offset (symmetry_broken_start says why); jitter = 0 (the
    # command line's `study --jitter 0`) runs the first version's symmetric start.
    start, state = case, None
    if jitter > 0:
        start_dir = os.path.join(T.RUNS, study, "start")
        start = symmetry_broken_start(T, case, start_dir, dict(params, sets=[]), amplitude=jitter)
        state = os.path.join(start_dir, "state.data")
    for name, s_sf, gamma in sets:
        common = [f"material.substrate.s_sf={s_sf!r}", f"fluid.gamma={gamma!r}", "physics.wall_treatment=false",
                  f"time.dt={DT!r}", "domain.escape=remove"]
        full = common + [f"time.end={steps * DT * (1 + 1e-12)!r}", f"output.snapshot_every={SNAP_STEPS * DT!r}"]
        first = common + ["run.damping.until=0.0", f"time.end={EARLY_STEPS * DT * (1 + 1e-9)!r}",
                          f"output.snapshot_every={DT * (1 - 1e-6)!r}"]
        p = dict(params, s_sf=s_sf, gamma=gamma, case=case, sets=[f"material.substrate.s_sf={s_sf!r}"])
        # The first steps, particle by particle (no damping in either code).
        pf_first, w0, _ = T.pf.run(study, f"{name}-pfsph-first", start, first)
        lmp_first = os.path.join(T.RUNS, study, f"{name}-lammps-first")
        w0 += run_lammps(T, lmp, lmp_first, p, T.pf.threads, EARLY_STEPS, True, state=state)
        early = early_comparison(T, pf_first, lmp_first, EARLY_STEPS)
        # The whole run, by its contact angle.
        pf_dir, w1, _ = T.pf.run(study, f"{name}-pfsph", start, full)
        # The first steps from a flowing state (the run's snapshot at MIDRUN_T): the start
        # from rest above cannot see the viscous term (every velocity is zero), this can.
        mid_snap = min(T.snapshots(pf_dir), key=lambda x: abs(x[0] - MIDRUN_T))[1]
        mid = midrun_comparison(T, lmp, mid_snap, p, case, name, first_common=common)
        # The control: pfsph again with dt changed by 1 part in 1e6 to 1e4, differences of
        # the size of the two codes' round-off and a little above (pfsph gives the same bits
        # on any thread count, so a second thread count would not perturb it). The start-up
        # implosion amplifies any difference, so their spread shows how far runs of the one
        # model land apart.
        ensemble, w3 = [], 0.0
        for k, fac in enumerate(PERTURBATIONS):
            perturbed = [x if not x.startswith("time.dt=") else f"time.dt={DT * fac!r}" for x in full]
            rd, w, _ = T.pf.run(study, f"{name}-pfsph-perturbed" + (f"{k + 1}" if k else ""), start, perturbed)
            ensemble.append(rd)
            w3 += w
        lmp_dir = os.path.join(T.RUNS, study, f"{name}-lammps")
        w2 = run_lammps(T, lmp, lmp_dir, p, T.pf.threads, steps, False, state=state)
        wall += w0 + w1 + w2 + w3
        dumps_to_run(lmp_dir, DT)
        surface_y = params["surface_y"]
        ser_p = angle_series(T, pf_dir, case, surface_y)
        ser_e = [angle_series(T, rd, case, surface_y) for rd in ensemble]
        ser_l = angle_series(T, lmp_dir, case, surface_y)
        t_end = min(x[-1][0] for x in [ser_p, ser_l] + ser_e)
        st_p, st_l = window_up_to(T, ser_p, t_end, WINDOW), window_up_to(T, ser_l, t_end, WINDOW)
        st_e = [window_up_to(T, x, t_end, WINDOW)["theta_mean"] for x in ser_e]
        ens = [st_p["theta_mean"]] + st_e
        series[name] = (ser_p, ser_l)
        d = st_p["theta_mean"] - st_l["theta_mean"]
        spread = max(ens) - min(ens)
        T.log(study, f"{name}: theta pfsph {st_p['theta_mean']:.1f} (dt perturbed: "
                     f"{', '.join(f'{x:.1f}' for x in st_e)}), "
                     f"LAMMPS {st_l['theta_mean']:.1f} (diff {d:+.1f}); "
                     f"step 0 rho {early[0]['rho_rel_max']:.2e}, step {EARLY_STEPS} v {early[EARLY_STEPS]['vel_rel_max']:.2e}, "
                     f"from {mid['t'] * 1e3:.1f} ms v {mid['vel_rel_max']:.2e}; "
                     f"wall pfsph {w1:.0f} s, LAMMPS {w2:.0f} s")
        rows.append([name, s_sf, gamma, st_p["theta_mean"], st_l["theta_mean"], d, st_p["theta_std"], st_l["theta_std"],
                     st_p["base_radius"] * 1e3, st_l["base_radius"] * 1e3, st_p["height"] * 1e3, st_l["height"] * 1e3,
                     early[0]["rho_rel_max"], early[EARLY_STEPS]["vel_rel_max"], early[EARLY_STEPS]["pos_max_m"],
                     w1, w2, min(ens), max(ens), spread, float(np.mean(ens)) - st_l["theta_mean"],
                     st_l["t_from"], st_l["t_to"], mid["vel_rel_max"], mid["t"]])
    header = ["set", "s_sf", "gamma", "theta_pfsph_deg", "theta_lammps_deg", "diff_deg", "std_pfsph_deg",
              "std_lammps_deg", "base_radius_pfsph_mm", "base_radius_lammps_mm", "height_pfsph_mm", "height_lammps_mm",
              "rho_step0_rel_max", f"vel_step{EARLY_STEPS}_rel_max", f"pos_step{EARLY_STEPS}_max_m", "pfsph_s",
              "lammps_s", "theta_pfsph_ensemble_min_deg", "theta_pfsph_ensemble_max_deg",
              "pfsph_ensemble_spread_deg", "diff_ensemble_mean_deg", "window_from_s", "window_to_s",
              f"vel_midrun_step{EARLY_STEPS}_rel_max", "midrun_t_s"]
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"), header, rows)

    fig, ax = T.plt.subplots(figsize=(7, 4.2))
    for name, (sp, sl) in series.items():
        ax.plot([t * 1e3 for t, _ in sp], [a["theta_mean_deg"] for _, a in sp], "o-", ms=3, label=f"{name} pfsph")
        ax.plot([t * 1e3 for t, _ in sl], [a["theta_mean_deg"] for _, a in sl], "s--", ms=3,
                color=ax.lines[-1].get_color(), label=f"{name} LAMMPS")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("theta_mean (deg)")
    ax.set_title("the same model in pfsph and in LAMMPS (Wendland patch)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(T.OUT, f"{study}.png"), dpi=120)
    T.plt.close(fig)

    # The angle criterion compares LAMMPS with the mean of pfsph's four runs (one run alone
    # lands up to ~1.5 deg from another by chance).
    ok = all(abs(r[20]) <= ANGLE_TOL and r[12] <= RHO_TOL and r[13] <= VEL_TOL and r[23] <= MIDRUN_VEL_TOL
             for r in rows)
    fields = []
    for r in rows:
        fields += [(f"theta_pfsph_{r[0]}", r[3]), (f"theta_lammps_{r[0]}", r[4])]
    fields += [("max_abs_diff_deg", max(abs(r[5]) for r in rows)),
               ("max_abs_diff_ensemble_mean_deg", max(abs(r[20]) for r in rows)), ("tolerance_deg", ANGLE_TOL),
               ("max_pfsph_ensemble_spread_deg", max(r[19] for r in rows)),
               ("window_ms", f"{rows[0][21] * 1e3:.1f}-{rows[0][22] * 1e3:.1f}"),
               ("rho_step0_rel_max", max(r[12] for r in rows)),
               (f"vel_step{EARLY_STEPS}_rel_max", max(r[13] for r in rows)),
               ("vel_midrun_rel_max", max(r[23] for r in rows)), ("run_s", wall)]
    return ok, fields


def case_parameters(case):
    """The parameters the LAMMPS input needs, read from the validation case's TOML (which
    writes each of them out)."""
    import tomllib
    with open(case, "rb") as f:
        c = tomllib.load(f)
    dx = c["particles"]["dx"]
    slab = next(b for b in c["body"] if b["name"] == "slab")
    return {"dx": dx, "h": c["particles"]["h"], "rho0": c["particles"]["rho0"], "c": c["fluid"]["c"],
            "mu": c["fluid"]["mu"], "s_ff": c["fluid"]["s_ff"], "g": -c["gravity"]["g"][1],
            "damp_until": c["run"]["damping"]["until"], "damp_rate": c["run"]["damping"]["rate"],
            "end": c["time"]["end"], "surface_y": slab["hi"][1]}


def _context(out, threads, pfsph=None):
    """validate.py's context for the command-line tools below (runs go under out/runs)."""
    import types
    import validate as v
    v.RUNS = os.path.join(out, "runs")  # (Pfsph.run's runs go there too, beside LAMMPS's)
    pf = v.Pfsph(pfsph or os.path.join(ROOT, "build", "pfsph"), threads, False)
    return types.SimpleNamespace(pf=pf, log=v.log, write_csv=v.write_csv, OUT=out, RUNS=os.path.join(out, "runs"),
                                 CASES=v.CASES, plt=v.plt, RunError=v.RunError, snapshots=v.snapshots,
                                 read_vtu=v.read_vtu, window_stats=v.window_stats, sha256_file=v.sha256_file)


def cli_angle(a):
    """LAMMPS alone on the study's case with chosen kernels: the angle over the last 3 ms."""
    T = _context(a.out, a.ranks, a.pfsph)
    case = os.path.join(T.CASES, CASE)
    params = case_parameters(case)
    steps = int(math.ceil(params["end"] / DT - 1e-9))
    p = dict(params, s_sf=a.s_sf, gamma=a.gamma, case=case, sets=[f"material.substrate.s_sf={a.s_sf!r}"],
             lmp_env={"PFSPH_LMP_DENSITY_KERNEL": a.density_kernel, "PFSPH_LMP_FORCE_KERNEL": a.force_kernel},
             table_points=a.table_points)
    rd = os.path.join(T.RUNS, f"lammps-{a.density_kernel}-{a.force_kernel}-g{a.gamma:g}-ssf{a.s_sf:g}-j{a.jitter:g}"
                      + ("" if a.table_points == TABLE_POINTS else f"-table{a.table_points}"))
    state = None
    if a.jitter > 0:  # (as the study: the lattice symmetry broken, symmetry_broken_start)
        symmetry_broken_start(T, case, rd + "-start", p, amplitude=a.jitter)
        state = os.path.join(rd + "-start", "state.data")
    wall = run_lammps(T, lammps_binary(T), rd, p, a.ranks, steps, False, state=state)
    dumps_to_run(rd, DT)
    st = T.window_stats(angle_series(T, rd, case, params["surface_y"]), WINDOW)
    print(f"lammps angle: density {a.density_kernel}, force {a.force_kernel}, gamma {a.gamma:g}, s_sf {a.s_sf:g} N, "
          f"jitter {a.jitter:g} m, table {a.table_points} points: "
          f"theta_mean {st['theta_mean']:.2f} deg (x {st['theta_x']:.2f}, z {st['theta_z']:.2f}; "
          f"{st['t_from'] * 1e3:.1f}-{st['t_to'] * 1e3:.1f} ms), {wall:.0f} s, run in {rd}")
    return 0


def mirror_partners(pos, fluid, dx):
    """Per fluid particle (index into pos), its image under x -> -x on the lattice of spacing
    dx (sites at (k + 1/2) dx, symmetric about x = 0), found by lattice index: an array of
    partner indices (-1 where there is none)."""
    key = np.floor(pos / dx).astype(np.int64)
    where = {tuple(k): i for i, k in enumerate(key) if fluid[i]}
    out = np.full(len(pos), -1, np.int64)
    for i in np.where(fluid)[0]:
        k = key[i]
        out[i] = where.get((-k[0] - 1, k[1], k[2]), -1)
    return out


def cli_first_steps(a):
    """Both codes from the same particles for a few hundred steps, compared every `every`,
    beside a second pfsph run with dt x (1 - 1e-6) (how far round-off alone moves a run):
    positions, kinetic energy and the droplet's mirror asymmetry (rms of x_i + x_mirror(i))."""
    T = _context(a.out, a.ranks, a.pfsph)
    case = os.path.join(T.CASES, CASE)
    params = case_parameters(case)
    p = dict(params, s_sf=a.s_sf, gamma=a.gamma, case=case, sets=[f"material.substrate.s_sf={a.s_sf!r}"],
             table_points=a.table_points)
    state = None
    if a.jitter > 0:
        case = symmetry_broken_start(T, case, os.path.join(T.RUNS, "first-steps", "start"), p, amplitude=a.jitter)
        state = os.path.join(T.RUNS, "first-steps", "start", "state.data")

    def sets(dt):
        return [f"material.substrate.s_sf={a.s_sf!r}", f"fluid.gamma={a.gamma!r}", "physics.wall_treatment=false",
                f"time.dt={dt!r}", "domain.escape=remove", f"time.end={a.steps * dt * (1 + 1e-9)!r}",
                f"output.snapshot_every={a.every * dt * (1 - 1e-6)!r}"] + ([] if a.damped else ["run.damping.until=0.0"])
    pf_dir, _, _ = T.pf.run("first-steps", "pfsph", case, sets(DT))
    pf2_dir, _, _ = T.pf.run("first-steps", "pfsph-dt-perturbed", case, sets(DT * (1 - 1e-6)))
    rd = os.path.join(T.RUNS, "first-steps", "lammps")
    run_lammps(T, lammps_binary(T), rd, p, a.ranks, a.steps, True, dump_every=a.every, damped=a.damped, state=state)

    def by_step(d):
        out = {}
        for _, snap in T.snapshots(d):
            s = T.read_vtu(snap)
            o = np.argsort(s["id"])
            out[int(s["STEP"][0])] = (s["Points"][o], s["velocity"][o].astype(float), s["type"][o] == 0)
        return out
    A, B = by_step(pf_dir), by_step(pf2_dir)
    fluid = A[0][2]
    partner = mirror_partners(A[0][0], fluid, p["dx"])
    sel = partner >= 0
    m = p["rho0"] * p["dx"] ** 3

    def ke(v):
        return 0.5 * m * float((v[fluid] ** 2).sum())

    def asym(x):
        return float(np.sqrt(((x[sel, 0] + x[partner[sel], 0]) ** 2).mean()))
    print("step  max|dx| pfsph-LAMMPS, pfsph-pfsph' (m)  kinetic energy pfsph, pfsph', LAMMPS (J)  "
          "mirror asymmetry pfsph, LAMMPS (m)")
    for k in range(0, a.steps + 1, a.every):
        _, d = read_dump(os.path.join(rd, f"early.{k}.txt"))
        o = np.argsort(d["id"])
        if len(o) != len(A[k][0]) or k not in B:
            print(f"{k:5d}  particle counts or steps differ")
            continue
        pl = np.column_stack([d["x"][o], d["y"][o], d["z"][o]])
        vl = np.column_stack([d["vx"][o], d["vy"][o], d["vz"][o]])
        print(f"{k:5d}  {np.abs(pl - A[k][0]).max():.3e} {np.abs(B[k][0] - A[k][0]).max():.3e}  "
              f"{ke(A[k][1]):.4e} {ke(B[k][1]):.4e} {ke(vl):.4e}  {asym(A[k][0]):.2e} {asym(pl):.2e}")
    return 0


def cli_midrun(a):
    """Both codes from a pfsph snapshot for a few steps, on a chosen number of LAMMPS ranks."""
    T = _context(a.out, 2, a.pfsph)
    case = os.path.join(T.CASES, CASE)
    p = dict(case_parameters(case), s_sf=a.s_sf, gamma=a.gamma, case=case, sets=[])
    common = [f"material.substrate.s_sf={a.s_sf!r}", f"fluid.gamma={a.gamma!r}", "physics.wall_treatment=false",
              f"time.dt={DT!r}", "domain.escape=remove"]
    m = midrun_comparison(T, lammps_binary(T), a.snapshot, p, case, "cli", common, ranks=a.ranks, steps=a.steps)
    print(f"from t = {m['t'] * 1e3:.3f} ms, {a.steps} steps, LAMMPS on {a.ranks} rank(s): largest velocity "
          f"difference {m['vel_rel_max']:.2e} of the largest speed ({m['speed_max']:.3f} m/s); "
          f"at |z| < 100 um {m['by_z'][0]:.2e}, elsewhere {m['by_z'][1]:.2e}")
    return 0


def cli_study(a):
    """The study itself, with a chosen start (`--jitter 0`: the first version's symmetric one)."""
    T = _context(a.out, 2, a.pfsph)
    ok, fields = study_lammps_cross_check(T, jitter=a.jitter)
    print(f"lammps-cross-check (jitter {a.jitter:g} m): {'PASS' if ok else 'FAIL'} "
          + " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in fields))
    return 0 if ok else 1


def cli_table_error(a):
    """How far LAMMPS's tabulated pairwise force lies from spec §3's: the force on N points
    uniform in r^2 from (h/N)^2 to h^2, interpolated linearly in r^2 (what pair_table.cpp's
    `pair_style table linear N` does with the file's values), against the formula, for pair
    distances from dx/2 to h; relative to the largest |F| there."""
    params = case_parameters(os.path.join(ROOT, "validation", "cases", CASE))
    h, dx = params["h"], params["dx"]
    r = np.linspace(0.5 * dx, h, 2_000_001)
    exact = pairwise_force(r, h, 1.0)
    scale = float(np.max(np.abs(exact)))
    for n in a.points:
        rsq = np.linspace((h / n) ** 2, h * h, n)
        err = np.abs(np.interp(r * r, rsq, pairwise_force(np.sqrt(rsq), h, 1.0)) - exact)
        k = int(np.argmax(err))
        print(f"table of {n} points: largest error {err[k] / scale:.2e} of max |F| (at r = {r[k] / dx:.3f} dx), "
              f"rms {float(np.sqrt(np.mean(err ** 2))) / scale:.2e}")
    return 0


def cli_seeds(a):
    """Paired runs from several symmetry-broken starts: for each seed, pfsph and LAMMPS from
    the same jittered start (the study's pfsph ensemble varies dt from one start instead).
    Prints each pair's angles and difference, and the mean and spread of both codes' angles
    and of the paired differences. Why: at s_sf = 1e-6 N the study's LAMMPS run lay 0.9 deg
    above the highest of pfsph's four, and four dt-perturbed runs from one start cannot say
    whether that is chance."""
    T = _context(a.out, a.ranks, a.pfsph)
    case = os.path.join(T.CASES, CASE)
    params = case_parameters(case)
    steps = int(math.ceil(params["end"] / DT - 1e-9))
    p = dict(params, s_sf=a.s_sf, gamma=a.gamma, case=case, sets=[f"material.substrate.s_sf={a.s_sf!r}"],
             table_points=a.table_points)
    full = [f"material.substrate.s_sf={a.s_sf!r}", f"fluid.gamma={a.gamma!r}", "physics.wall_treatment=false",
            f"time.dt={DT!r}", "domain.escape=remove", f"time.end={steps * DT * (1 + 1e-12)!r}",
            f"output.snapshot_every={SNAP_STEPS * DT!r}"]
    tag = f"g{a.gamma:g}-ssf{a.s_sf:g}-j{a.jitter:g}" + ("" if a.table_points == TABLE_POINTS else f"-table{a.table_points}")
    rows = []
    for seed in a.seeds:
        base = os.path.join(T.RUNS, f"seeds-{tag}", f"seed{seed}")
        start = symmetry_broken_start(T, case, base + "-start", p, amplitude=a.jitter, seed=seed)
        pf_dir, w_pf, _ = T.pf.run(f"seeds-{tag}", f"seed{seed}-pfsph", start, full)
        lmp_dir = base + "-lammps"
        w_l = run_lammps(T, lammps_binary(T), lmp_dir, p, a.ranks, steps, False,
                         state=os.path.join(base + "-start", "state.data"))
        dumps_to_run(lmp_dir, DT)
        ser_p = angle_series(T, pf_dir, case, params["surface_y"])
        ser_l = angle_series(T, lmp_dir, case, params["surface_y"])
        t_end = min(ser_p[-1][0], ser_l[-1][0])
        th_p = window_up_to(T, ser_p, t_end, WINDOW)["theta_mean"]
        th_l = window_up_to(T, ser_l, t_end, WINDOW)["theta_mean"]
        rows.append([seed, th_p, th_l, th_l - th_p, w_pf, w_l])
        print(f"seed {seed}: pfsph {th_p:.2f} deg, LAMMPS {th_l:.2f} deg, LAMMPS - pfsph {th_l - th_p:+.2f} deg "
              f"({w_pf:.0f} s, {w_l:.0f} s)", flush=True)
    T.write_csv(os.path.join(T.OUT, f"seeds-{tag}.csv"),
                ["seed", "theta_pfsph_deg", "theta_lammps_deg", "diff_deg", "pfsph_s", "lammps_s"], rows)
    arr = np.array([r[1:4] for r in rows])
    sd = (lambda x: float(np.std(x, ddof=1)) if len(x) > 1 else float("nan"))
    print(f"seeds {' '.join(str(s) for s in a.seeds)} (gamma {a.gamma:g}, s_sf {a.s_sf:g} N, jitter {a.jitter:g} m, "
          f"table {a.table_points} points): "
          f"pfsph {arr[:, 0].mean():.2f} deg (sd {sd(arr[:, 0]):.2f}, {arr[:, 0].min():.2f}-{arr[:, 0].max():.2f}), "
          f"LAMMPS {arr[:, 1].mean():.2f} deg (sd {sd(arr[:, 1]):.2f}, {arr[:, 1].min():.2f}-{arr[:, 1].max():.2f}), "
          f"paired LAMMPS - pfsph {arr[:, 2].mean():+.2f} deg (sd {sd(arr[:, 2]):.2f}); "
          f"table {os.path.join(T.OUT, f'seeds-{tag}.csv')}")
    return 0


def main(argv=None):
    """`python3 validation/lammps_cross_check.py to-vtu RUNDIR --dt DT`: a LAMMPS run's custom
    dumps as pfsph snapshots, for ParaView and `pfsph analyze ... RUNDIR/snapshots.pvd`.
    `... angle [--density-kernel K] [--force-kernel K] [--gamma G] [--s-sf S]`: LAMMPS alone on
    the study's droplet; `... first-steps [--damped] [--jitter M] [--steps N] [--every K]`: both codes
    compared step by step; `... midrun SNAPSHOT [--ranks N]`: both codes from a pfsph snapshot
    for 5 steps; `... study [--jitter M]`: the study with a chosen start (the runs of
    docs/validation.md's last section); `... seeds S1 S2 ... [--s-sf S] [--gamma G]`: both
    codes from the same start for each seed (`--table-points N`: LAMMPS's force table);
    `... table-error [N ...]`: the tabulated force's interpolation error."""
    import argparse
    ap = argparse.ArgumentParser(description=main.__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    tv = sub.add_parser("to-vtu", help="convert RUNDIR/<prefix>.<step>.txt LAMMPS custom dumps")
    tv.add_argument("rundir")
    tv.add_argument("--dt", type=float, required=True, help="the run's time step, s (time = step * dt)")
    tv.add_argument("--prefix", default="snap", help="dump file prefix (default snap: snap.<step>.txt)")
    tv.add_argument("--fluid-types", default="1", help="comma-separated LAMMPS atom types that are fluid (default 1)")
    an = sub.add_parser("angle", help="LAMMPS alone on the study's droplet with chosen kernels (about 10 min)")
    an.add_argument("--s-sf", type=float, default=1.0e-6, help="solid-fluid strength, N (default 1e-6)")
    an.add_argument("--gamma", type=float, default=3.0, help="Tait exponent (default 3)")
    an.add_argument("--density-kernel", choices=["wendland", "quadric", "lucy"], default="wendland")
    an.add_argument("--force-kernel", choices=["wendland", "lucy"], default="wendland")
    an.add_argument("--table-points", type=int, default=TABLE_POINTS,
                    help=f"points of the pairwise-force table (default {TABLE_POINTS})")
    an.add_argument("--jitter", type=float, default=JITTER_M,
                    help=f"fluid moved by up to this many m per axis at the start (default {JITTER_M!r}, as the "
                         "study; 0: the symmetric lattice)")
    fs = sub.add_parser("first-steps", help="both codes for a few hundred steps, compared step by step")
    fs.add_argument("--steps", type=int, default=300)
    fs.add_argument("--every", type=int, default=50)
    fs.add_argument("--damped", action="store_true", help="with the case's start-up damping")
    fs.add_argument("--jitter", type=float, default=0.0,
                    help="start from the lattice with the fluid moved by up to this many m per axis (the study "
                         f"uses {JITTER_M!r}); default 0: the case's own, symmetric lattice")
    fs.add_argument("--s-sf", type=float, default=0.0)
    fs.add_argument("--gamma", type=float, default=3.0)
    mr = sub.add_parser("midrun", help="both codes from a pfsph snapshot for a few steps (the viscous-term check)")
    mr.add_argument("snapshot", help="a pfsph snapshot (.vtu) of the study's case")
    mr.add_argument("--ranks", type=int, default=1, help="LAMMPS MPI ranks (default 1, as the study)")
    mr.add_argument("--steps", type=int, default=EARLY_STEPS)
    mr.add_argument("--s-sf", type=float, default=0.0)
    mr.add_argument("--gamma", type=float, default=3.0)
    sd = sub.add_parser("seeds", help="pfsph and LAMMPS from the same start for several jitter seeds "
                                      "(about 11 min a seed)")
    sd.add_argument("seeds", type=int, nargs="+", help="the starts' random seeds (the study uses "
                                                       f"{JITTER_SEED})")
    sd.add_argument("--s-sf", type=float, default=1.0e-6, help="solid-fluid strength, N (default 1e-6)")
    sd.add_argument("--gamma", type=float, default=3.0, help="Tait exponent (default 3)")
    sd.add_argument("--jitter", type=float, default=JITTER_M, help=f"the starts' random offset, m (default {JITTER_M!r})")
    sd.add_argument("--table-points", type=int, default=TABLE_POINTS,
                    help=f"points of LAMMPS's pairwise-force table (default {TABLE_POINTS})")
    te = sub.add_parser("table-error", help="the tabulated pairwise force's interpolation error (seconds)")
    te.add_argument("points", type=int, nargs="*", default=[TABLE_POINTS, 10 * TABLE_POINTS])
    st = sub.add_parser("study", help="the study lammps-cross-check with a chosen start (about 50 min)")
    st.add_argument("--jitter", type=float, default=JITTER_M,
                    help=f"the start's random offset, m (default {JITTER_M!r}; 0: the symmetric lattice)")
    for q in (an, fs, mr, st, sd):
        q.add_argument("--pfsph", default=None, help="pfsph binary (default build/pfsph; a copy keeps a long "
                                                     "run safe from a rebuild)")
    for q in (mr, st):
        q.add_argument("--out", default=os.path.join(HERE, "out", "lammps-tools"), help="where the runs go")
    for q in (an, fs, sd):
        q.add_argument("--out", default=os.path.join(HERE, "out", "lammps-tools"), help="where the runs go")
        q.add_argument("--ranks", type=int, default=2, help="MPI ranks / pfsph threads (default 2)")
    a = ap.parse_args(argv)
    if a.cmd == "angle":
        return cli_angle(a)
    if a.cmd == "first-steps":
        return cli_first_steps(a)
    if a.cmd == "midrun":
        return cli_midrun(a)
    if a.cmd == "study":
        return cli_study(a)
    if a.cmd == "table-error":
        return cli_table_error(a)
    if a.cmd == "seeds":
        if a.jitter <= 0:
            ap.error("seeds: --jitter must be > 0 (the seed sets the start's random offsets)")
        return cli_seeds(a)
    try:
        types = tuple(int(t) for t in a.fluid_types.split(","))
    except ValueError:
        ap.error(f"--fluid-types: expected comma-separated integers, got '{a.fluid_types}'")
    if not os.path.isdir(a.rundir):
        ap.error(f"{a.rundir}: not a directory")
    try:
        n = dumps_to_run(a.rundir, a.dt, a.prefix, types)
    except (OSError, ValueError) as e:
        sys.exit(f"lammps_cross_check to-vtu: {e}")
    if n == 0:
        sys.exit(f"lammps_cross_check to-vtu: no {a.prefix}.<step>.txt files in {a.rundir}")
    print(f"wrote {n} snapshots and {os.path.join(a.rundir, 'snapshots.pvd')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

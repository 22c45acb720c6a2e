#!/usr/bin/env python3
"""pfsph physics validation against the dissertation's studies, Chapters 4-6 (see docs/validation.md).

    python3 validation/validate.py --pfsph build/pfsph [--study NAME] [--list] [--threads N]

Each study runs its cases under validation/out/runs/<study>/<case>/ (always afresh, the
folder is wiped first, unless --reuse is given and the recorded case file, overrides and
pfsph binary are identical), measures with `pfsph analyze`, compares with the published
figure, writes validation/out/<study>.csv (+ .png) and prints exactly one line

    validate: <study> PASS|FAIL key=value ...

on stdout (progress goes to stderr). The exit status is 1 if any study FAILs.
"""
import os
import sys


def _ensure_numpy():
    """Re-run under the Debian python3 when the first python3 on PATH (e.g. a pyenv shim)
    lacks numpy/matplotlib: only Debian packages are installed on this machine."""
    try:
        import numpy  # noqa: F401
        import matplotlib  # noqa: F401
    except ImportError:
        alt = "/usr/bin/python3"
        if os.environ.get("PFSPH_VALIDATE_REEXEC") != "1" and os.path.exists(alt):
            os.environ["PFSPH_VALIDATE_REEXEC"] = "1"
            os.execv(alt, [alt, os.path.abspath(__file__)] + sys.argv[1:])
        raise


_ensure_numpy()

import argparse  # noqa: E402
import concurrent.futures  # noqa: E402
import csv  # noqa: E402
import datetime  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import xml.etree.ElementTree as ET  # noqa: E402

import numpy as np  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CASES = os.path.join(HERE, "cases")
OUT = os.path.join(HERE, "out")
RUNS = os.path.join(OUT, "runs")

# Chapter 4 parameters (spec §5); they are in the case files, repeated here for the analysis.
DX = 5.0e-5
H = 1.71e-4


def log(study, msg):
    sys.stderr.write(f"[{study}] {msg}\n")  # (one write: prefetch()'s threads log too)
    sys.stderr.flush()


def fmt(v, nd=4):
    if isinstance(v, float):
        return f"{v:.{nd}g}"
    return str(v)


# ----------------------------------------------------------------------------- pfsph driver


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class RunError(RuntimeError):
    pass


class Pfsph:
    def __init__(self, exe, threads, reuse, extra_sets=(), ranks=1, jobs=1):
        self.extra_sets = list(extra_sets)  # --set overrides given to validate.py: every run gets them
        # Runs of a study that prefetch() starts together, threads // jobs threads each (the
        # results do not depend on the thread count: docs/architecture.md, "Determinism").
        self.jobs = max(1, jobs)
        self._prefetched = {}  # run dir -> wall seconds of a run prefetch() made, not yet taken
        self.ranks = ranks  # > 1: every run on that many MPI ranks (mpirun), `threads` each
        self.exe = os.path.abspath(exe)
        if not os.path.isfile(self.exe) or not os.access(self.exe, os.X_OK):
            raise SystemExit(f"validate: pfsph binary not found or not executable: {exe}")
        self.threads = threads
        self.reuse = reuse
        self.exe_hash = sha256_file(self.exe)
        self._made = {}  # run dir -> key of the runs made by this invocation

    def prefetch(self, study, runs):
        """Makes the runs [(name, case, sets), ...] (those of a study that do not depend on each
        other) `jobs` at a time, in the list's order (longest expected first), with
        threads // jobs threads each; the study's run() calls then take them (and their wall
        times) without running again. Those left over from whole rounds of `jobs` run later,
        one at a time with all the threads, when the study asks for them. With jobs = 1 (or
        MPI ranks) it does nothing: run() makes each in turn. When a run fails, those not
        started yet are not started, and its RunError is raised once the running ones have
        ended."""
        jobs = min(self.jobs, self.threads)  # (no more processes than the threads asked for)
        if self.ranks > 1:
            return
        # The runs left over from whole rounds of `jobs` (the last in the list: the shortest
        # expected) are not prefetched: the study's run() makes them afterwards with all the
        # threads, instead of one thread each beside nothing (5 equal runs two at a time took
        # longer than one at a time: 3 rounds of a 1-thread run against 5 2-thread runs).
        runs = runs[:len(runs) - len(runs) % jobs]
        if jobs < 2 or not runs:
            return
        threads = max(1, self.threads // jobs)
        log(study, f"{len(runs)} runs, {jobs} at a time with {threads} thread{'s' if threads > 1 else ''} each")
        pool = concurrent.futures.ThreadPoolExecutor(max_workers=jobs)
        futures = [pool.submit(self.run, study, name, case, sets, threads) for name, case, sets in runs]
        try:
            # (a run that fails fails the study: the runs not started yet are not started)
            done, _ = concurrent.futures.wait(futures, return_when=concurrent.futures.FIRST_EXCEPTION)
            if any(f.exception() is not None for f in done):
                for f in futures:
                    f.cancel()
            concurrent.futures.wait(futures)
            errors = [f.exception() if not f.cancelled() else None for f in futures]
        except BaseException:
            # (Ctrl-C: the runs not started yet are not started; those running got the signal too)
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        for (name, case, sets), f in zip(runs, futures):
            if not f.cancelled() and f.exception() is None:
                out, wall, reused = f.result()
                if not reused:
                    self._prefetched[out] = wall
        for e in errors:
            if e is not None:
                raise e

    def run(self, study, name, case, sets, threads=None):
        """Runs CASE with --set SETS into out/runs/<study>/<name>. Returns (dir, wall_s, reused).
        `threads`: for this run instead of the invocation's (prefetch)."""
        out = os.path.join(RUNS, study, name)
        sets = list(sets) + self.extra_sets
        key = {"case": os.path.relpath(case, ROOT), "case_sha256": sha256_file(case),
               "sets": list(sets), "pfsph_sha256": self.exe_hash}
        if self.ranks > 1:
            key["ranks"] = self.ranks
        stamp = os.path.join(out, "validate-run.json")
        memo = json.dumps(key, sort_keys=True)
        if self._made.get(out) == memo and out in self._prefetched:  # made by prefetch() for this call
            return out, self._prefetched.pop(out), False
        if self._made.get(out) == memo:  # made earlier in this invocation (studies share runs)
            log(study, f"{name}: already run in this invocation, reusing {os.path.relpath(out, ROOT)}")
            return out, 0.0, True
        if self.reuse and os.path.exists(stamp):
            try:
                old = json.load(open(stamp))
                rj = json.load(open(os.path.join(out, "run.json")))
                if old.get("key") == key and rj.get("status") == "finished":
                    log(study, f"{name}: reusing {os.path.relpath(out, ROOT)} (same case, overrides, binary)")
                    return out, old.get("wall_s", 0.0), True
            except (OSError, ValueError):
                pass
        if os.path.exists(out):
            shutil.rmtree(out)  # nothing stale survives: no old snapshots, no old run.json
        os.makedirs(os.path.dirname(out), exist_ok=True)
        cmd = [self.exe, "run", case, "--out", out, "--threads", str(threads or self.threads), "--quiet", "--force"]
        if self.ranks > 1:
            cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "--bind-to", "none",
                   "-np", str(self.ranks)] + cmd
        for s in sets:
            cmd += ["--set", s]
        log(study, f"{name}: running {' '.join(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c for c in cmd)}")
        t0 = time.time()
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        wall = time.time() - t0
        if p.returncode != 0:
            tail = " | ".join(p.stdout.strip().splitlines()[-3:])
            raise RunError(f"{name}: pfsph run exited {p.returncode} after {wall:.0f} s: {tail}")
        with open(stamp, "w") as f:
            json.dump({"key": key, "wall_s": wall,
                       "date": datetime.datetime.now().isoformat(timespec="seconds")}, f, indent=2)
        log(study, f"{name}: finished in {wall:.0f} s")
        self._made[out] = memo
        return out, wall, False

    def _analyze(self, what, snap, extra):
        with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tf:
            path = tf.name
        try:
            cmd = [self.exe, "analyze", what, snap, "--json", path] + extra
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            if p.returncode != 0:
                raise RunError(f"pfsph analyze {what} {snap}: exit {p.returncode}: {p.stdout.strip()}")
            return json.load(open(path))
        finally:
            os.unlink(path)

    def analyze_cmd(self, args):
        """`pfsph analyze ARGS... --json TMP`: the JSON result."""
        with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tf:
            path = tf.name
        try:
            cmd = [self.exe, "analyze"] + list(args) + ["--json", path]
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            if p.returncode != 0:
                raise RunError(f"pfsph analyze {' '.join(args)}: exit {p.returncode}: {p.stdout.strip()}")
            return json.load(open(path))
        finally:
            os.unlink(path)

    def export(self, case, out, sets):
        cmd = [self.exe, "export", case, "--out", out]
        for s in list(sets) + self.extra_sets:  # (the --set of a sensitivity run, as run() takes it)
            cmd += ["--set", s]
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if p.returncode != 0:
            raise RunError(f"pfsph export {os.path.basename(case)}: exit {p.returncode}: {p.stdout.strip()}")

    def contact_angle(self, snap, surface_y=None):
        return self._analyze("contact-angle", snap, [] if surface_y is None else ["--surface-y", repr(surface_y)])

    def droplet_pressure(self, snap, core_fraction=None, core_radius=None):
        extra = []
        if core_fraction is not None:
            extra += ["--core-fraction", repr(core_fraction)]
        if core_radius is not None:
            extra += ["--core-radius", repr(core_radius)]
        return self._analyze("droplet-pressure", snap, extra)


def snapshots(rundir):
    """[(time, path)] from <run>/snapshots.pvd, in time order."""
    tree = ET.parse(os.path.join(rundir, "snapshots.pvd"))
    out = []
    for ds in tree.iter("DataSet"):
        out.append((float(ds.get("timestep")), os.path.join(rundir, ds.get("file"))))
    return sorted(out)


_VTK_TYPES = {"Float64": "<f8", "Float32": "<f4", "UInt8": "u1", "UInt16": "<u2",
              "UInt64": "<u8", "Int64": "<i8", "Int32": "<i4", "UInt32": "<u4"}


def read_vtu(path):
    """The arrays of a pfsph snapshot (appended raw data, UInt64 headers)."""
    data = open(path, "rb").read()
    i = data.index(b"<AppendedData")
    j = data.index(b"_", i) + 1
    head = data[:i].decode()
    out = {}
    for m in re.finditer(r"<DataArray ([^>]*)/>", head):
        a = dict(re.findall(r'(\w+)="([^"]*)"', m.group(1)))
        off = j + int(a["offset"])
        n = int(np.frombuffer(data[off:off + 8], "<u8")[0])
        if a["type"] == "String":  # (a label, PFSPH_VERSION ...: its values, each NUL-ended)
            out[a["Name"]] = [v.decode("utf-8", "replace") for v in data[off + 8:off + 8 + n].split(b"\0")[:-1]]
            continue
        arr = np.frombuffer(data[off + 8:off + 8 + n], _VTK_TYPES[a["type"]])
        c = int(a.get("NumberOfComponents", 1))
        out[a["Name"]] = arr.reshape(-1, c) if c > 1 else arr
    return out


def write_png(fig, study):
    """Writes a study's figure to OUT/<study>.png and closes it (save_plot: with labels)."""
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, f"{study}.png"), dpi=120)
    plt.close(fig)


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([fmt(v, 6) if isinstance(v, float) else v for v in r])


def save_plot(fig, ax, study, xlabel, ylabel, title):
    """Labels, legend and grid on ax; writes validation/out/<study>.png and closes fig."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    write_png(fig, study)


def lattice_extent(half):
    """Half-width rounded up to a whole number of dx (keeps the lattice symmetric about 0)."""
    return math.ceil(half / DX - 1e-9) * DX


# ------------------------------------------------------------------------ study: young-laplace

YL_RADII = [round(5.0e-4 + 5.0e-5 * k, 10) for k in range(11)]  # R0 = 0.50, 0.55, ..., 1.00 mm
YL_AVG_FROM = 1.7e-3  # s: average P_T over the snapshots from here to the end (case: damped to 1.5 ms, end 2.3 ms)
YL_CORE_FRACTION = 0.5  # r_v = 0.5 R_eq (spec §3: R_eq - h sits in the sub-surface dip)
SIGMA_PUBLISHED = 73.14e-3


def study_young_laplace(pf):
    study = "young-laplace"
    case = os.path.join(CASES, "young-laplace.toml")
    rows, wall = [], 0.0

    def droplet(R0):  # (run name, --set list)
        L = lattice_extent(R0 + 2.5e-4)
        return f"R{R0 * 1e6:.0f}um", [f"body.droplet.radius={R0:.6g}", f"domain.lo=[{-L:.6g},{-L:.6g},{-L:.6g}]",
                                      f"domain.hi=[{L:.6g},{L:.6g},{L:.6g}]"]
    pf.prefetch(study, [(n, case, sets) for n, sets in map(droplet, reversed(YL_RADII))])  # (largest first)
    for R0 in YL_RADII:
        name, sets = droplet(R0)
        rd, w, _ = pf.run(study, name, case, sets)
        wall += w
        snaps = [(t, s) for t, s in snapshots(rd) if t >= YL_AVG_FROM - 1e-9]
        if len(snaps) < 3:
            raise RunError(f"{name}: only {len(snaps)} snapshots after t = {YL_AVG_FROM} s")
        main = [pf.droplet_pressure(s, core_fraction=YL_CORE_FRACTION) for _, s in snaps]
        Req = float(np.mean([d["R_eq"] for d in main]))
        alt = [pf.droplet_pressure(s, core_radius=Req - 2 * H) for _, s in snaps]  # sensitivity only
        P = np.array([d["P_virial"] for d in main])
        rows.append({
            "R0": R0, "R_eq": Req, "R_volume": float(np.mean([d["R_volume"] for d in main])),
            "r_v": float(np.mean([d["r_v"] for d in main])), "n_core": int(np.mean([d["n_core"] for d in main])),
            "P_T": float(P.mean()), "P_T_std": float(P.std(ddof=1)), "n_snapshots": len(P),
            "t_from": snaps[0][0], "t_to": snaps[-1][0],
            "P_T_rv_Req_minus_2h": float(np.mean([d["P_virial"] for d in alt])),
            "P_eos_core": float(np.mean([d["P_eos_mean"] for d in main])),
            "rho_core": float(np.mean([d["rho_mean_core"] for d in main])),
            "n_fluid": main[0]["n_fluid"], "wall_s": w,
        })
        log(study, f"{name}: R_eq = {Req * 1e3:.4f} mm, P_T = {P.mean():.1f} +- {P.std(ddof=1):.1f} Pa "
                   f"({len(P)} snapshots {snaps[0][0] * 1e3:.2f}..{snaps[-1][0] * 1e3:.2f} ms)")
    x = np.array([1.0 / r["R_eq"] for r in rows])
    y = np.array([r["P_T"] for r in rows])
    A = np.vstack([x, np.ones_like(x)]).T
    (slope, icpt), *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - (slope * x + icpt)
    se_slope = math.sqrt(resid @ resid / (len(x) - 2) / np.sum((x - x.mean()) ** 2))
    sigma = slope / 2
    # Sensitivity figures (not the criterion): zero-intercept fit, r_v = R_eq - 2h, R_volume.
    sigma0 = float(x @ y / (x @ x)) / 2
    y2 = np.array([r["P_T_rv_Req_minus_2h"] for r in rows])
    sigma_2h = float(np.polyfit(x, y2, 1)[0]) / 2
    xv = np.array([1.0 / r["R_volume"] for r in rows])
    sigma_vol = float(np.polyfit(xv, y, 1)[0]) / 2
    for r in rows:
        r["sigma_single_mN_per_m"] = r["R_eq"] * r["P_T"] / 2 * 1e3
    header = ["R0", "R_eq", "P_T", "P_T_std", "n_snapshots", "t_from", "t_to", "R_volume", "r_v", "n_core",
              "P_T_rv_Req_minus_2h", "P_eos_core", "rho_core", "sigma_single_mN_per_m", "n_fluid", "wall_s"]
    write_csv(os.path.join(OUT, f"{study}.csv"), header, [[r[k] for k in header] for r in rows])

    fig, ax = plt.subplots(figsize=(6, 4.2))
    xs = np.linspace(0, x.max() * 1.05, 50)
    ax.errorbar(x, y, yerr=[r["P_T_std"] for r in rows], fmt="o", label="pfsph: P_T (r_v = 0.5 R_eq)")
    ax.plot(xs, slope * xs + icpt, "-", label=f"fit: sigma = {sigma * 1e3:.1f} mN/m, P0 = {icpt:.0f} Pa")
    ax.plot(xs, 2 * SIGMA_PUBLISHED * xs, "--", label="2 sigma / R, sigma = 73.14 mN/m (published)")
    ax.plot(x, y2, "s", mfc="none", label="P_T with r_v = R_eq - 2h (sensitivity)")
    save_plot(fig, ax, study, "1 / R_eq (1/m)", "P_T (Pa)", "Young-Laplace (Ch. 4.3.1)")

    err = (sigma - SIGMA_PUBLISHED) / SIGMA_PUBLISHED
    ok = abs(err) <= 0.10
    return ok, [("sigma_mN_per_m", sigma * 1e3), ("published", 73.14), ("error_pct", err * 100),
                ("slope_se_mN_per_m", se_slope / 2 * 1e3), ("intercept_Pa", icpt),
                ("sigma_zero_intercept", sigma0 * 1e3), ("sigma_rv_Req-2h", sigma_2h * 1e3),
                ("sigma_R_volume", sigma_vol * 1e3), ("radius", "R_gyration"), ("r_v", "0.5*R_eq"),
                ("droplets", len(rows)), ("run_s", wall)]


# -------------------------------------------------------------- study: surface-tension-scaling

# The Chapter 5-6 cases use Chapter 4's s_ff scaled with dx (spec §3: s_ff ~ sigma / (n^2 h^5),
# i.e. ~ sigma dx at fixed h/dx) together with the softer Chapter 5-6 EOS (gamma = 7,
# c = 2.5 or 2.0 m/s instead of 3 and 4.5), which compresses the liquid less. The dissertation
# calibrated s_ff by Young-Laplace at each resolution (Ch. 4.3.1, 4.8) but prints none for
# Chapters 5-6; this study measures the surface tension each shipped set gives.
ST_SETS = [  # (dx m, c m/s, s_ff N, the cases that use it)
    (2.0e-4, 2.5, 1.4e-5, "fracture-injection(-rough), drop-imbibition, cases/ch5-*"),
    (4.0e-4, 2.0, 2.8e-5, "fracture-permeable-walls"),
    (1.0e-3, 2.0, 7.0e-5, "sandstone-block-flow-1mm"),
    (2.0e-3, 2.0, 1.4e-4, "water-column-infiltration, sandstone-block-flow"),
]
ST_RADII_DX = [10, 12, 14, 16, 18, 20]  # R0 / dx, whole numbers (a half-integer radius gives a lattice sphere whose
# P_T falls off the line: 12.5 dx sat 10-20 % low at two spacings); Chapter 4: 10-20 dx
ST_H_OVER_DX = 3.42
ST_TOL = 0.10


def free_droplets(pf, study, case, dx, base, radii_dx, prefix=""):
    """Free droplets of R0 = k dx (k in radii_dx) at spacing dx, the case's parameters changed by
    the --set list `base`: Chapter 4's protocol (damped to 1.5 ms, free to 2.3 ms, P_T averaged
    from 1.7 ms) with the times scaled by the capillary time sqrt(rho R^3 / sigma) at fixed R/dx.
    Returns ([per droplet: R0, R_eq, P_T, P_T_std, n, rho, n_fluid, wall_s], wall seconds)."""
    tau = (dx / DX) ** 1.5
    until, end, avg_from = 1.5e-3 * tau, 2.3e-3 * tau, YL_AVG_FROM * tau
    base = list(base) + [f"time.end={end:.6g}", f"output.snapshot_every={4.0e-5 * tau:.6g}",
                         f"run.damping.until={until:.6g}", f"run.damping.rate={1.0e4 / tau:.6g}"]
    out, wall = [], 0.0

    def droplet(k):  # (run name, --set list)
        R0 = k * dx
        L = math.ceil(k + 5.0 - 1e-9) * dx  # Chapter 4's R + 0.25 mm = R + 5 dx, whole dx
        return f"{prefix}dx{dx:.1e}-R{k:g}dx", base + [f"body.droplet.radius={R0:.6g}",
                                                       f"domain.lo=[{-L:.6g},{-L:.6g},{-L:.6g}]",
                                                       f"domain.hi=[{L:.6g},{L:.6g},{L:.6g}]"]
    pf.prefetch(study, [(n, case, sets) for n, sets in map(droplet, sorted(radii_dx, reverse=True))])
    for k in radii_dx:
        R0 = k * dx
        name, sets = droplet(k)
        rd, w, _ = pf.run(study, name, case, sets)
        wall += w
        snaps = [s for t, s in snapshots(rd) if t >= avg_from - 1e-12]
        if len(snaps) < 3:
            raise RunError(f"{name}: only {len(snaps)} snapshots after t = {avg_from:.4g} s")
        d = [pf.droplet_pressure(s, core_fraction=YL_CORE_FRACTION) for s in snaps]
        P = np.array([e["P_virial"] for e in d])
        out.append({"R0": R0, "R_eq": float(np.mean([e["R_eq"] for e in d])), "P_T": float(P.mean()),
                    "P_T_std": float(P.std(ddof=1)), "n": len(P),
                    "rho": float(np.mean([e["rho_mean_core"] for e in d])), "n_fluid": d[0]["n_fluid"],
                    "wall_s": w})
        log(study, f"{name}: R_eq = {out[-1]['R_eq'] * 1e3:.4f} mm, P_T = {P.mean():.2f} +- "
                   f"{P.std(ddof=1):.2f} Pa, core density {out[-1]['rho']:.1f} kg/m^3")
    return out, wall


def sigma_through_origin(x, y):
    """sigma and its standard error from P_T = 2 sigma / R_eq through the origin (x = 1/R_eq).
    A free droplet has nothing outside it, so P_T -> 0 as R -> infinity; with 1/R_eq spanning
    only a factor of 2, a free intercept soaks up the lattice scatter of single droplets
    (several % of P_T) and the slope's error grows to 10-30 %."""
    x, y = np.asarray(x), np.asarray(y)
    slope = float(x @ y / (x @ x))
    r = y - slope * x
    return slope / 2, math.sqrt(r @ r / (len(x) - 1) / (x @ x)) / 2


def study_surface_tension_scaling(pf):
    study = "surface-tension-scaling"
    case = os.path.join(CASES, "young-laplace-ch56.toml")
    rows, fits, wall = [], [], 0.0
    for dx, c, s_ff, used_by in ST_SETS:
        base = [f"particles.dx={dx!r}", f"particles.h={ST_H_OVER_DX * dx:.6g}", f"fluid.c={c!r}",
                f"fluid.s_ff={s_ff!r}"]
        drops, w = free_droplets(pf, study, case, dx, base, ST_RADII_DX)
        wall += w
        rows += [[dx, c, s_ff, d["R0"], d["R_eq"], d["P_T"], d["P_T_std"], d["n"], d["rho"],
                  d["R_eq"] * d["P_T"] / 2 * 1e3, d["n_fluid"], d["wall_s"]] for d in drops]
        x = np.array([1.0 / d["R_eq"] for d in drops])
        y = np.array([d["P_T"] for d in drops])
        # The criterion: P_T = 2 sigma / R_eq through the origin (sigma_through_origin);
        # Chapter 4's slope-and-intercept fit (the thesis's) is reported beside it.
        sigma0, se_sigma0 = sigma_through_origin(x, y)
        slope, icpt = np.polyfit(x, y, 1)
        resid = y - (slope * x + icpt)
        se = math.sqrt(resid @ resid / (len(x) - 2) / np.sum((x - x.mean()) ** 2))
        fits.append({"dx": dx, "c": c, "s_ff": s_ff, "sigma": sigma0, "se": se_sigma0,
                     "sigma_fit": slope / 2, "se_fit": se / 2, "icpt": icpt, "x": x, "y": y,
                     "rho": float(np.mean([d["rho"] for d in drops])), "used_by": used_by})
        log(study, f"dx = {dx:g} m, c = {c:g} m/s, s_ff = {s_ff:g} N: sigma = {sigma0 * 1e3:.2f} "
                   f"+- {se_sigma0 * 1e3:.2f} mN/m through the origin; slope and intercept: "
                   f"{slope / 2 * 1e3:.2f} +- {se / 2 * 1e3:.2f} mN/m, {icpt:.2f} Pa; used by {used_by}")
    write_csv(os.path.join(OUT, f"{study}.csv"),
              ["dx_m", "c_m_per_s", "s_ff_N", "R0_m", "R_eq_m", "P_T_Pa", "P_T_std_Pa", "n_snapshots",
               "rho_core_kg_per_m3", "sigma_single_mN_per_m", "n_fluid", "wall_s"], rows)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for k, f in enumerate(fits):
        # P_T dx against dx / R_eq puts every set on one scale: the slope is still 2 sigma.
        ax.plot(f["x"] * f["dx"], f["y"] * f["dx"] * 1e3, "o",
                color=f"C{k}", label=f"dx = {f['dx']:g} m: sigma = {f['sigma'] * 1e3:.1f} mN/m")
        xs = np.linspace(0, f["x"].max() * 1.05, 20)
        ax.plot(xs * f["dx"], f["sigma"] * 2 * xs * f["dx"] * 1e3, "-", color=f"C{k}", lw=0.8)
    xs = np.linspace(0, 0.11, 20)
    ax.plot(xs, 2 * SIGMA_PUBLISHED * xs * 1e3, "k--", label="2 sigma / R, sigma = 73.14 mN/m")
    save_plot(fig, ax, study, "dx / R_eq", "P_T dx (mPa m)", "Young-Laplace at the Chapter 5-6 spacings")
    ok = all(abs(f["sigma"] - SIGMA_PUBLISHED) <= ST_TOL * SIGMA_PUBLISHED for f in fits)
    fields = []
    for f in fits:
        tag = f"dx{f['dx']:.0e}"
        fields += [(f"sigma_{tag}_mN_per_m", f["sigma"] * 1e3), (f"se_{tag}", f["se"] * 1e3),
                   (f"sigma_fit_{tag}", f["sigma_fit"] * 1e3), (f"se_fit_{tag}", f["se_fit"] * 1e3),
                   (f"rho_core_{tag}", f["rho"])]
    fields += [("published", 73.14), ("tolerance_pct", ST_TOL * 100), ("fit", "through_origin"),
               ("droplets", len(rows)), ("run_s", wall)]
    return ok, fields


# ----------------------------------------------------------------------- study: contact-angles

CA_SSF = [0.0, 1.0e-6, 1.3e-6, 1.8e-6, 2.2e-6]
CA_PUBLISHED = {0.0: (122.4, 122.9, 122.7), 1.0e-6: (100.8, 101.2, 100.9), 1.3e-6: (85.2, 84.3, 84.7),
                1.8e-6: (81.3, 81.7, 81.5), 2.2e-6: (77.2, 77.7, 77.5)}
CA_WINDOW = 3.0e-3  # s: average the snapshots of the last 3 ms
CA_TOL = 5.0


class AngleSeries(list):
    """(t, angle) pairs of the snapshots that gave an angle; t_last: the run's last snapshot
    time; failed: the times of those that gave none."""
    t_last = None
    failed = ()


def angle_series(pf, rd, surface_y=None):
    out, failed, t_last = AngleSeries(), [], None
    for t, s in snapshots(rd):
        t_last = t
        try:
            a = pf.contact_angle(s, surface_y)
        except RunError:
            failed.append(t)  # e.g. a droplet not yet touching: no outline near the surface
            continue
        out.append((t, a))
    out.t_last, out.failed = t_last, tuple(failed)
    return out


def window_stats(series, window):
    if not series:
        raise ValueError("no snapshot gave a contact angle")
    t_end = series[-1][0]
    # The window is the run's last: a snapshot in it without an angle (the droplet broke up,
    # left the surface) must not move the window back to earlier, good snapshots unnoticed.
    t_last = getattr(series, "t_last", None)
    if t_last is not None:
        missing = [t for t in series.failed if t >= t_last - window - 2e-5]
        if missing:
            raise ValueError(f"{len(missing)} snapshot(s) of the last {window * 1e3:g} ms gave no contact angle "
                             f"(t = {', '.join(f'{t:.4g}' for t in missing[:5])} s)")
    sel = [(t, a) for t, a in series if t >= t_end - window - 2e-5]  # snapshot times lag the nominal ones by < 1 step
    tx = np.array([a["theta_x_deg"] for _, a in sel])
    tz = np.array([a["theta_z_deg"] for _, a in sel])
    tm = (tx + tz) / 2
    ts = np.array([t for t, _ in sel])
    drift = float(np.polyfit(ts, tm, 1)[0] * window) if len(sel) > 2 else float("nan")  # deg per window
    return {"theta_x": float(tx.mean()), "theta_z": float(tz.mean()), "theta_mean": float(tm.mean()),
            "theta_std": float(tm.std(ddof=1)) if len(tm) > 1 else 0.0, "drift": drift,
            "t_from": float(ts[0]), "t_to": float(ts[-1]), "n": len(sel),
            "base_radius": float(np.mean([(a["base_radius_x"] + a["base_radius_z"]) / 2 for _, a in sel])),
            "height": float(np.mean([a["height"] for _, a in sel]))}


def wall_corrections(rundir):
    """Wall corrections of a run up to its end (series.csv's cumulative count): at s_sf >= 1.8e-6
    the printed rule acts on the contact line (docs/validation.md, "Contact-angle hysteresis")."""
    with open(os.path.join(rundir, "series.csv")) as f:
        rows = list(csv.DictReader(f))
    return int(float(rows[-1]["wall_corrections"])) if rows else 0


def study_contact_angles(pf):
    study = "contact-angles"
    case = os.path.join(CASES, "contact-angle.toml")
    rows, series_all, wall = [], {}, 0.0

    def sessile(s):  # (run name, --set list)
        return f"ssf{s:.1e}", [f"material.substrate.s_sf={s!r}"]
    pf.prefetch(study, [(n, case, sets) for n, sets in map(sessile, CA_SSF)])
    for s in CA_SSF:
        name, sets = sessile(s)
        rd, w, _ = pf.run(study, name, case, sets)
        wall += w
        ser = angle_series(pf, rd)
        series_all[s] = ser
        st = window_stats(ser, CA_WINDOW)
        pub = CA_PUBLISHED[s]
        rows.append([s, st["theta_x"], st["theta_z"], st["theta_mean"], pub[2], st["theta_mean"] - pub[2],
                     pub[0], pub[1], abs(st["theta_x"] - st["theta_z"]), st["theta_std"], st["drift"],
                     st["t_from"], st["t_to"], st["n"], st["base_radius"] * 1e3, st["height"] * 1e3, w,
                     wall_corrections(rd)])
        log(study, f"{name}: theta = {st['theta_mean']:.1f} deg (x {st['theta_x']:.1f}, z {st['theta_z']:.1f}; "
                   f"{st['n']} snapshots {st['t_from'] * 1e3:.1f}..{st['t_to'] * 1e3:.1f} ms, "
                   f"drift {st['drift']:+.1f} deg/window); published {pub[2]}")
    header = ["s_sf", "theta_x_deg", "theta_z_deg", "theta_mean_deg", "published_theta_mean_deg", "error_deg",
              "published_theta_x_deg", "published_theta_z_deg", "epsilon_deg", "theta_std_deg",
              "drift_deg_per_window", "t_from_s", "t_to_s", "n_snapshots", "base_radius_mm", "height_mm", "wall_s",
              "wall_corrections"]
    write_csv(os.path.join(OUT, f"{study}.csv"), header, rows)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for s, ser in series_all.items():
        a1.plot([t * 1e3 for t, _ in ser], [a["theta_mean_deg"] for _, a in ser], "o-", ms=3, label=f"s_sf = {s:.1e}")
        a1.axhline(CA_PUBLISHED[s][2], color=a1.lines[-1].get_color(), ls=":", lw=1)
    a1.set_xlabel("t (ms)")
    a1.set_ylabel("theta_mean (deg)")
    a1.set_title("contact angle vs time (dotted: published)")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot([r[0] for r in rows], [r[3] for r in rows], "o-", label="pfsph (last 3 ms)")
    a2.plot(CA_SSF, [CA_PUBLISHED[s][2] for s in CA_SSF], "s--", label="Table 4.1")
    a2.set_xlabel("s_sf (N)")
    a2.set_ylabel("theta_0 (deg)")
    a2.set_title("static contact angle (Ch. 4.3.2)")
    a2.legend()
    a2.grid(alpha=0.3)
    write_png(fig, study)

    errs = [r[5] for r in rows]
    ok = all(abs(e) <= CA_TOL for e in errs)
    fields = []
    for r in rows:
        fields.append((f"theta_{r[0]:.1e}", r[3]))
    fields += [("max_abs_error_deg", max(abs(e) for e in errs)), ("tolerance_deg", CA_TOL),
               ("window_ms", f"{rows[0][11] * 1e3:.1f}-{rows[0][12] * 1e3:.1f}"), ("run_s", wall)]
    return ok, fields


# ------------------------------------------------------- study: contact-angle-resolution (long)

# The contact-angles droplet (R0 = 0.8 mm, landing at a fixed s_sf) at several spacings with
# h = 3.42 dx, s_sf = 0 and Table 4.1's 1.0e-6 N scaled with s_ff (at a fixed s_sf/s_ff the pair
# forces alone give the same angle). The surface tension of every set is measured by three free
# droplets and printed. Two ways of refining:
# - "thesis": c = 4.5 m/s kept and s_ff re-matched to sigma, as Chapter 4.8 refines (1.9e-6 N at
#   2.5e-5 m; here 1.62e-6 N, which gives 73 mN/m where 1.9e-6 gives 85). The pair cohesion's
#   pressure grows as s_ff / dx^2 while the EOS stiffness P0 stays, so the liquid compresses
#   more at every refinement (core density 1199, 1259, 1403 kg/m^3).
# - "similar": s_ff = 3.5e-6 N * lambda and c = 4.5 m/s / sqrt(lambda), lambda = dx / 5e-5 m:
#   every pressure scales as 1/lambda, so the compression and sigma stay those of Chapter 4,
#   and a spacing is the same model with a droplet of R0 / lambda at the same Bond number
#   (mu, not scaled, changes only how the droplet lands).
# The thesis checks its refinement only with a Cassie droplet (Ch. 4.8: "nearly the same"
# angles); PASS asks the same of the flat surface: each angle of the "thesis" series changes by
# at most 5 deg between spacings. Ends: about 9 ms after the droplet touches.
CR_SERIES = {  # series: [(dx m, s_ff N, c m/s or None for the case's 4.5, end s)]
    "thesis": [(5.0e-5, 3.5e-6, None, 0.012), (4.0e-5, 2.83e-6, None, 0.015), (2.5e-5, 1.62e-6, None, 0.016)],
    "similar": [(8.0e-5, 5.6e-6, 3.557, 0.016), (5.0e-5, 3.5e-6, None, 0.012), (4.0e-5, 2.8e-6, 5.031, 0.015)],
}
CR_SFF_CH4 = 3.5e-6  # N: Chapter 4's s_ff, at which Table 4.1's s_sf were set
CR_SSF_PUBLISHED = [0.0, 1.0e-6]  # Table 4.1's s_sf; each run scales them by s_ff / CR_SFF_CH4
CR_RADII_DX = [12, 16, 20]
CR_R0 = 8.0e-4


def contact_angle_sets(dx, s_ff, s_sf, end):
    """contact-angle.toml at spacing dx: the same 4 x 4 mm slab (5 layers, top at y = 0) and
    R0 = 0.8 mm droplet, its lowest lattice layer one empty layer above the slab. The domain's
    x-z extent is the slab's plus 4 dx or more, a whole number of dx (centred lattice)."""
    lo_y = -max(round(4.5e-4 / dx), 9) * dx  # sites at lo + (i + 1/2) dx: slab top at y = 0
    hi_y = lo_y + math.ceil((1.85e-3 - lo_y) / dx - 1e-9) * dx
    L = max(round(2.2e-3 / dx), round(2.0e-3 / dx) + 4) * dx
    return [f"particles.dx={dx!r}", f"particles.h={ST_H_OVER_DX * dx:.6g}", f"fluid.s_ff={s_ff!r}",
            f"material.substrate.s_sf={s_sf!r}", f"time.end={end!r}",
            f"domain.lo=[{-L:.6g}, {lo_y:.6g}, {-L:.6g}]", f"domain.hi=[{L:.6g}, {hi_y:.6g}, {L:.6g}]",
            f"body.slab.lo=[-2.0e-3, {-5 * dx:.6g}, -2.0e-3]", f"body.droplet.center=[0.0, {CR_R0 + dx:.6g}, 0.0]",
            # the 32 dx lattice sphere's start-up implosion reaches a compression of 3.05
            "stop.max_compression=10"]


def study_contact_angle_resolution(pf):
    study = "contact-angle-resolution"
    ca_case = os.path.join(CASES, "contact-angle.toml")
    yl_case = os.path.join(CASES, "young-laplace.toml")
    rows, wall = [], 0.0
    for series, sets in CR_SERIES.items():
        for dx, s_ff, c, end in sets:
            # Runs of the case's c keep plain names, so the two series share their 5e-5 m runs.
            tag = "" if c is None else f"c{c:.4g}-"
            c_set = [] if c is None else [f"fluid.c={c!r}"]
            base = [f"particles.dx={dx!r}", f"particles.h={ST_H_OVER_DX * dx:.6g}", f"fluid.s_ff={s_ff!r}",
                    "stop.max_compression=10"] + c_set
            drops, w = free_droplets(pf, study, yl_case, dx, base, CR_RADII_DX, prefix=tag)
            wall += w
            sigma, se = sigma_through_origin([1.0 / d["R_eq"] for d in drops], [d["P_T"] for d in drops])
            rho = float(np.mean([d["rho"] for d in drops]))
            log(study, f"{series}: dx = {dx:g} m, s_ff = {s_ff:g} N, c = {c or 4.5:g} m/s: sigma = {sigma * 1e3:.2f} "
                       f"+- {se * 1e3:.2f} mN/m, core density {rho:.0f} kg/m^3")
            for s_pub in CR_SSF_PUBLISHED:
                s_sf = s_pub * s_ff / CR_SFF_CH4
                name = f"{tag}dx{dx:.1e}-ssf{s_pub:.1e}"
                rd, w, _ = pf.run(study, name, ca_case, contact_angle_sets(dx, s_ff, s_sf, end) + c_set)
                wall += w
                st = window_stats(angle_series(pf, rd), CA_WINDOW)
                rows.append({"series": series, "dx_m": dx, "h_m": ST_H_OVER_DX * dx, "s_ff_N": s_ff,
                             "c_m_per_s": c or 4.5, "sigma_mN_per_m": sigma * 1e3, "sigma_se_mN_per_m": se * 1e3,
                             "rho_core_kg_per_m3": rho, "s_sf_table_N": s_pub, "s_sf_N": s_sf,
                             "theta_x_deg": st["theta_x"], "theta_z_deg": st["theta_z"],
                             "theta_mean_deg": st["theta_mean"], "published_theta_mean_deg": CA_PUBLISHED[s_pub][2],
                             "theta_std_deg": st["theta_std"], "drift_deg_per_window": st["drift"],
                             "t_from_s": st["t_from"], "t_to_s": st["t_to"], "n_snapshots": st["n"],
                             "base_radius_mm": st["base_radius"] * 1e3, "height_mm": st["height"] * 1e3, "wall_s": w})
                log(study, f"{series}: {name}: theta = {st['theta_mean']:.1f} deg over {st['t_from'] * 1e3:.1f}.."
                           f"{st['t_to'] * 1e3:.1f} ms (drift {st['drift']:+.1f} deg); Table 4.1 {CA_PUBLISHED[s_pub][2]}")
    header = list(rows[0])
    write_csv(os.path.join(OUT, f"{study}.csv"), header, [[r[k] for k in header] for r in rows])

    def thetas(series, s_pub):  # [(dx, theta_mean)] of one series and s_sf, by dx
        return sorted((r["dx_m"], r["theta_mean_deg"]) for r in rows
                      if r["series"] == series and r["s_sf_table_N"] == s_pub)

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for k, s_pub in enumerate(CR_SSF_PUBLISHED):
        for series, style in (("thesis", "o-"), ("similar", "s--")):
            sel = thetas(series, s_pub)
            ax.plot([d * 1e6 for d, _ in sel], [t for _, t in sel], style, color=f"C{k}",
                    label=f"{series}, s_sf = {s_pub:.1e} N x s_ff / 3.5e-6 N")
        ax.axhline(CA_PUBLISHED[s_pub][2], color=f"C{k}", ls=":", lw=1, label=f"Table 4.1 ({CA_PUBLISHED[s_pub][2]})")
    save_plot(fig, ax, study, "dx (um), h = 3.42 dx", "theta_mean, landing (deg)",
              "flat-surface contact angle against the resolution")

    def spread(series, s_pub):
        v = [t for _, t in thetas(series, s_pub)]
        return max(v) - min(v)
    # Chapter 4.8's claim for its Cassie droplet, asked of the flat surface and its refinement.
    ok = all(spread("thesis", s) <= CA_TOL for s in CR_SSF_PUBLISHED)
    fields = [(f"theta_{r['series']}_dx{r['dx_m']:.1e}_ssf{r['s_sf_table_N']:.1e}", r["theta_mean_deg"]) for r in rows]
    fields += [(f"sigma_{r['series']}_dx{r['dx_m']:.1e}_mN_per_m", r["sigma_mN_per_m"]) for r in rows
               if r["s_sf_table_N"] == CR_SSF_PUBLISHED[0]]
    fields += [(f"spread_{series}_ssf{s:.1e}_deg", spread(series, s)) for series in CR_SERIES for s in CR_SSF_PUBLISHED]
    fields += [("tolerance_deg", CA_TOL), ("run_s", wall)]
    return ok, fields


# ----------------------------------------------------------------------- study: rough-droplets

ROUGH_SURFACE_Y = 0.0  # block tops (case files: base = 0)
ROUGH_WINDOW = 3.0e-3
ROUGH_CASES = [
    # name, s_sf, l, d, droplet centre over the centre of a block, expected state, published x/z
    ("fine-hydrophobic", 0.0, 1.5e-4, 2.0e-4, 7.5e-5, "Cassie", (151.5, 150.6)),
    ("coarse-hydrophilic", 1.3e-6, 2.5e-4, 2.5e-4, 2.5e-5, "Wenzel", (96.5, 100.6)),
]
ROUGH_H = 2.0e-4
ROUGH_START = -2.1e-3  # m: where rough-droplet.toml's block pattern starts on x and z (body.surface.lo)
ROUGH_THETA_TOL = 10.0


def gap_filling(snap, H_block, centre_xz, r_base):
    """Fill ratio of the gaps between the blocks under the droplet.

    Gap sites: lattice sites (from the solid particles of the snapshot) between the gap
    floors (y = -H) and the block tops (y = 0) that are not solid, inside the droplet's
    footprint (horizontal distance < r_base from its centroid). Fill ratio of a layer band =
    fluid particles in the band and footprint / gap sites there (~1 when full at rho0; the
    liquid is ~19 % denser, a wall gap of ~dx/2 makes it smaller). Returns the ratios of the
    upper half (-H/2 <= y < 0) and the lower half (-H <= y < -H/2) of the gaps."""
    d = read_vtu(snap)
    pos, typ = d["Points"], d["type"]
    fl, so = pos[typ == 0], pos[typ != 0]
    lo = so.min(axis=0)
    idx = np.rint((so - lo) / DX - 0.0).astype(np.int64)
    solid = set(map(tuple, idx))
    xs = np.unique(idx[:, 0])
    zs = np.unique(idx[:, 2])
    ylay = [k for k in np.unique(idx[:, 1]) if -H_block < lo[1] + k * DX < 0]
    out = {}
    for band, (ya, yb) in {"upper": (-H_block / 2, 0.0), "lower": (-H_block, -H_block / 2)}.items():
        n_gap = 0
        for k in ylay:
            y = lo[1] + k * DX
            if not (ya <= y < yb):
                continue
            for i in xs:
                x = lo[0] + i * DX
                for kk in zs:
                    z = lo[2] + kk * DX
                    if (x - centre_xz[0]) ** 2 + (z - centre_xz[1]) ** 2 < r_base ** 2 and (i, k, kk) not in solid:
                        n_gap += 1
        sel = (fl[:, 1] >= ya) & (fl[:, 1] < yb) & \
              ((fl[:, 0] - centre_xz[0]) ** 2 + (fl[:, 2] - centre_xz[1]) ** 2 < r_base ** 2)
        out[band] = (int(sel.sum()), n_gap, sel.sum() / n_gap if n_gap else float("nan"))
    n_below = int((fl[:, 1] < 0).sum())
    return out, n_below, len(fl)


def fluid_in_blocks(snap, start, l, d, H):
    """Fluid particles inside the solid of a blocks surface whose tops are at y = 0 and whose
    pattern starts at x = z = start: in a block (y < 0 over a block's top) or below the gap
    floors (y < -H). The printed penetration test (phi < 0.5) cannot see a particle inside a
    block narrower than half a kernel: such a block fills less than half of any kernel."""
    dd = read_vtu(snap)
    f = dd["Points"][dd["type"] == 0]
    period = l + d

    def on_block(u):
        u = u - start
        return u - period * np.floor(u / period) < l
    inside = ((f[:, 1] < 0) & on_block(f[:, 0]) & on_block(f[:, 2])) | (f[:, 1] < -H)
    return int(inside.sum())


def state_of(fill_lower, fill_upper):
    # Cassie: no liquid in the lower half of the gaps (menisci between blocks sag by < 1 dx at
    # the Laplace pressure ~200 Pa); Wenzel: the lower halves are at least half filled.
    if fill_lower < 0.1:
        return "Cassie"
    if fill_lower >= 0.5:
        return "Wenzel"
    return "Cassie-Wenzel"


def rough_droplet_state(pf, rd):
    """A droplet run on blocks: its angle series (relative to the block tops), the window's
    statistics, and from the last snapshot the state, gap fill, particles below the tops,
    fluid count, footprint radius, the snapshot and the footprint's centre (fluid centroid)."""
    ser = angle_series(pf, rd, ROUGH_SURFACE_Y)
    st = window_stats(ser, ROUGH_WINDOW)
    last_t, last_snap = snapshots(rd)[-1]
    last_a = pf.contact_angle(last_snap, ROUGH_SURFACE_Y)
    dd = read_vtu(last_snap)
    fpos = dd["Points"][dd["type"] == 0]
    cxz = (float(fpos[:, 0].mean()), float(fpos[:, 2].mean()))
    r_base = (last_a["base_radius_x"] + last_a["base_radius_z"]) / 2
    fill, n_below, n_fl = gap_filling(last_snap, ROUGH_H, cxz, r_base)
    return ser, st, state_of(fill["lower"][2], fill["upper"][2]), fill, n_below, n_fl, r_base, last_snap, cxz


def study_rough_droplets(pf):
    study = "rough-droplets"
    case = os.path.join(CASES, "rough-droplet.toml")
    rows, series_all, sections, wall = [], {}, [], 0.0
    fields, ok = [], True
    for name, ssf, l, dgap, c, expect, pub in ROUGH_CASES:
        rd, w, _ = pf.run(study, name, case, [f"material.substrate.s_sf={ssf!r}",
                                              f"body.surface.surface.l={l!r}", f"body.surface.surface.d={dgap!r}",
                                              f"body.droplet.center=[{c!r},8.5e-4,{c!r}]"])
        wall += w
        ser, st, state, fill, n_below, n_fl, r_base, last_snap, cxz = rough_droplet_state(pf, rd)
        series_all[name] = ser
        sections.append((name, last_snap, cxz))
        pub_mean = (pub[0] + pub[1]) / 2
        err = st["theta_mean"] - pub_mean
        case_ok = state == expect and abs(err) <= ROUGH_THETA_TOL
        ok &= case_ok
        rows.append([name, ssf, l, dgap, ROUGH_H, st["theta_x"], st["theta_z"], st["theta_mean"], pub[0], pub[1],
                     err, state, expect, fill["upper"][2], fill["lower"][2], fill["lower"][0], fill["lower"][1],
                     n_below, n_fl, r_base * 1e3, st["drift"], st["t_from"], st["t_to"], st["n"], w,
                     fluid_in_blocks(last_snap, ROUGH_START, l, dgap, ROUGH_H)])
        log(study, f"{name}: {state} (lower-gap fill {fill['lower'][2]:.2f}, upper {fill['upper'][2]:.2f}; "
                   f"{n_below} of {n_fl} fluid particles below the tops), theta x {st['theta_x']:.1f} "
                   f"z {st['theta_z']:.1f} (published {pub[0]}/{pub[1]}), drift {st['drift']:+.1f} deg")
        fields += [(f"{name}_state", state), (f"{name}_theta_x", st["theta_x"]), (f"{name}_theta_z", st["theta_z"]),
                   (f"{name}_fill_lower", fill["lower"][2])]
    header = ["surface", "s_sf", "l", "d", "H", "theta_x_deg", "theta_z_deg", "theta_mean_deg",
              "published_theta_x_deg", "published_theta_z_deg", "error_mean_deg", "state", "expected_state",
              "fill_upper", "fill_lower", "fluid_lower", "gap_sites_lower", "fluid_below_tops", "n_fluid",
              "base_radius_mm", "drift_deg_per_window", "t_from_s", "t_to_s", "n_snapshots", "wall_s",
              "fluid_inside_blocks"]
    write_csv(os.path.join(OUT, f"{study}.csv"), header, rows)

    fig, axes = plt.subplots(1, 1 + len(ROUGH_CASES), figsize=(5.5 * (1 + len(ROUGH_CASES)), 4.2))
    ax = axes[0]
    for (name, *_rest), ser in zip(ROUGH_CASES, series_all.values()):
        pub = _rest[-1]
        ax.plot([t * 1e3 for t, _ in ser], [a["theta_mean_deg"] for _, a in ser], "o-", ms=3, label=name)
        ax.axhline((pub[0] + pub[1]) / 2, color=ax.lines[-1].get_color(), ls=":", lw=1)
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("theta_eff mean (deg), relative to the block tops")
    ax.set_title("theta_eff vs time (dotted: published)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    for ax, (name, snap, cxz) in zip(axes[1:], sections):
        d = read_vtu(snap)
        P, typ = d["Points"], d["type"]
        sl = np.abs(P[:, 2] - cxz[1]) <= 0.5 * DX + 1e-9
        for k, c, lab in [(1, "0.6", "solid"), (0, "tab:blue", "fluid")]:
            m = sl & ((typ != 0) if k else (typ == 0))
            ax.scatter((P[m, 0] - cxz[0]) * 1e3, P[m, 1] * 1e3, s=2, c=c, label=lab)
        ax.axhline(ROUGH_SURFACE_Y, color="k", lw=0.8, ls="--")
        ax.set_xlim(-1.6, 1.6)
        ax.set_ylim(-0.5, 1.8)
        ax.set_aspect("equal")
        ax.set_xlabel("x - x_c (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"{name}: slice |z - z_c| < dx/2, last snapshot", fontsize=9)
    write_png(fig, study)
    fields += [("theta_tolerance_deg", ROUGH_THETA_TOL), ("run_s", wall)]
    return ok, fields


# -------------------------------------------------------------- study: cassie-wenzel-transition

# Table 4.3 / Fig. 4.17, fine roughness (l = 0.15 mm, d = 0.2 mm, H = 0.2 mm, s_sf = 0), a subset
# of its droplets: R0 -> (R_eq mm, Delta P Pa, theta_x, theta_z, state). "Droplets with R_eq >
# 0.64 mm on a fine-roughness dual-rectangular surface remain in the Cassie regime, droplets with
# R_eq <= 0.64 mm are in a Wenzel state."
CW_PUBLISHED = {
    6.0e-4: (0.54, 269.33, 135.7, 137.9, "Wenzel"),
    8.0e-4: (0.73, 199.32, 151.5, 150.6, "Cassie"),
    1.0e-3: (0.92, 158.15, 139.3, 140.7, "Cassie"),
    1.2e-3: (1.11, 131.08, 129.8, 136.8, "Cassie"),
    1.4e-3: (1.30, 111.92, 136.2, 136.7, "Cassie"),
}
CW_PC_PUBLISHED = 235.81  # Pa, Eq. 4.26 for the fine surface with theta_0 = 122.7 deg
CW_BAND = 30.0  # Pa: the thesis's transition region, p_c +- 30 Pa (Fig. 4.18)
CW_L, CW_D = 1.5e-4, 2.0e-4  # m: the fine blocks (ROUGH_CASES' fine-hydrophobic)
CW_PERIOD = CW_L + CW_D


def critical_pressure(sigma, theta0_deg, l, d):
    """Eq. 4.26: p_c = -sigma f cos(theta_0) / ((1 - f) L), f = l^2/(l+d)^2, L = l/4."""
    f = l * l / (l + d) ** 2
    return -sigma * f * math.cos(math.radians(theta0_deg)) / ((1 - f) * l / 4)


def cw_surface_half_width(R0):
    """The surface spans [-S, S] on x and z: rough-droplets' 2.1 mm, or whole periods more, so
    that the blocks stay where they are, with 0.6 mm beyond a Wenzel footprint of 1.26 R0."""
    return -ROUGH_START + max(0, math.ceil((1.26 * R0 + 6.0e-4 + ROUGH_START) / CW_PERIOD - 1e-9)) * CW_PERIOD


def cw_sets(R0):
    """rough-droplet.toml with a droplet of R0 centred over the block at [0, l), the surface as
    wide as cw_surface_half_width says, the domain 4 dx beyond it, the droplet's lowest lattice
    layer one empty layer above the tops; runs to 12 ms x R0 / 0.8 mm (at least 12 ms)."""
    S = cw_surface_half_width(R0)
    L = S + 4 * DX
    lo_y = -6.5e-4
    hi_y = lo_y + math.ceil((2 * R0 + 2.5e-4 - lo_y) / DX - 1e-9) * DX
    c = CW_L / 2
    return ["material.substrate.s_sf=0.0", f"body.surface.surface.l={CW_L!r}", f"body.surface.surface.d={CW_D!r}",
            f"body.surface.lo=[{-S:.6g},0.0,{-S:.6g}]", f"body.surface.hi=[{S:.6g},0.0,{S:.6g}]",
            f"domain.lo=[{-L:.6g},{lo_y:.6g},{-L:.6g}]", f"domain.hi=[{L:.6g},{hi_y:.6g},{L:.6g}]",
            f"body.droplet.radius={R0!r}", f"body.droplet.center=[{c!r},{R0 + DX:.6g},{c!r}]",
            f"time.end={max(1.2e-2, 1.2e-2 * R0 / 8.0e-4):.6g}", "stop.max_compression=10"]


def study_cassie_wenzel_transition(pf):
    study = "cassie-wenzel-transition"
    wall = 0.0
    # The engine's own theta_0 and sigma at the study's spacing, for Eq. 4.26-4.27.
    drops, w = free_droplets(pf, study, os.path.join(CASES, "young-laplace.toml"), DX, [], CR_RADII_DX)
    wall += w
    sigma, sigma_se = sigma_through_origin([1.0 / d["R_eq"] for d in drops], [d["P_T"] for d in drops])
    req_ratio = float(np.mean([d["R_eq"] / d["R0"] for d in drops]))
    rd, w, _ = pf.run(study, "flat-ssf0", os.path.join(CASES, "contact-angle.toml"),
                      contact_angle_sets(DX, 3.5e-6, 0.0, 1.2e-2))
    wall += w
    theta0 = window_stats(angle_series(pf, rd), CA_WINDOW)["theta_mean"]
    p_c = critical_pressure(sigma, theta0, CW_L, CW_D)
    log(study, f"engine: sigma = {sigma * 1e3:.2f} +- {sigma_se * 1e3:.2f} mN/m, R_eq = {req_ratio:.3f} R0, "
               f"theta_0 = {theta0:.1f} deg on the flat slab: p_c = {p_c:.1f} Pa (published {CW_PC_PUBLISHED})")
    rows, ok, consistent = [], True, True
    for R0, (req_pub, dp_pub, tx_pub, tz_pub, state_pub) in CW_PUBLISHED.items():
        rd, w, _ = pf.run(study, f"R{R0 * 1e3:.1f}mm", os.path.join(CASES, "rough-droplet.toml"), cw_sets(R0))
        wall += w
        _, st, state, fill, n_below, n_fl, r_base, last_snap, _ = rough_droplet_state(pf, rd)
        dP = 2 * sigma / (req_ratio * R0)  # Eq. 4.27
        predicted = "Cassie" if dP < p_c - CW_BAND else "Wenzel" if dP > p_c + CW_BAND else "either"
        ok &= state == state_pub
        consistent &= predicted in ("either", state)
        rows.append([R0 * 1e3, req_ratio * R0 * 1e3, dP, req_pub, dp_pub, predicted, state, state_pub,
                     st["theta_x"], st["theta_z"], st["theta_mean"], tx_pub, tz_pub, fill["lower"][2],
                     fill["upper"][2], n_below, n_fl, r_base * 1e3, st["drift"], st["t_from"], st["t_to"], w,
                     fluid_in_blocks(last_snap, -cw_surface_half_width(R0), CW_L, CW_D, ROUGH_H)])
        log(study, f"R0 = {R0 * 1e3:.1f} mm: {state} (lower-gap fill {fill['lower'][2]:.2f}, upper "
                   f"{fill['upper'][2]:.2f}), theta {st['theta_mean']:.1f} deg, Delta P = {dP:.0f} Pa "
                   f"(Eq. 4.26 with the engine's p_c: {predicted}; Table 4.3: {state_pub}, {dp_pub} Pa)")
    header = ["R0_mm", "R_eq_mm", "delta_P_Pa", "published_R_eq_mm", "published_delta_P_Pa", "eq426_state",
              "state", "published_state", "theta_x_deg", "theta_z_deg", "theta_mean_deg", "published_theta_x_deg",
              "published_theta_z_deg", "fill_lower", "fill_upper", "fluid_below_tops", "n_fluid", "base_radius_mm",
              "drift_deg_per_window", "t_from_s", "t_to_s", "wall_s", "fluid_inside_blocks"]
    write_csv(os.path.join(OUT, f"{study}.csv"), header, rows)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r in rows:
        cassie = r[6] == "Cassie"
        a1.plot(r[1], r[2], "o", color="C0", mfc="C0" if cassie else "none")
        a1.plot(r[3], r[4], "s", color="C1", mfc="C1" if r[7] == "Cassie" else "none")
    a1.axhline(p_c, color="C0", ls="--", lw=1, label=f"p_c, engine theta_0 = {theta0:.1f} deg")
    a1.axhline(CW_PC_PUBLISHED, color="C1", ls="--", lw=1, label="p_c, published")
    a1.plot([], [], "ko", mfc="k", label="Cassie (filled)")
    a1.plot([], [], "ko", mfc="none", label="Wenzel / mixed (open)")
    a1.set_xlabel("R_eq (mm)")
    a1.set_ylabel("Delta P = 2 sigma / R_eq (Pa)")
    a1.set_title("Fig. 4.17: circles pfsph, squares Table 4.3", fontsize=9)
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    a2.plot([r[0] for r in rows], [r[10] for r in rows], "o-", label="pfsph theta_mean")
    a2.plot([r[0] for r in rows], [(r[11] + r[12]) / 2 for r in rows], "s:", label="Table 4.3 (fine)")
    a2.set_xlabel("R0 (mm)")
    a2.set_ylabel("theta_eff (deg), relative to the block tops")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    write_png(fig, study)
    fields = [(f"R{r[0]:.1f}mm_state", r[6]) for r in rows] + [(f"R{r[0]:.1f}mm_theta", r[10]) for r in rows]
    fields += [("p_c_engine_Pa", p_c), ("p_c_published_Pa", CW_PC_PUBLISHED), ("theta0_engine_deg", theta0),
               ("sigma_engine_mN_per_m", sigma * 1e3), ("eq426_consistent", "yes" if consistent else "no"),
               ("run_s", wall)]
    return ok, fields


# ---------------------------------------------------------------------- study: richards-column

RC_TIMES_H = [1, 6, 16]
RC_Z = [0.25 * k for k in range(9)]  # m, up from the held-head bottom (Table 6.1)
RC_DX = 2.5e-2
RC_PSI_B = -0.5
RC_SE_PUBLISHED = 1.0e-2  # m, mean standard error against COMSOL (Table 6.1)


def column_profile(snap):
    """Layer means of psi over the free (not held) porous particles of a column snapshot:
    (z of the layers, mean psi, largest lateral standard deviation)."""
    d = read_vtu(snap)
    pos, psi = d["Points"], d["psi"]
    free = pos[:, 2] > 0
    k = np.rint((pos[free, 2] - 0.5 * RC_DX) / RC_DX).astype(int)
    zs, means, stds = [], [], []
    for layer in np.unique(k):
        sel = psi[free][k == layer]
        zs.append((layer + 0.5) * RC_DX)
        means.append(float(sel.mean()))
        stds.append(float(sel.std()))
    return np.array(zs), np.array(means), float(max(stds))


def profile_at(zl, pl, z_at, psi_b=RC_PSI_B):
    """psi at z_at from layer means: linear between layers, the held head at the bottom face's
    layer below (z = -dx/2), linear extrapolation from the top two layers above the last."""
    zz = np.concatenate([[-0.5 * RC_DX], zl])
    pp = np.concatenate([[psi_b], pl])
    out = np.interp(z_at, zz, pp)
    top = np.asarray(z_at) > zz[-1]
    slope = (pp[-1] - pp[-2]) / (zz[-1] - zz[-2])
    return np.where(top, pp[-1] + slope * (np.asarray(z_at) - zz[-1]), out)


def study_richards_column(pf):
    return column_against_reference(pf, "richards-column", [], RC_TIMES_H, RC_PSI_B,
                                    "Constant-head column (Ch. 6.3.1)")


# The held bottom of the same column as a water table that moves (a fixed-head body's
# psi = { schedule = ... }, docs/case-format.md "Time-dependent values"): up from -0.5 m to
# +0.25 m (saturated above the bottom face) in hours 1-3, held to 6 h, down to -1.0 m by
# 10 h (drainage), held to 16 h.
RW_SCHEDULE = [[0.0, -0.5], [3600.0, -0.5], [10800.0, 0.25], [21600.0, 0.25], [36000.0, -1.0]]
RW_TIMES_H = [2, 6, 10, 16]


def study_richards_water_table(pf):
    import richards1d
    points = ", ".join(f"[{t:.1f}, {v}]" for t, v in RW_SCHEDULE)
    sets = [f"body.held-bottom.psi={{ schedule = [{points}] }}", "case.name=val-richards-water-table"]
    return column_against_reference(pf, "richards-water-table", sets, RW_TIMES_H,
                                    richards1d.held_head(RW_SCHEDULE),
                                    "Column under a moving water table (held head psi(t))", water_table=True)


def first_rise_crossing(z, psi):
    """The lowest z where psi crosses 0 going up (psi >= 0 below, < 0 above), linear between
    the points; None without one (pfsph analyze head-profile's water table)."""
    for k in range(len(z) - 1):
        if psi[k] >= 0 > psi[k + 1]:
            return float(z[k] + (0 - psi[k]) * (z[k + 1] - z[k]) / (psi[k + 1] - psi[k]))
    return None


def column_water_tables(pf, study, rd, picked, zr, ref, psi_b_at):
    """The water table at each picked time: pfsph's (`pfsph analyze head-profile`, layer means
    of the free and held particles) against the reference's (its cells and the held head at
    z = 0). Fields for the times where either has one; a time with none on one side is
    reported as -1 there."""
    out = os.path.join(RUNS, study, "head-profile.json")
    cmd = [pf.exe, "analyze", "head-profile", rd, "--json", out, "--at"] + [repr(t) for _, t, _ in picked]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0:
        raise RunError("pfsph analyze head-profile failed: " + p.stdout.strip().splitlines()[-1])
    tables = [s["water_table"] for s in json.load(open(out))["snapshots"]]
    fields = []
    for (th, t, _), w in zip(picked, tables):
        w_ref = first_rise_crossing(np.concatenate([[0.0], zr]), np.concatenate([[psi_b_at(t)], ref[t]]))
        if w is None and w_ref is None:
            continue
        fields += [(f"water_table_{th}h_m", -1 if w is None else w),
                   (f"water_table_ref_{th}h_m", -1 if w_ref is None else w_ref)]
        log(study, f"t = {t / 3600:.3f} h: water table at z = {w} m (reference {w_ref} m)")
    return fields


def column_against_reference(pf, study, sets, times_h, psi_b, title, water_table=False):
    """The column case (validation/cases/richards-column.toml, with `sets`) against the 1-D
    reference at `times_h`; psi_b: the held head, a number or a function of t (s). With
    water_table, also the water tables of both (column_water_tables)."""
    import richards1d  # validation/richards1d.py: the independent 1-D reference
    psi_b_at = richards1d.boundary_function(psi_b)
    case = os.path.join(CASES, "richards-column.toml")
    rd, wall, _ = pf.run(study, "column", case, sets)
    snaps = snapshots(rd)
    picked = []
    for th in times_h:
        t, s = min(snaps, key=lambda e: abs(e[0] - 3600 * th))
        if abs(t - 3600 * th) > 60:
            raise RunError(f"no snapshot within 60 s of {th} h")
        picked.append((th, t, s))
    mat = richards1d.column_material()
    t0 = time.time()
    times = [t for _, t, _ in picked]
    zr, ref = richards1d.solve(mat, 2.0, -2.0, psi_b, times, cells=800, dt_max=10.0)
    zc, coarse = richards1d.solve(mat, 2.0, -2.0, psi_b, times, cells=400, dt_max=20.0)
    log(study, f"reference solved in {time.time() - t0:.0f} s (800 cells, dt <= 10 s; check: 400 cells, 20 s)")
    rows, cmp_rows, fields, s_all, se_all = [], [], [], [], []
    ref_uncertainty = 0.0
    fig, ax = plt.subplots(figsize=(6, 6))
    for th, t, snap in picked:
        zl, pl, lat_std = column_profile(snap)
        sph = profile_at(zl, pl, RC_Z, psi_b_at(t))
        refz = richards1d.sample(zr, ref[t], RC_Z, psi_b_at(t))
        refc = richards1d.sample(zc, coarse[t], RC_Z, psi_b_at(t))
        ref_uncertainty = max(ref_uncertainty, float(np.max(np.abs(refz - refc))))
        diff = sph - refz
        n = len(RC_Z)
        s_t = float(math.sqrt(np.sum(diff ** 2) / (n - 1)))  # Eq. 6.20
        se_t = s_t / math.sqrt(n)                              # Eq. 6.21
        s_all.append(s_t)
        se_all.append(se_t)
        for z, v, r in zip(RC_Z, sph, refz):
            rows.append([float(th), z, float(v)])
            cmp_rows.append([float(th), t, z, float(v), float(r), float(v - r), lat_std])
        fields += [(f"s_{th}h_m", s_t), (f"SE_{th}h_m", se_t)]
        line, = ax.plot(ref[t], zr, "-", lw=1.2, label=f"reference {th} h")
        ax.plot(pl, zl, ".", ms=3, color=line.get_color(), label=f"pfsph layer means {th} h")
        ax.plot(sph, RC_Z, "o", mfc="none", color=line.get_color())
        log(study, f"t = {t / 3600:.3f} h: s = {s_t:.3e} m, SE = {se_t:.3e} m, max |diff| = "
                   f"{np.max(np.abs(diff)):.3e} m, lateral std <= {lat_std:.2e} m")
    write_csv(os.path.join(OUT, f"{study}.csv"), ["t_h", "z_m", "psi_m"], rows)
    write_csv(os.path.join(OUT, f"{study}-compare.csv"),
              ["t_h", "t_s", "z_m", "psi_m", "psi_reference_m", "difference_m", "lateral_std_m"], cmp_rows)
    ax.set_xlabel("pressure head psi (m)")
    ax.set_ylabel("z above the held-head bottom (m)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    write_png(fig, study)
    series = list(csv.DictReader(open(os.path.join(rd, "series.csv"))))
    drift = float(np.max(np.abs([float(r["water_drift"]) for r in series])))  # (keeps a NaN: max() drops it)
    s_mean, se_mean = float(np.mean(s_all)), float(np.mean(se_all))
    ok = se_mean <= RC_SE_PUBLISHED and drift < 1e-9
    fields = [("SE_mean_m", se_mean), ("s_mean_m", s_mean), ("SE_published_m", RC_SE_PUBLISHED)] + fields
    if water_table:
        fields += column_water_tables(pf, study, rd, picked, zr, ref, psi_b_at)
    fields += [("reference_uncertainty_m", ref_uncertainty), ("max_water_drift", drift),
               ("particles", int(float(series[0]["n_solid"]))), ("steps", int(float(series[-1]["step"]))),
               ("run_s", wall)]
    return ok, fields


# ------------------------------------------------------------------------ study: hurst-exponent

HURST_ZETAS = [0.5, 0.75, 0.9]
# Ten seeds: one 128 x 128 wall's measured zeta scatters from seed to seed by about 0.04 (the
# study's sd_<zeta>), so single walls miss 0.05 about one time in five (its
# single_outside_tolerance); the generator's exponent is the mean over the seeds, and the study
# says how far single walls fall. (Seeds 11 and 12 alone, the study before session 34, all fell within.)
HURST_SEEDS = list(range(11, 21))
HURST_TOL = 0.05


def study_hurst_exponent(pf):
    """Self-affine fracture walls (spec §6) exported with `pfsph export` and measured back with
    `pfsph analyze roughness` (power spectrum of the lower wall's surface heights)."""
    study = "hurst-exponent"
    case = os.path.join(CASES, "hurst-surface.toml")
    work = os.path.join(RUNS, study)
    if os.path.exists(work):
        shutil.rmtree(work)
    os.makedirs(work)
    rows, fields, ok = [], [], True
    t0 = time.time()
    for zeta in HURST_ZETAS:
        meas = []
        for seed in HURST_SEEDS:
            f = os.path.join(work, f"zeta{zeta}-seed{seed}.csv")
            pf.export(case, f, [f"body.fracture.fracture.zeta={zeta!r}", f"body.fracture.fracture.seed={seed}"])
            lower = pf.analyze_cmd(["roughness", f, "--normal", "z", "--face", "first"])
            upper = pf.analyze_cmd(["roughness", f, "--normal", "z", "--face", "last"])
            meas.append(lower["zeta"])
            rows.append([zeta, seed, lower["zeta"], lower["zeta"] - zeta, upper["zeta"], lower["zeta_hdc"],
                         lower["rms"], lower["nx"], lower["nz"], lower["q_lo"], lower["q_hi"], lower["bins"]])
            log(study, f"zeta {zeta} seed {seed}: measured {lower['zeta']:.4f} (facing wall {upper['zeta']:.4f}; "
                       f"height-difference slope {lower['zeta_hdc']:.3f}), rms height {lower['rms'] * 1e3:.3f} mm")
            os.unlink(f)
        m = float(np.mean(meas))
        ok &= abs(m - zeta) <= HURST_TOL
        fields += [(f"zeta_{zeta}", m), (f"sd_{zeta}", float(np.std(meas, ddof=1)))]
    header = ["zeta", "seed", "zeta_measured", "error", "zeta_facing_wall", "zeta_hdc", "rms_height_m",
              "nx", "nz", "q_lo_per_m", "q_hi_per_m", "bins"]
    write_csv(os.path.join(OUT, f"{study}.csv"), header, rows)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot([r[0] for r in rows], [r[2] for r in rows], "o", label="pfsph (power spectrum)")
    ax.plot([r[0] for r in rows], [r[5] for r in rows], "s", mfc="none", label="height-difference slope (biased)")
    zz = np.linspace(0.4, 1.0, 10)
    ax.plot(zz, zz, "k-", lw=0.8, label="measured = zeta")
    ax.fill_between(zz, zz - HURST_TOL, zz + HURST_TOL, color="0.85", label="+-0.05")
    ax.set_xlabel("zeta asked (case)")
    ax.set_ylabel("zeta measured")
    ax.set_title("Self-affine fracture walls, 128 x 128 nodes")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    write_png(fig, study)
    err = max(abs(float(np.mean([r[2] for r in rows if r[0] == z])) - z) for z in HURST_ZETAS)
    worst = max(abs(r[3]) for r in rows)
    outside = sum(abs(r[3]) > HURST_TOL for r in rows)
    return ok, fields + [("max_abs_error_of_mean", err), ("tolerance", HURST_TOL), ("seeds", len(HURST_SEEDS)),
                         ("surfaces", len(rows)), ("worst_single_error", worst),
                         ("single_outside_tolerance", outside), ("nodes", "128x128"), ("run_s", time.time() - t0)]


# --------------------------------------------- studies: fracture-front-stability, fracture-flux-scan

FRAC_B = 2.0e-3      # aperture (case files)
FRAC_D = 1.0e-2      # width (periodic)
FRAC_L = 2.0e-2      # length
FRAC_MIN_CLUSTER = 20  # front: ignore spray (clusters under 20 particles), docs/validation.md
# published Q (m^3/s over 10 cm) -> end time of the reduced run (s)
FRAC_RUNS = {8e-6: 0.04, 4e-5: 0.012, 8e-4: 0.006}
FRAC_STAB_LOW, FRAC_STAB_HIGH = 8e-6, 8e-4
# Table 5.1: Q -> (v_s, s_s, v_r10, s_r10, v_r20, s_r20)
TABLE_5_1 = {4e-6: (0.15, 0.0346, 0.13, 0.0368, 0.12, 0.0387), 8e-6: (0.25, 0.0813, 0.21, 0.0927, 0.23, 0.0956),
             2e-5: (0.41, 0.0291, 0.36, 0.0433, 0.32, 0.0477), 4e-5: (0.55, 0.0154, 0.50, 0.0251, 0.43, 0.0339),
             6e-5: (0.69, 0.0035, 0.61, 0.0047, 0.53, 0.0075), 1e-4: (0.89, 0.0023, 0.71, 0.0036, 0.65, 0.0061),
             3e-4: (1.63, 0.0021, 1.55, 0.0033, 1.45, 0.0039), 5e-4: (2.53, 0.0020, 2.50, 0.0030, 2.41, 0.0032),
             8e-4: (3.69, 0.0020, 3.60, 0.0030, 3.50, 0.0031)}
K_S = FRAC_B ** 2 / 12 * 1000.0 * 9.81 / 1.296e-3  # parallel-plate k = b^2/12 (Eq. 5.23): 2.52 m/s


def fracture_run(pf, study, surface, Q_pub, case=None, length=FRAC_L, width=FRAC_D, end=None, snapshot_every=None,
                 name=None):
    """Runs the reduced fracture with the published Q scaled to the width; measures the front over
    the window in which the largest front lies between 10 % and 90 % of the fracture length.
    (The 1 x 2 cm fractures by default; fracture-fingering passes its larger ones.)"""
    if case is None:
        case = os.path.join(CASES, "fracture-injection.toml" if surface == "smooth" else "fracture-injection-rough.toml")
    Q = Q_pub * (width / 0.1)  # the published fracture is 10 cm wide: the same q = Q/(b d)
    q = Q / (FRAC_B * width)
    end = end if end is not None else FRAC_RUNS[Q_pub]
    snapshot_every = snapshot_every if snapshot_every is not None else end / 12
    name = name or f"{surface}-Q{Q_pub:.0e}"
    rd, wall, _ = pf.run("fracture-injection", name, case,
                         [f"inflow.top.Q={Q!r}", f"inflow.top.velocity=[0.0,{-q!r},0.0]", f"time.end={end!r}",
                          f"output.snapshot_every={snapshot_every!r}"])
    base = ["front", rd, "--sections", "20", "--aperture", repr(FRAC_B), "--Q", repr(Q),
            "--min-cluster", str(FRAC_MIN_CLUSTER), "--no-tips"]
    full = pf.analyze_cmd(base)
    ser = [(e["time"], e["front_max"]) for e in full["series"] if e["front_max"] is not None]
    inside = [t for t, z in ser if 0.1 * length <= z <= 0.9 * length]
    if len(inside) >= 3:
        t0, t1 = inside[0], inside[-1]
    else:  # the front never crossed 10-90 % in three snapshots: fit over the run after the first snapshot
        t0, t1 = ser[1][0] if len(ser) > 1 else ser[0][0], ser[-1][0]
    r = pf.analyze_cmd(base + ["--from", repr(t0 - 1e-9), "--to", repr(t1 + 1e-9)])
    series = list(csv.DictReader(open(os.path.join(rd, "series.csv"))))
    last = series[-1]
    res = {"surface": surface, "Q_published": Q_pub, "Q": Q, "q": q, "q_over_Ks": q / K_S, "v_mean": r["v_mean"],
           "s": r["s"], "s_rel": r["s_rel"], "v_chord_mean": r["v_chord_mean"], "s_chord": r["s_chord"],
           "t0": r["t0"], "t1": r["t1"], "n_window": r["n_window"],
           "arrival": r["arrival"] if r["arrival"] is not None else float("nan"),
           "front_last": ser[-1][1], "n_injected": int(float(last["n_injected"])),
           "n_removed": int(float(last["n_removed"])), "max_speed": max(float(e["max_speed"]) for e in series),
           "end": end, "wall_s": wall, "fronts": ser, "run_dir": rd,
           "v_sec": [sec["v_sec"] for sec in r["section"]]}
    log(study, f"{name}: q = {q:.3g} m/s (q/K_s = {q / K_S:.3g}), v_mean = {r['v_mean']:.4g} m/s, "
               f"s = {r['s']:.4g} m/s, s/v = {r['s_rel']:.3g} (window {r['t0'] * 1e3:.2f}-{r['t1'] * 1e3:.2f} ms)")
    return res


FRAC_HEADER = ["surface", "Q_published", "Q", "q", "q_over_Ks", "v_mean", "s", "s_rel", "v_chord_mean", "s_chord",
               "t0", "t1", "n_window", "arrival", "front_last", "n_injected", "n_removed", "max_speed", "end", "wall_s"]


def plot_fronts(ax, res):
    for r in res:
        ax.plot([t * 1e3 for t, _ in r["fronts"]], [z * 1e3 for _, z in r["fronts"]], "o-", ms=3,
                label=f"{r['surface']} q = {r['q']:.2g} m/s")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("largest front from the inlet (mm)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


def study_fracture_front_stability(pf):
    study = "fracture-front-stability"
    res = [fracture_run(pf, study, "smooth", Q) for Q in (FRAC_STAB_HIGH, FRAC_STAB_LOW)]
    hi, lo = res
    write_csv(os.path.join(OUT, f"{study}.csv"), FRAC_HEADER, [[r[k] for k in FRAC_HEADER] for r in res])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    plot_fronts(a1, res)
    a1.set_title("smooth fracture 1 x 2 cm, b = 2 mm")
    for r in res:
        a2.plot(np.arange(1, 21), r["v_sec"], "o-", label=f"q/K_s = {r['q_over_Ks']:.2g}: s/v = {r['s_rel']:.3f}")
    a2.set_yscale("log")
    a2.set_xlabel("section")
    a2.set_ylabel("v_sec (m/s)")
    a2.set_title("section velocities (Eq. 5.24)")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    write_png(fig, study)
    # Criterion (relative spread s/v_mean): a flat front above K_s, fingering far below it.
    ok = hi["s_rel"] < 0.05 and lo["s_rel"] > 0.1 and lo["s_rel"] > 5 * hi["s_rel"]
    return ok, [("K_s_m_per_s", K_S), ("q_high", hi["q"]), ("v_high", hi["v_mean"]), ("s_high", hi["s"]),
                ("s_rel_high", hi["s_rel"]), ("q_low", lo["q"]), ("v_low", lo["v_mean"]), ("s_low", lo["s"]),
                ("s_rel_low", lo["s_rel"]), ("criterion", "s_rel_high<0.05,s_rel_low>0.1,ratio>5"),
                ("run_s", hi["wall_s"] + lo["wall_s"])]


FRAC_LONG = (8.0e-2, 1.0e-2, 0.5, 0.02)   # fracture-injection-long.toml: length, width (m), end, snapshots (s)
FRAC_WIDE = (6.0e-2, 3.0e-2, 0.4, 0.025)  # fracture-injection-wide.toml


def wetted_width(run_dir, length, width, sections=20):
    """Fraction of the sections across the width holding fluid (5 particles or more) in the middle
    half of the length (25-75 % below the inlet, away from the inlet film and the outlet puddle)
    in the last snapshot; and that snapshot's (time, points, fluid mask)."""
    t_last, last = snapshots(run_dir)[-1]
    d = read_vtu(last)
    xyz, fluid = d["Points"], d["type"] == 0
    band = fluid & (xyz[:, 1] < 0.75 * length) & (xyz[:, 1] > 0.25 * length)  # the inlet is the walls' top, y = L
    sec = np.clip((xyz[band, 0] / width * sections).astype(int), 0, sections - 1)
    return float(np.mean(np.bincount(sec, minlength=sections) >= 5)), (t_last, xyz, fluid)


def study_fracture_fingering(pf):
    """The low q of fracture-front-stability (published Q = 8e-6 m^3/s, q = 0.016 K_s) in two
    smooth fractures larger than its 1 x 2 cm: 1 x 8 cm and 3 x 6 cm. In the 1 x 2 cm fracture the
    water fills the aperture as a plug that hangs from the inlet and moves at q. In the long one
    the plug detaches and the flow becomes slugs and a rivulet; in the wide one the plug's front
    becomes unstable and a finger runs ahead: the unstable regime of Eq. 5.22 ("rivulets and/or
    droplet streams in parts of the fracture, while the remaining fracture is dry", Ch. 5.3.1)."""
    study = "fracture-fingering"
    res = {}
    for key, (L, d, end, snap), case in (("wide", FRAC_WIDE, "fracture-injection-wide.toml"),
                                          ("long", FRAC_LONG, "fracture-injection-long.toml")):
        r = fracture_run(pf, study, "smooth", FRAC_STAB_LOW, case=os.path.join(CASES, case), length=L, width=d,
                         end=end, snapshot_every=snap, name=f"smooth-{key}-Q8e-06")
        q, fronts = r["q"], r["fronts"]
        # The plug: the front moves at about q while the column hangs from the inlet. It has
        # detached (or fingered) at the first snapshot interval over which the largest front
        # moves faster than 2 q.
        r["detach_s"], r["plug_m"] = float("nan"), float("nan")
        for (t0, z0), (t1, z1) in zip(fronts, fronts[1:]):
            if (z1 - z0) / (t1 - t0) > 2 * q:
                r["detach_s"], r["plug_m"] = t0, z0
                break
        plane = pf.analyze_cmd(["front", r["run_dir"], "--aperture", repr(FRAC_B), "--Q", repr(r["Q"]),
                                "--min-cluster", str(FRAC_MIN_CLUSTER), "--no-tips"])["plane_distance"]
        r["v_arrival"] = plane / r["arrival"] if r["arrival"] == r["arrival"] else float("nan")
        r["wet_fraction"], r["last"] = wetted_width(r["run_dir"], L, d)
        r["L"], r["d"] = L, d
        res[key] = r
    rows = [[k, r["L"], r["d"], r["q"], r["q_over_Ks"], r["plug_m"], r["detach_s"], r["arrival"], r["v_arrival"],
             r["v_mean"], r["s"], r["s_rel"], r["wet_fraction"], r["wall_s"]] for k, r in res.items()]
    write_csv(os.path.join(OUT, f"{study}.csv"),
              ["fracture", "length_m", "width_m", "q", "q_over_Ks", "plug_length_m", "detach_s", "arrival_s",
               "v_arrival", "v_mean", "s", "s_rel", "wet_fraction_mid", "wall_s"], rows)
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.5), gridspec_kw={"width_ratios": [1.2, 0.6, 1.2]})
    for k, r in res.items():
        axs[0].plot([t for t, _ in r["fronts"]], [z * 1e3 for _, z in r["fronts"]], "o-", ms=3,
                    label=f"{r['d'] * 100:.0f} x {r['L'] * 100:.0f} cm")
    q = res["long"]["q"]
    axs[0].plot([0, FRAC_LONG[2]], [0, q * FRAC_LONG[2] * 1e3], "k:", label=f"a plug at q = {q:.2g} m/s")
    axs[0].set_xlabel("t (s)")
    axs[0].set_ylabel("largest front from the inlet (mm)")
    axs[0].set_title(f"smooth fractures, b = 2 mm, q/K_s = {res['long']['q_over_Ks']:.2g}")
    axs[0].legend(fontsize=8)
    axs[0].grid(alpha=0.3)
    for ax, k in zip(axs[1:], ("long", "wide")):
        t_last, xyz, fluid = res[k]["last"]
        ax.scatter(xyz[fluid, 0] * 1e3, xyz[fluid, 1] * 1e3, s=0.1)
        ax.set_xlabel("x (mm, across the width)")
        ax.set_ylabel("y (mm)")
        ax.set_aspect("equal")
        ax.set_title(f"{k}: fluid at t = {t_last:.2f} s", fontsize=9)
    write_png(fig, study)
    lo, wi = res["long"], res["wide"]
    # Criterion (Eq. 5.22 far below K_s): in both fractures the plug detaches or fingers before
    # half the length, and the front then outruns the mean flux (arrival velocity above 2 q);
    # in the wide one the front is unstable across the width (s/v_mean > 0.1, the threshold of
    # fracture-front-stability) and part of the width stays dry.
    ok = (all(r["plug_m"] < 0.5 * r["L"] and r["v_arrival"] > 2 * r["q"] for r in res.values())
          and wi["s_rel"] > 0.1 and wi["wet_fraction"] < 0.8)
    fields = [("q", q), ("q_over_Ks", lo["q_over_Ks"])]
    for k, r in res.items():
        fields += [(f"{k}_plug_length_m", r["plug_m"]), (f"{k}_detach_s", r["detach_s"]), (f"{k}_arrival_s", r["arrival"]),
                   (f"{k}_v_arrival", r["v_arrival"]), (f"{k}_v_mean", r["v_mean"]), (f"{k}_s_rel", r["s_rel"]),
                   (f"{k}_wet_fraction_mid", r["wet_fraction"])]
    return ok, fields + [("published_v_mean", TABLE_5_1[FRAC_STAB_LOW][0]), ("published_wet_fraction", 0.5),
                         ("criterion", "plug<L/2,v_arrival>2q,wide_s_rel>0.1,wide_wet<0.8"),
                         ("run_s", lo["wall_s"] + wi["wall_s"])]


def flux_scan_report(study, res, size):
    """Table, plot and trends of a Table 5.1 scan: `res` holds fracture_run results for the smooth
    and rough surfaces at the FRAC_RUNS Q; `size` labels the fracture (e.g. "1 x 2 cm")."""
    rows = []
    for r in res:
        pub = TABLE_5_1[r["Q_published"]]
        pv, ps = (pub[0], pub[1]) if r["surface"] == "smooth" else (pub[2], pub[3])
        rows.append([r[k] for k in FRAC_HEADER] + [pv, ps])
    write_csv(os.path.join(OUT, f"{study}.csv"), FRAC_HEADER + ["v_published", "s_published"], rows)
    by = {(r["surface"], r["Q_published"]): r for r in res}
    Qs = sorted(FRAC_RUNS)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for surf, mk in (("smooth", "o"), ("rough", "s")):
        a1.plot(Qs, [by[(surf, Q)]["v_mean"] for Q in Qs], mk + "-", label=f"pfsph {surf} ({size})")
        a2.plot(Qs, [by[(surf, Q)]["s_rel"] for Q in Qs], mk + "-", label=f"pfsph {surf}: s / v_mean")
        a2.plot(Qs, [by[(surf, Q)]["s"] for Q in Qs], mk + ":", mfc="none", label=f"pfsph {surf}: s (m/s)")
    TQ = sorted(TABLE_5_1)
    a1.plot(TQ, [TABLE_5_1[Q][0] for Q in TQ], "k--", label="Table 5.1 smooth")
    a1.plot(TQ, [TABLE_5_1[Q][2] for Q in TQ], "k-.", label="Table 5.1 rough, Delta = 10 mm")
    a2.plot(TQ, [TABLE_5_1[Q][1] for Q in TQ], "k--", label="Table 5.1 smooth s")
    a2.plot(TQ, [TABLE_5_1[Q][3] for Q in TQ], "k-.", label="Table 5.1 rough s")
    width = res[0]["Q"] / res[0]["Q_published"] * 0.1
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_xlabel(f"published Q (m^3/s, 10 cm wide); here Q x {width / 0.1:.2g}")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    a2.set_yscale("log")
    a1.set_ylabel("v_mean (m/s)")
    a2.set_ylabel("spread")
    write_png(fig, study)
    trends = {}
    for surf in ("smooth", "rough"):
        v = [by[(surf, Q)]["v_mean"] for Q in Qs]
        trends[f"{surf}_v_rises"] = all(b > a for a, b in zip(v, v[1:]))
        # The spread s/v_mean changes with Q the way Table 5.1's does between each pair of
        # neighbouring Q of the scan. Table 5.1 peaks at 8e-6 m^3/s and falls above it, so over
        # this scan's 8e-6, 4e-5 and 8e-4 it falls twice (its low side, 4e-6, is not run; an
        # earlier version of this study asked for a peak at the middle Q, which the table does
        # not have at these Q).
        sr = [by[(surf, Q)]["s_rel"] for Q in Qs]
        pi = 1 if surf == "smooth" else 3
        pub = [TABLE_5_1[Q][pi] / TABLE_5_1[Q][pi - 1] for Q in Qs]
        trends[f"{surf}_s_as_published"] = all((b - a) * (pb - pa) > 0
                                               for a, b, pa, pb in zip(sr, sr[1:], pub, pub[1:]))
    trends["rough_slower"] = all(by[("rough", Q)]["v_mean"] < by[("smooth", Q)]["v_mean"] for Q in Qs)
    ok = all(trends.values())
    fields = [(f"v_{surf}_{Q:.0e}", by[(surf, Q)]["v_mean"]) for surf in ("smooth", "rough") for Q in Qs]
    fields += [(f"srel_{surf}_{Q:.0e}", by[(surf, Q)]["s_rel"]) for surf in ("smooth", "rough") for Q in Qs]
    fields += [(k, "yes" if v else "no") for k, v in trends.items()]
    fields += [("run_s", sum(r["wall_s"] for r in res))]
    return ok, fields


def study_fracture_flux_scan(pf):
    study = "fracture-flux-scan"
    res = [fracture_run(pf, study, surf, Q) for surf in ("smooth", "rough") for Q in sorted(FRAC_RUNS)]
    return flux_scan_report(study, res, "1 x 2 cm")


# The 3 x 6 cm scan: end time and snapshot interval per published Q (s). The low Q is
# fracture-fingering's wide run (the same name, so one invocation runs it once).
FRAC_WIDE_RUNS = {8e-6: (0.4, 0.025), 4e-5: (0.2, 0.01), 8e-4: (0.02, 0.001)}


def study_fracture_flux_scan_wide(pf):
    """fracture-flux-scan in the 3 x 6 cm fractures (smooth: fracture-injection-wide.toml; rough:
    fracture-injection-rough-wide.toml, Delta scaled to the length, 3.0 mm): the same trends. A long
    study (about 3 h on 2 threads), not in the default set."""
    study = "fracture-flux-scan-wide"
    res = []
    for surf, case in (("smooth", "fracture-injection-wide.toml"), ("rough", "fracture-injection-rough-wide.toml")):
        for Q in sorted(FRAC_RUNS):
            end, snap = FRAC_WIDE_RUNS[Q]
            res.append(fracture_run(pf, study, surf, Q, case=os.path.join(CASES, case), length=FRAC_WIDE[0],
                                    width=FRAC_WIDE[1], end=end, snapshot_every=snap, name=f"{surf}-wide-Q{Q:.0e}"))
    return flux_scan_report(study, res, "3 x 6 cm")


# ---------------------------------------------------------------------- study: drop-imbibition


def study_drop_imbibition(pf):
    import drop_imbibition  # validation/drop_imbibition.py: definitions and measurements
    return drop_imbibition.study(pf, None, read_vtu, snapshots, write_csv, log, OUT, CASES, plt)


# ----------------------------------------------------------------------- study: droplet-sliding

SL_G = 9.81
SL_TILT_AT = 3.1e-3          # s: gravity is vertical until 3.0 ms and tilted from 3.1 ms (case file)
SL_WINDOW = 3.0e-3           # s: window velocity = mean particle velocity over the last 3 ms
SL_FIT_FROM = 4.0e-3         # s: the relaxation fit starts here (the landing settles by ~4 ms)
SL_SSF = 0.0                 # the most hydrophobic Table 4.1 value (measured here: see the static run)
SL_BARS = {"type": '"bars"', "l": "1.5e-4", "d": "1.5e-4", "H": "1.5e-4"}
SL_SMOOTH_ALPHAS = [30.0, 45.0, 60.0, 90.0]
SL_BARS_ALPHAS = [30.0, 60.0, 90.0]
# A second set at 10 g (after landing under the real 9.81): Bo = 0.87, the range of the
# thesis's 195 216-particle droplet (Bo = 1.13) with a 4 169-particle one. At 9.81 m/s^2 the
# droplets on bars are pinned in both orientations (see docs/validation.md).
SL_G_SCALES = [1, 10]
SL_R2_MIN = 0.95             # linear fit of Ca against Bo sin(alpha), smooth surface
SL_INTERCEPT_MAX = 0.2       # |intercept| / largest smooth Ca
# The steady Ca is extrapolated (v_inf = A tau): only where a drag shows within the record.
# A fit whose tau sits at the scan's end, or more than this many times the fitted record,
# sees no drag: a droplet accelerating freely at g sin(alpha) would make Ca_inf proportional
# to Bo sin(alpha) whatever the physics, a line that cannot fail.
SL_TAU_MAX_RECORDS = 10.0
SL_SURFACE_Y = 0.0           # slab / bar tops


def sliding_gravity(alpha_deg, g=SL_G):
    a = math.radians(alpha_deg)
    gx, gy = g * math.sin(a), -g * math.cos(a)
    return (f"gravity.g={{ schedule = [[3.0e-3, [0.0,{-SL_G!r},0.0]], "
            f"[3.1e-3, [{gx:.6g},{gy:.6g},0.0]]] }}")


def sliding_velocity_series(rundir):
    """(t, mean downhill velocity) of the fluid from <run>/series.csv (momentum_x / mass, every
    output interval of the series: finer than the snapshots)."""
    rows = list(csv.DictReader(open(os.path.join(rundir, "series.csv"))))
    t = np.array([float(r["time"]) for r in rows])
    v = np.array([float(r["momentum_x"]) / float(r["total_mass"]) for r in rows])
    return t, v


def relaxation_fit(t, v, g_along):
    """Least-squares fit of v(t) = v_inf + (v_0 - v_inf) exp(-(t - t_0)/tau), the solution of
    dv/dt = A - v/tau (a constant driving A = v_inf/tau against a drag linear in v), by a scan
    over tau with a linear fit of (v_inf, v_0 - v_inf) at each. Returns v_inf, tau, the rms
    residual, A/(g sin alpha) and whether tau sits at the end of the scanned range (then v_inf
    is only a lower bound of what a longer run would show)."""
    taus = np.geomspace(2.0e-4, 2.0, 600)
    best = None
    for tau in taus:
        A = np.vstack([np.ones_like(t), np.exp(-(t - t[0]) / tau)]).T
        coef, *_ = np.linalg.lstsq(A, v, rcond=None)
        r = float(np.sqrt(np.mean((A @ coef - v) ** 2)))
        if best is None or r < best[0]:
            best = (r, tau, coef)
    r, tau, (v_inf, _) = best
    return float(v_inf), float(tau), r, float(v_inf / tau / g_along), bool(tau >= taus[-2])


def _matrix_context(pf):
    import types
    return types.SimpleNamespace(pf=pf, log=log, write_csv=write_csv, OUT=OUT, CASES=CASES, plt=plt,
                                 RunError=RunError, read_vtu=read_vtu)


def study_water_column_infiltration(pf):
    import matrix_studies  # validation/matrix_studies.py: the Chapter 6.3.3-6.5 studies
    return matrix_studies.study_water_column(_matrix_context(pf))


def study_sandstone_block_flow(pf):
    import matrix_studies
    return matrix_studies.study_sandstone_block(_matrix_context(pf))


def study_fracture_permeable_walls(pf):
    import matrix_studies
    return matrix_studies.study_fracture_walls(_matrix_context(pf))


def study_disc_infiltration(pf):
    import matrix_studies
    return matrix_studies.study_disc_infiltration(_matrix_context(pf))


def study_free_drainage_column(pf):
    import matrix_studies
    return matrix_studies.study_free_drainage_column(_matrix_context(pf))


def study_rain_infiltration_column(pf):
    import matrix_studies
    return matrix_studies.study_rain_infiltration_column(_matrix_context(pf))


def study_lammps_cross_check(pf):
    import types
    import lammps_cross_check  # validation/lammps_cross_check.py: pfsph and LAMMPS, the same model
    T = types.SimpleNamespace(pf=pf, log=log, write_csv=write_csv, OUT=OUT, RUNS=RUNS, CASES=CASES, plt=plt,
                              RunError=RunError, snapshots=snapshots, read_vtu=read_vtu, window_stats=window_stats,
                              sha256_file=sha256_file)
    return lammps_cross_check.study_lammps_cross_check(T)


def study_droplet_sliding(pf):
    study = "droplet-sliding"
    case = os.path.join(CASES, "droplet-sliding.toml")
    runs = [("smooth", 1, a) for a in SL_SMOOTH_ALPHAS]
    runs += [(kind, 1, a) for a in SL_BARS_ALPHAS for kind in ("parallel", "perpendicular")]
    runs += [(kind, 10, a) for a in SL_BARS_ALPHAS for kind in ("parallel", "perpendicular", "smooth")]
    rows, series_all, wall, t_end = [], {}, 0.0, 0.0

    def sliding_run(surface, gs, alpha):  # (run name, --set list)
        name = f"{surface}-a{alpha:.0f}" if gs == 1 else f"{surface}-g{gs}-a{alpha:.0f}"
        sets = [sliding_gravity(alpha) if gs == 1 else sliding_gravity(alpha, SL_G * gs),
                f"material.substrate.s_sf={SL_SSF!r}"]
        if surface != "smooth":
            sets += [f"body.surface.surface.{k}={v}" for k, v in SL_BARS.items()]
            sets.append('body.surface.surface.bars_along="%s"' % ("x" if surface == "parallel" else "z"))
        return name, sets
    pf.prefetch(study, [(n, case, sets) for n, sets in (sliding_run(*r) for r in runs)])
    for surface, gs, alpha in runs:
        name, sets = sliding_run(surface, gs, alpha)
        g = SL_G * gs
        rd, w, _ = pf.run(study, name, case, sets)
        wall += w
        snaps = snapshots(rd)
        t_end = snaps[-1][0]
        # x is periodic: the droplet wraps, so only the particle velocity (u . e) is used, not the
        # centroid. Direction, alpha and g are passed: analyze reads gravity.g (the vertical
        # start-up value), not the schedule's tilted one.
        a = pf._analyze("sliding", rd, ["--direction", "x", "--alpha", repr(alpha), "--g", repr(g),
                                        "--from", repr(t_end - SL_WINDOW - 2e-5), "--to", repr(t_end + 1e-9)])
        ts, vs = sliding_velocity_series(rd)
        series_all[name] = (ts, vs)
        sel = ts >= SL_FIT_FROM - 1e-9
        v_inf, tau, rms, drive, open_end = relaxation_fit(ts[sel], vs[sel], g * math.sin(math.radians(alpha)))
        v_cross = float(np.mean([p["v_cross"] for p in a["series"]]))
        r = {"run": name, "surface": surface, "alpha_deg": alpha, "g_m_per_s2": g, "s_sf": SL_SSF,
             "v_window_m_per_s": a["v"], "drift_rel": a["drift_rel"], "Ca_window": a["Ca"], "Bo": a["Bo"],
             "Bo_sin_alpha": a["Bo_sin_alpha"], "v_inf_m_per_s": v_inf, "tau_s": tau,
             "Ca_inf": a["mu"] * v_inf / a["sigma"], "drive_over_g_sin_alpha": drive, "tau_at_scan_end": int(open_end),
             "fit_rms_m_per_s": rms, "v_end_m_per_s": float(vs[-1]), "Bo_measured": a["Bo_measured"],
             "v_cross_m_per_s": v_cross, "volume_m3": a["volume"], "n_fluid": a["n_particles"], "t_from_s": a["t0"],
             "t_to_s": a["t1"], "n_window": a["n_window"], "wall_s": w}
        rows.append(r)
        log(study, f"{name}: window v = {r['v_window_m_per_s']:.4g} m/s (drift_rel {r['drift_rel']:+.2f}), "
                   f"Ca = {r['Ca_window']:.4g}; fit v_inf = {v_inf:.4g} m/s, tau = {tau * 1e3:.3g} ms, "
                   f"Ca_inf = {r['Ca_inf']:.4g}, A/(g sin a) = {drive:.3f}{' (tau at the scan end)' if open_end else ''}; "
                   f"Bo sin(alpha) = {r['Bo_sin_alpha']:.4g}")
    # The static angle of this droplet on this slab: the same case with g vertical throughout
    # (the droplet first touches the slab at ~3.3 ms, so no snapshot before the tilt shows it).
    rd, w, _ = pf.run(study, "static-a0", case, [sliding_gravity(0.0), f"material.substrate.s_sf={SL_SSF!r}"])
    wall += w
    st = window_stats(angle_series(pf, rd, SL_SURFACE_Y), SL_WINDOW)
    static_theta = st["theta_mean"]
    log(study, f"static-a0: theta = {static_theta:.1f} deg (x {st['theta_x']:.1f}, z {st['theta_z']:.1f}; "
               f"{st['t_from'] * 1e3:.1f}..{st['t_to'] * 1e3:.1f} ms, drift {st['drift']:+.1f} deg/window)")
    for r in rows:
        r["static_theta_deg"] = static_theta
    header = list(rows[0].keys())
    write_csv(os.path.join(OUT, f"{study}.csv"), header, [[r[k] for k in header] for r in rows])

    def col(surface, key, gs=None):
        return np.array([r[key] for r in rows if r["surface"] == surface
                         and (gs is None or r["g_m_per_s2"] == SL_G * gs)])

    def linear(x, y):
        slope, icpt = np.polyfit(x, y, 1)
        r2 = 1.0 - float(np.sum((y - (slope * x + icpt)) ** 2) / np.sum((y - y.mean()) ** 2))
        return float(slope), float(icpt), r2, abs(icpt) / float(np.max(np.abs(y)))

    # Podgorski (Eq. 4.28) on the smooth slab, all smooth runs (9.81 and 10 g) with Bo sin a < 1.
    # The criterion uses the extrapolated steady Ca (relaxation fit); the window Ca (the
    # droplets still accelerate at the end of the run) is fitted too, for comparison only.
    xs, ys, ysw = col("smooth", "Bo_sin_alpha"), col("smooth", "Ca_inf"), col("smooth", "Ca_window")
    lin = xs < 1.0
    slope, icpt, r2, icpt_rel = linear(xs[lin], ys[lin])
    slope_w, icpt_w, r2_w, icpt_rel_w = linear(xs[lin], ysw[lin])
    taus = col("smooth", "tau_s")
    open_ends = col("smooth", "tau_at_scan_end")
    record = t_end - SL_FIT_FROM
    tau_over_record = float(np.max(taus)) / record
    # Bars (Fig. 4.21): the window velocity, parallel against perpendicular, per inclination.
    ratio = {}
    for gs in SL_G_SCALES:
        vp, vq = col("parallel", "v_window_m_per_s", gs), col("perpendicular", "v_window_m_per_s", gs)
        ratio[gs] = [(a, p, q) for a, p, q in zip(col("parallel", "alpha_deg", gs), vp, vq)]
    faster = [p > q for _, p, q in ratio[10]]

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12.5, 4.8))
    xx = np.linspace(0, xs.max() * 1.05, 20)
    l1, = a1.plot(xs, ys, "o", label="smooth: Ca_inf (relaxation fit)")
    a1.plot(xx, slope * xx + icpt, "-", color=l1.get_color(), lw=1,
            label=f"fit: Ca = {slope:.3g} Bo sin a {icpt:+.2g}, R^2 = {r2:.3f}")
    l2, = a1.plot(xs, ysw, "o", mfc="none", label="smooth: Ca over the last 3 ms (still accelerating)")
    a1.plot(xx, slope_w * xx + icpt_w, "--", color=l2.get_color(), lw=1)
    for surface, m in (("parallel", "^"), ("perpendicular", "v")):
        a1.plot(col(surface, "Bo_sin_alpha"), col(surface, "Ca_window"), m, label=f"bars {surface} (window Ca)")
    a1.axhline(0, color="k", lw=0.5)
    a1.set_xlabel("Bo sin(alpha)   (Bo = 0.087 at 9.81 m/s^2, 0.87 at 10 g)")
    a1.set_ylabel("Ca = mu v / sigma")
    a1.set_title(f"droplet sliding (Ch. 4.10, Eq. 4.28); R0 = 0.5 mm, s_sf = 0 (static {static_theta:.0f} deg)",
                 fontsize=9)
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    for name, (ts, vs) in series_all.items():
        if "g10" not in name:
            continue
        style = "-" if name.startswith("smooth") else ("--" if name.startswith("parallel") else ":")
        a2.plot(ts * 1e3, vs, style, label=name)
    a2.axvline(SL_TILT_AT * 1e3, color="k", lw=0.5)
    a2.axvspan((t_end - SL_WINDOW) * 1e3, t_end * 1e3, color="0.9")
    a2.set_xlabel("t (ms)  (gravity tilts at 3.0-3.1 ms; grey: window)")
    a2.set_ylabel("mean fluid velocity downhill (m/s)")
    a2.set_title("10 g runs", fontsize=9)
    a2.legend(fontsize=6, ncol=3)
    a2.grid(alpha=0.3)
    write_png(fig, study)

    ok = (r2 >= SL_R2_MIN and icpt_rel <= SL_INTERCEPT_MAX and bool(np.all(ys > 0)) and all(faster)
          and len(faster) >= 3 and int(lin.sum()) >= 3
          and not bool(np.any(open_ends)) and tau_over_record <= SL_TAU_MAX_RECORDS)
    fields = [("smooth_R2", r2), ("smooth_slope", slope), ("smooth_intercept", icpt), ("intercept_rel", icpt_rel),
              ("window_R2", r2_w), ("window_slope", slope_w), ("window_intercept_rel", icpt_rel_w),
              ("tau_ms_min", float(taus.min()) * 1e3), ("tau_ms_max", float(taus.max()) * 1e3),
              ("tau_over_record_max", tau_over_record), ("fits_at_scan_end", int(np.sum(open_ends))),
              ("static_theta_deg", static_theta)]
    for r in rows:
        if r["surface"] == "smooth":
            fields.append((f"Ca_inf_{r['run']}", r["Ca_inf"]))
    for gs in SL_G_SCALES:
        for a, p, q in ratio[gs]:
            tag = "" if gs == 1 else f"g{gs}_"
            fields += [(f"v_par_{tag}a{a:.0f}", p), (f"v_perp_{tag}a{a:.0f}", q)]
    fields += [("R2_min", SL_R2_MIN), ("tau_over_record_limit", SL_TAU_MAX_RECORDS), ("intercept_rel_max", SL_INTERCEPT_MAX), ("window_ms", SL_WINDOW * 1e3),
               ("run_s", wall)]
    return ok, fields

# ------------------------------------------------------------------------- poiseuille-flow

PF_B, PF_F, PF_NU = 1.0e-3, 1.0e-2, 1.0e-6  # aperture (m), body force (m/s^2), mu/rho0 (m^2/s)
PF_LAYERS = (40, 20, 10)                      # fluid layers across the aperture (longest run first)
PF_KAPPA_TOL = 0.03        # |measured curvature / (F/nu) - 1| at every resolution (the steady profile)
PF_TRANSIENT_TOL = 0.02    # rms deviation from the analytic channel, fraction of u_max, every snapshot
PF_CONVERGENCE_MIN = 1.6   # (U/U_pp - 1) shrinks at least this much per halving of dx


def poiseuille_sets(n):
    """The case at n fluid layers across the aperture: dx = b/n, h = 3.42 dx, 8 dx along the
    plates and 4 wall layers each side."""
    dx = PF_B / n
    h, X, W = 3.42 * dx, 8 * dx, 4 * dx
    v = lambda *c: "[" + ", ".join(repr(float(x)) for x in c) + "]"
    return [f"particles.dx={dx!r}", f"particles.h={h!r}",
            f"domain.lo={v(0, -W, 0)}", f"domain.hi={v(X, PF_B + W, X)}",
            f"body.water.lo={v(0, 0, 0)}", f"body.water.hi={v(X, PF_B, X)}",
            f"body.lower.lo={v(0, -W, 0)}", f"body.lower.hi={v(X, 0, X)}",
            f"body.upper.lo={v(0, PF_B, 0)}", f"body.upper.hi={v(X, PF_B + W, X)}"]


def channel_velocity(y, t, y0, y1, nu=PF_NU, F=PF_F, terms=80):
    """u(y, t) of the flow started from rest between no-slip planes y0 < y1 (Morris et al.
    1997, Eq. 21): the steady parabola less the decaying odd sine modes."""
    b, s = y1 - y0, np.asarray(y) - y0
    k = (2 * np.arange(terms) + 1)[:, None]
    modes = 4 * F * b * b / (nu * np.pi ** 3 * k ** 3) * np.sin(k * np.pi * s[None, :] / b) \
        * np.exp(-k * k * np.pi ** 2 * nu * t / (b * b))
    return F / (2 * nu) * s * (b - s) - modes.sum(axis=0)


def layer_profile(snap, dx, n):
    """(y, u_x) means of the fluid layers of a snapshot (layer k: k dx <= y < (k + 1) dx)."""
    a = read_vtu(snap)
    fluid = a["type"] == 0
    r = a["Points"].reshape(-1, 3)[fluid]
    u = a["velocity"].reshape(-1, 3)[fluid, 0].astype(float)
    layer = np.clip(np.floor(r[:, 1] / dx).astype(int), 0, n - 1)
    y = np.array([r[layer == k, 1].mean() for k in range(n)])
    return y, np.array([u[layer == k].mean() for k in range(n)])


def study_poiseuille_flow(pf):
    """Parallel-plate flow from rest at 10, 20 and 40 layers: the viscous term's viscosity
    (the steady profile's curvature), where the walls of solid particles at rest hold the
    no-slip condition (the parabola's roots), the transient against the analytic series, and
    the mean velocity against the parallel-plate law F b^2/(12 nu) (Chapter 5's k = b^2/12)."""
    study = "poiseuille-flow"
    case = os.path.join(CASES, "poiseuille-flow.toml")
    pf.prefetch(study, [(f"layers-{n}", case, poiseuille_sets(n)) for n in PF_LAYERS])
    rows, res, wall = [], {}, 0.0
    A = PF_F / (2 * PF_NU)  # the parabola's curvature -u''/2 with the case's viscosity
    U_pp = PF_F * PF_B ** 2 / (12 * PF_NU)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    for n in PF_LAYERS:
        dx = PF_B / n
        rd, w, _ = pf.run(study, f"layers-{n}", case, poiseuille_sets(n))
        wall += w
        snaps = snapshots(rd)
        t_end, last = snaps[-1]
        y, u = layer_profile(last, dx, n)
        # Free parabola: its curvature gives the effective viscosity (kappa = nu / nu_eff: below 1,
        # the viscous term acts as a larger viscosity). The run ends steady (the case file).
        c2, c1, c0 = np.polyfit(y, u, 2)
        kappa = -c2 / A
        # With the case's curvature: u + A y^2 = A (y0 + y1) y - A y0 y1, linear in y; the roots
        # y0 < 0 and y1 > b are the no-slip planes.
        slope, icpt = np.polyfit(y, u + A * y * y, 1)
        S, P = slope / A, -icpt / A
        disc = math.sqrt(max(S * S - 4 * P, 0.0))
        y0, y1 = (S - disc) / 2, (S + disc) / 2
        offset_lo, offset_hi = -y0 / dx, (y1 - PF_B) / dx
        a_fl = read_vtu(last)
        U = float(a_fl["velocity"].reshape(-1, 3)[a_fl["type"] == 0, 0].astype(float).mean())
        # The transient: every snapshot's layers against the analytic flow between y0 and y1
        # (from the steady state's roots) and between the nominal plates 0 and b.
        dev, dev_nominal = [], []
        for t, snap in snaps[1:]:
            yt, ut = layer_profile(snap, dx, n)
            ua, un = channel_velocity(yt, t, y0, y1), channel_velocity(yt, t, 0.0, PF_B)
            dev.append(float(np.sqrt(np.mean((ut - ua) ** 2)) / ua.max()))
            dev_nominal.append(float(np.sqrt(np.mean((ut - un) ** 2)) / un.max()))
        res[n] = dict(dx=dx, kappa=kappa, offset=(offset_lo + offset_hi) / 2, offset_lo=offset_lo,
                      offset_hi=offset_hi, U_ratio=U / U_pp, transient=max(dev), transient_nominal=max(dev_nominal),
                      t_end=t_end)
        rows.append([n, dx, t_end, kappa, offset_lo, offset_hi, U / U_pp, max(dev), max(dev_nominal)])
        line, = a1.plot(u * 1e3, y / PF_B, "o", ms=3, label=f"{n} layers (dx = {dx * 1e6:.0f} um)")
        yy = np.linspace(y0, y1, 100)
        a1.plot(A * (yy - y0) * (y1 - yy) * 1e3, yy / PF_B, "-", lw=0.8, color=line.get_color())
    yy = np.linspace(0, PF_B, 100)
    a1.plot(A * yy * (PF_B - yy) * 1e3, yy / PF_B, "k--", lw=1, label="F/(2 nu) y (b - y), plates at 0 and b")
    a1.set_xlabel(f"u_x (mm/s) at t = {t_end:.2g} s")
    a1.set_ylabel("y / b")
    a1.set_title("steady profile; lines: the parabola through each run's no-slip planes", fontsize=9)
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    ns = np.array(PF_LAYERS[::-1], float)
    a2.loglog(ns, [res[int(k)]["U_ratio"] - 1 for k in ns], "o-", label="U / (F b^2 / 12 nu) - 1")
    a2.loglog(ns, [abs(res[int(k)]["kappa"] - 1) for k in ns], "s-", label="|curvature / (F / nu) - 1|")
    a2.loglog(ns, [res[int(k)]["transient"] for k in ns], "^-", label="transient rms / u_max (fitted planes)")
    a2.set_xlabel("fluid layers across the aperture, b / dx")
    a2.set_title("convergence", fontsize=9)
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3, which="both")
    write_png(fig, study)
    write_csv(os.path.join(OUT, f"{study}.csv"),
              ["layers", "dx_m", "t_end_s", "curvature_ratio", "noslip_offset_lower_dx", "noslip_offset_upper_dx",
               "U_over_U_parallel_plate", "transient_rms_fitted", "transient_rms_nominal"], rows)
    fine = sorted(res)  # 10, 20, 40
    kappas_ok = all(abs(res[k]["kappa"] - 1) <= PF_KAPPA_TOL for k in fine)
    offsets = [res[k]["offset"] for k in fine]
    offsets_ok = all(0.0 <= res[k]["offset_lo"] <= 1.0 and 0.0 <= res[k]["offset_hi"] <= 1.0 for k in fine) and \
        max(offsets) - min(offsets) <= 0.1
    transient_ok = all(res[k]["transient"] <= PF_TRANSIENT_TOL for k in fine)
    conv = [(res[a]["U_ratio"] - 1) / (res[b]["U_ratio"] - 1) for a, b in zip(fine, fine[1:])]
    conv_ok = all(c >= PF_CONVERGENCE_MIN for c in conv)
    fields = []
    for k in fine:
        fields += [(f"curvature_ratio_n{k}", res[k]["kappa"]), (f"noslip_offset_dx_n{k}", res[k]["offset"]),
                   (f"U_ratio_n{k}", res[k]["U_ratio"]), (f"transient_rms_n{k}", res[k]["transient"])]
    fields += [("convergence_10_20", conv[0]), ("convergence_20_40", conv[1]),
               ("curvature_tol", PF_KAPPA_TOL), ("transient_tol", PF_TRANSIENT_TOL), ("run_s", wall)]
    return kappas_ok and offsets_ok and transient_ok and conv_ok, fields


# ---------------------------------------------------------------------------------------- main

STUDIES = {
    "young-laplace": (study_young_laplace, "Ch. 4.3.1: sigma from P_T vs 1/R_eq of 11 free droplets, R0 0.5-1.0 mm (target 73.14 mN/m +-10 %)"),
    "surface-tension-scaling": (study_surface_tension_scaling, "s_ff at the Chapter 5-6 spacings (dx 0.2-2 mm, gamma 7): sigma from P_T vs 1/R_eq of 5 free droplets per set (73.14 mN/m +-10 %)"),
    "contact-angles": (study_contact_angles, "Ch. 4.3.2 / Table 4.1: static angles for 5 s_sf values (+-5 deg)"),
    "contact-angle-resolution": (study_contact_angle_resolution, "Table 4.1's droplet at dx = 80-25 um (h = 3.42 dx, s_sf scaled with s_ff), refined as Ch. 4.8 does (c kept, s_ff re-matched) and by similarity (c ~ dx^-1/2; about 2 h on 2 threads): the landing angle at s_sf = 0 and 1e-6 N changes by <= 5 deg between spacings (Ch. 4.8's claim)"),
    "rough-droplets": (study_rough_droplets, "Ch. 4.5 / Table 4.2: Cassie on fine blocks (s_sf 0), Wenzel on coarse blocks (s_sf 1.3e-6)"),
    "cassie-wenzel-transition": (study_cassie_wenzel_transition, "Ch. 4.9 / Table 4.3, Fig. 4.17: droplets of R0 0.6-1.4 mm on the fine blocks (s_sf 0; about 30 min on 2 threads): Wenzel at R0 = 0.6 mm, Cassie from 0.8 mm on, as published; also whether the states follow Eq. 4.26-4.27 with the engine's own theta_0 and sigma"),
    "hurst-exponent": (study_hurst_exponent, "spec §6: Hurst exponent of exported self-affine fracture walls, zeta 0.5/0.75/0.9, the mean of 10 seeds (+-0.05)"),
    "fracture-front-stability": (study_fracture_front_stability, "Eq. 5.22: smooth 1 x 2 cm fracture, q = 1.6 K_s flat front (s/v < 0.05) vs q = 0.016 K_s fingering (s/v > 0.1)"),
    "fracture-fingering": (study_fracture_fingering, "Eq. 5.22 far below K_s (q = 0.016 K_s) in smooth fractures of 1 x 8 and 3 x 6 cm (about 32 min on 2 threads): the inlet plug detaches or fingers, the front outruns q (> 2 q), the wide one's front is unstable (s/v > 0.1) and partly dry"),
    "fracture-flux-scan": (study_fracture_flux_scan, "Table 5.1 reduced (1 x 2 cm): 3 Q x smooth/rough (zeta 0.75): v rising with Q, rough slower, s/v changing with Q as the table's (falling)"),
    "fracture-flux-scan-wide": (study_fracture_flux_scan_wide, "Table 5.1 at 3 x 6 cm (about 3 h on 2 threads): the trends of fracture-flux-scan, rough walls with Delta = 3.0 mm (follow backing, source within the gap)"),
    "richards-column": (study_richards_column, "Ch. 6.3.1 / Table 6.1: constant-head column, psi(z) at 1, 6, 16 h against a fine-grid 1-D reference (mean SE <= 1.0e-2 m)"),
    "richards-water-table": (study_richards_water_table, "the same column under a moving water table (a held head psi(t): -0.5 m, up to +0.25 m by 3 h, down to -1 m by 10 h), psi(z) at 2, 6, 10, 16 h against the 1-D reference with the same psi_b(t) (mean SE <= 1.0e-2 m)"),
    "drop-imbibition": (study_drop_imbibition, "Ch. 6.3.2 / Fig. 6.4: 1.8 mm droplet on Seeberger sandstone, s_sf ramp Eq. 6.27: absorption time within 15 % of 2.676 s, contact diameter ~3.9 mm"),
    "water-column-infiltration": (study_water_column_infiltration, "Ch. 6.3.3 / Fig. 6.7-6.8: 10 mm of water ponded on Seeberger sandstone (dx = 2 mm): infiltration within 5 % of a 1-D Richards reference from 3 s on; water level, front depth"),
    "sandstone-block-flow": (study_sandstone_block_flow, "Ch. 6.3.4 / Fig. 6.10: 3.5 mL/min onto the corner of a sandstone block (dx = 2 mm): outflow onset within 20 % of the published 44 s"),
    "fracture-permeable-walls": (study_fracture_permeable_walls, "Ch. 6.5 / Table 6.2 reduced: rough 1 x 3 cm fracture, impermeable vs permeable walls at 3 Q: t* > 1 at low Q and falling, Delta eta > 0 and falling with Q"),
    "disc-infiltration": (study_disc_infiltration, "Ch. 6.3.2's slice, Richards-only: psi = 0 held on a 3.9 mm disc over sandstone (dx = 0.2 mm): uptake within 10 % of an independent axisymmetric solution from 0.1 s on"),
    "free-drainage-column": (study_free_drainage_column, "a free-drainage (unit-gradient) boundary: a wet 40 cm sand column drains through it for an hour (dx = 5 mm): psi(z) at 10, 30, 60 min within 0.01 m and the water the column lost within 2 % of a fine-grid 1-D reference with the same boundary"),
    "rain-infiltration-column": (study_rain_infiltration_column, "a prescribed-flux source ([[matrix_source]]): rain at q = K_s/5 for 30 min on a 40 cm sand column at psi = -1 m over a free-drainage boundary, then redistribution to 60 min (dx = 5 mm): psi(z) at 10-60 min within 0.01 m and the column's water gain within 2 % of a fine-grid 1-D reference with the same flux top and free-drainage bottom"),
    "lammps-cross-check": (study_lammps_cross_check, "spec §2-3 in two codes: Table 4.1's droplet (s_sf 0 and 1e-6 N, gamma 3; s_sf 0, gamma 7) in pfsph and in LAMMPS with its SPH pair styles patched to the Wendland kernel (built on first use, about 8 min; then about 50 min on 2 threads/ranks): the first 5 steps agree particle by particle, the contact angle within 3 deg of the mean of 4 pfsph runs (dt changed by up to 1e-4)"),
    "poiseuille-flow": (study_poiseuille_flow, "spec §3's viscous term (Morris et al. 1997's test): flow from rest between parallel plates 1 mm apart at 10, 20, 40 layers: the steady curvature within 3 % of F/nu, the no-slip planes 0-1 dx inside the walls, the transient within 2 % of the analytic series, the mean velocity converging to F b^2/(12 nu)"),
    "droplet-sliding": (study_droplet_sliding, "Ch. 4.10 / Eq. 4.28, Fig. 4.21: Ca vs Bo sin(alpha) on a smooth slab linear (R^2 >= 0.95, small intercept); bars parallel to the flow faster than perpendicular at 3 inclinations"),
}
# Long studies: run only when named (--study), so that the default set (all others) stays
# within the two hours on 2 cores that the engine issue allows (docs/validation.md,
# "Running", has each study's time); each group below is one capability's studies (the
# issue that asks for them).
LONG_STUDIES = {"fracture-fingering", "fracture-flux-scan-wide", "contact-angle-resolution", "cassie-wenzel-transition",
                "lammps-cross-check"}
GROUPS = {
    "engine": ["young-laplace", "contact-angles", "rough-droplets", "surface-tension-scaling", "poiseuille-flow"],
    "fractures": ["hurst-exponent", "fracture-front-stability", "fracture-flux-scan", "droplet-sliding"],
    "matrix": ["richards-column", "richards-water-table", "disc-infiltration", "water-column-infiltration",
               "drop-imbibition", "sandstone-block-flow", "fracture-permeable-walls", "free-drainage-column",
               "rain-infiltration-column"],
}
assert all(n in STUDIES and n not in LONG_STUDIES for g in GROUPS.values() for n in g)
assert sorted(n for g in GROUPS.values() for n in g) == sorted(set(STUDIES) - LONG_STUDIES)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pfsph", default=os.path.join(ROOT, "build", "pfsph"), help="pfsph binary")
    ap.add_argument("--study", action="append", choices=list(STUDIES), help="run only this study (repeatable)")
    ap.add_argument("--group", action="append", choices=list(GROUPS),
                    help="run this group's studies (repeatable): engine (Chapter 4's droplets and "
                         "surface tension, about an hour), fractures (Chapter 4.10 and 5), matrix "
                         "(Chapter 6, the Richards part and its coupling)")
    ap.add_argument("--list", action="store_true", help="list the studies and exit")
    ap.add_argument("--threads", type=int, default=2, help="OpenMP threads per run (default 2; per rank with --ranks)")
    ap.add_argument("--jobs", type=int, default=2,
                    help="runs at a time within a study that has several independent ones (default 2, "
                         "with --threads / jobs threads each: the same results, since they do not "
                         "depend on the thread count; 1: one at a time; ignored with --ranks)")
    ap.add_argument("--ranks", type=int, default=1,
                    help="run every case on this many MPI ranks (mpirun; default 1: one process); "
                         "the lines then say ranks=N")
    ap.add_argument("--reuse", action="store_true",
                    help="reuse a finished run whose case file, overrides and pfsph binary are unchanged")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a case override given to every run (repeatable; a sensitivity study, "
                         "e.g. physics.richards_pair_conductivity=harmonic); the lines say so")
    ap.add_argument("--out", help="write tables, plots and runs here instead of validation/out "
                                  "(keeps a sensitivity study apart from the reference results)")
    args = ap.parse_args()
    global OUT, RUNS
    if args.out:
        OUT = os.path.abspath(args.out)
        RUNS = os.path.join(OUT, "runs")
    for kv in args.set:
        if "=" not in kv:
            raise SystemExit(f"validate: --set expects KEY=VALUE, got '{kv}'")
    if args.list:
        group_of = {n: g for g, names in GROUPS.items() for n in names}
        for k, (_, d) in STUDIES.items():
            print(f"{k}: {d}" + (" [long: only with --study]" if k in LONG_STUDIES else f" [group {group_of[k]}]"))
        return 0
    if args.jobs < 1 or args.threads < 1:
        raise SystemExit("validate: --jobs and --threads expect positive integers")
    pf = Pfsph(args.pfsph, args.threads, args.reuse, args.set, args.ranks, args.jobs)
    try:
        os.makedirs(OUT, exist_ok=True)
        if not os.access(OUT, os.W_OK):
            raise PermissionError("not writable")
    except OSError as e:
        raise SystemExit(f"validate: cannot use the output directory {OUT}: {e.strerror or e}")
    failed = False
    t_all = time.time()
    chosen = list(args.study or [])
    for g in args.group or []:
        chosen += [n for n in GROUPS[g] if n not in chosen]
    for name in chosen or [k for k in STUDIES if k not in LONG_STUDIES]:
        t0 = time.time()
        try:
            ok, fields = STUDIES[name][0](pf)
        except (RunError, OSError, ValueError) as e:
            ok, fields = False, [("error", '"' + str(e).replace('"', "'") + '"')]
        except ImportError as e:  # (a study's Python module missing: the other studies still run)
            ok, fields = False, [("error", '"' + f"a Python module is missing: {e.name or e} (Debian: "
                                  "scripts/install-deps.sh installs python3-numpy, -scipy, -matplotlib)" + '"')]
        except KeyboardInterrupt:
            raise
        except Exception as e:  # (an analysis that found nothing to fit, a reference that did not
            # converge, a damaged output: this study FAILs with the reason, the others still run)
            import traceback
            traceback.print_exc()
            ok, fields = False, [("error", '"' + f"{type(e).__name__}: {e}".replace('"', "'") + '"')]
        dt = time.time() - t0
        failed |= not ok
        if args.set:
            fields = list(fields) + [("overrides", '"' + " ".join(args.set).replace('"', "'") + '"')]
        if args.ranks > 1:
            fields = list(fields) + [("ranks", args.ranks)]
        kv = " ".join(f"{k}={fmt(v)}" for k, v in fields)
        print(f"validate: {name} {'PASS' if ok else 'FAIL'} {kv} time_s={dt:.0f}", flush=True)
    log("validate", f"total {time.time() - t_all:.0f} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

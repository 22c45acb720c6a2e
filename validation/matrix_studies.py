"""Chapter 6 studies of water moving between free surfaces and the porous matrix
(docs/validation.md §9-11), measured with `pfsph analyze infiltration` and `analyze front`:

- water-column-infiltration (6.3.3, Fig. 6.7-6.8): water ponded on sandstone; the water level
  and the infiltration against an independent 1-D Richards solution of the same problem
  (validation/richards1d.py, head held at psi = 0 at the surface while water is ponded);
- sandstone-block-flow (6.3.4, Fig. 6.9-6.10): water dripped onto the corner of a sandstone
  block; the outflow onset (published: 44 s simulated, 42 s measured) and outflow mass;
- fracture-permeable-walls (6.5, Table 6.2): rough fractures with impermeable and permeable
  walls at three injection rates; the arrival-time ratio t* = t_p / t_im and the difference
  in outflow ratio (Eq. 6.29);
- disc-infiltration (6.3.2's slice): free water held on a 3.9 mm disc over the sandstone, the
  Richards part in 3-D against an independent axisymmetric solution
  (validation/richards_axisym.py);
- free-drainage-column (beyond the thesis): a wet sand column drains through a free-drainage
  (unit-gradient) boundary, against validation/richards1d.py with the same boundary.
- rain-infiltration-column (beyond the thesis): rain, a [[matrix_source]] on the top layers,
  falls on a sand column over a free-drainage boundary and stops; against
  validation/richards1d.py with the same flux top (top_flux) and free-drainage bottom.

Each `study_*` takes the validate.py context T (pf, log, write_csv, OUT, CASES, plt,
RunError) and returns (ok, fields) like the studies in validate.py.
"""
import csv
import json
import math
import os

import numpy as np

import richards1d
import richards_axisym

# ------------------------------------------------------------- water-column-infiltration

WC_TIMES = [3.0, 16.0, 30.0, 50.0, 100.0]   # s, the frames of Fig. 6.7
WC_CHECK_FROM = 3.0                           # s: from the first frame of Fig. 6.7 on
WC_TOL = 0.05                                 # relative infiltration error allowed
WC_DEPTH = 0.048                              # m, the block (24 layers of 2 mm)
WC_PSI0 = -3.8                                # m, Chapter 6.3.2's fitted initial head


def _series(rd):
    rows = list(csv.DictReader(open(os.path.join(rd, "series.csv"))))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _axes(ax, xlabel, ylabel=None, title=None):
    """Labels, a small legend and a light grid: the look of every study plot."""
    ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


def _save(T, fig, study):
    fig.tight_layout()
    fig.savefig(os.path.join(T.OUT, f"{study}.png"), dpi=120)
    T.plt.close(fig)


def study_water_column(T):
    study = "water-column-infiltration"
    case = os.path.join(T.CASES, f"{study}.toml")
    rd, wall, _ = T.pf.run(study, "column", case, [])
    mat = richards1d.sandstone_material()
    se0 = float(mat.Se(np.array([WC_PSI0]))[0])
    wet = 0.5 * (1.0 + se0)  # the wetting front: halfway between the initial and full saturation
    res = T.pf.analyze_cmd(["infiltration", rd, "--wet", f"{wet:.6f}"])
    snaps = res["snapshots"]
    s = _series(rd)
    cas = json.load(open(os.path.join(rd, "run.json")))["case"]
    lo, hi = cas["domain"]["lo"], cas["domain"]["hi"]
    area = (hi[0] - lo[0]) * (hi[2] - lo[2])
    level0 = s["water_fluid"][0] / area           # m of water ponded at the start
    infil = (s["water_matrix"] - s["water_matrix"][0]) / area  # storage taken up, m (the reference's W)
    t_ser = s["time"]
    T.log(study, f"pond {level0 * 1e3:.3f} mm, plan {area * 1e6:.1f} mm^2; wetted: Se >= {wet:.3f}")

    # Snapshots fall on the first step at or after each output time: compare at their times.
    snaps = [x for x in snaps if x["time"] > 0]
    times = [float(x["time"]) for x in snaps]
    picked = {}
    for t in WC_TIMES:
        k = int(np.argmin([abs(u - t) for u in times]))
        if abs(times[k] - t) > 0.05:
            raise T.RunError(f"no snapshot within 0.05 s of t = {t} s")
        picked[t] = times[k]
    ref = richards1d.infiltration(mat, WC_DEPTH, WC_PSI0, 0.0, times, cells=480, dt_max=0.25)
    coarse = richards1d.infiltration(mat, WC_DEPTH, WC_PSI0, 0.0, list(picked.values()), cells=240, dt_max=0.5)

    def ref_front(z, psi):
        wetz = z[mat.Se(psi) >= wet]
        return float(wetz.max() + 0.5 * (z[1] - z[0])) if len(wetz) else 0.0

    rows, fields, worst = [], [], 0.0
    for snap, t in zip(snaps, times):
        i_sph = float(np.interp(t, t_ser, infil))
        i_ref, z, psi = ref[t]
        level_ref = level0 - i_ref
        rows.append([t, snap["level"], level_ref, i_sph, i_ref, snap["depth_mean"], ref_front(z, psi),
                     snap["saturation_mean"]])
    for t in WC_TIMES:
        r = next(row for row in rows if row[0] == picked[t])
        rel = abs(r[3] - r[4]) / r[4]
        if t >= WC_CHECK_FROM:
            worst = max(worst, rel) if math.isfinite(rel) else math.inf  # (max() would drop a NaN)
        fields += [(f"level_{t:g}s_mm", r[1] * 1e3), (f"level_ref_{t:g}s_mm", r[2] * 1e3),
                   (f"infiltration_err_{t:g}s", rel), (f"front_{t:g}s_mm", r[5] * 1e3),
                   (f"front_ref_{t:g}s_mm", r[6] * 1e3)]
        T.log(study, f"t = {t:5.1f} s: level {r[1] * 1e3:6.3f} mm (reference {r[2] * 1e3:6.3f}), infiltration "
                     f"{r[3] * 1e3:6.3f} mm vs {r[4] * 1e3:6.3f} mm ({100 * rel:5.1f} %), front {r[5] * 1e3:5.1f} "
                     f"mm vs {r[6] * 1e3:5.1f} mm")
    ref_unc = max(abs(ref[t][0] - coarse[t][0]) / ref[t][0] for t in picked.values())
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"),
                ["t_s", "level_m", "level_reference_m", "infiltration_m", "infiltration_reference_m",
                 "front_depth_m", "front_depth_reference_m", "saturation_mean"], rows)
    plt = T.plt
    arr = np.array(rows)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(arr[:, 0], arr[:, 1] * 1e3, "o", ms=3, label="pfsph: water above the surface / area")
    a1.plot(arr[:, 0], arr[:, 2] * 1e3, "-", label="1-D Richards reference: pond - infiltration")
    _axes(a1, "t (s)", "water level above the sandstone (mm)", "Water-column infiltration (Ch. 6.3.3, Fig. 6.8)")
    a2.plot(arr[:, 0], arr[:, 5] * 1e3, "o", ms=3, label="pfsph: mean wetting-front depth")
    a2.plot(arr[:, 0], arr[:, 6] * 1e3, "-", label="reference")
    _axes(a2, "t (s)", f"infiltration depth, Se >= {wet:.2f} (mm)")
    _save(T, fig, study)
    drift = float(np.max(np.abs(s["water_drift"])))
    ok = worst <= WC_TOL and drift < 1e-9
    fields = [("infiltration_err_max", worst), ("tolerance", WC_TOL), ("compared_from_s", WC_CHECK_FROM),
              ("pond_mm", level0 * 1e3)] + fields
    fields += [("reference_uncertainty", ref_unc), ("max_water_drift", drift),
               ("particles", int(s["n_fluid"][0] + s["n_solid"][0])), ("steps", int(s["step"][-1])), ("run_s", wall)]
    return ok, fields


# ------------------------------------------------------------------- sandstone-block-flow

SB_ONSET_PUBLISHED = 44.0      # s, the thesis's simulation (the experiment: 42 s)
SB_ONSET_EXPERIMENT = 42.0
SB_TOL = 0.20                  # relative


def study_sandstone_block(T):
    study = "sandstone-block-flow"
    case = os.path.join(T.CASES, f"{study}.toml")
    rd, wall, _ = T.pf.run(study, "block", case, [])
    res = T.pf.analyze_cmd(["infiltration", rd, "--series-csv", os.path.join(T.OUT, f"{study}-outflow.csv")])
    s = _series(rd)
    cas = json.load(open(os.path.join(rd, "run.json")))["case"]
    rho0 = cas["particles"]["rho0"]
    t = s["time"]
    Q = float(s["requested_volume"][-1] / t[-1])  # the source's constant rate
    mass = rho0 * s["removed_volume"]
    onset = res["arrival"]
    # Outflow rate after the onset: least-squares slope of the outflow mass over the last half
    # of the time after it (the thesis: "the outflow is increasing nearly linearly").
    rate = float("nan")
    if onset is not None:
        sel = t >= onset + 0.5 * (t[-1] - onset)
        if sel.sum() >= 3:
            rate = float(np.polyfit(t[sel], mass[sel], 1)[0])
    snaps = res["snapshots"]
    rows = [[x["time"], x["water_matrix_theta"], x["saturation_mean"], x["wet_fraction"], x["water_above"],
             float(np.interp(x["time"], t, mass))] for x in snaps]
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"),
                ["t_s", "water_matrix_theta_m3", "saturation_mean", "wet_fraction", "water_above_m3", "outflow_mass_kg"], rows)
    plt = T.plt
    arr = np.array(rows)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(t, mass * 1e3, "-", label="pfsph outflow mass")
    a1.axvline(SB_ONSET_PUBLISHED, color="k", ls="--", lw=0.8, label="published onset (simulation) 44 s")
    a1.axvline(SB_ONSET_EXPERIMENT, color="grey", ls=":", lw=0.8, label="experiment 42 s")
    _axes(a1, "t (s)", "outflow mass (g)", "Flow over a sandstone block (Ch. 6.3.4, Fig. 6.10)")
    a2.plot(arr[:, 0], arr[:, 2], "-", label="mean effective saturation")
    a2.plot(arr[:, 0], arr[:, 3], "--", label="fraction wetted (Se >= 0.5)")
    _axes(a2, "t (s)")
    _save(T, fig, study)
    drift = float(np.max(np.abs(s["water_drift"])))
    T.log(study, f"onset {onset} s (published 44 s), outflow rate after it {rate * 1e3:.4g} g/s "
                 f"(inflow {rho0 * Q * 1e3:.4g} g/s), drift {drift:.2g}")
    ok = onset is not None and abs(onset - SB_ONSET_PUBLISHED) <= SB_TOL * SB_ONSET_PUBLISHED and drift < 1e-9
    fields = [("onset_s", onset if onset is not None else float("nan")), ("onset_published_s", SB_ONSET_PUBLISHED),
              ("onset_experiment_s", SB_ONSET_EXPERIMENT), ("tolerance", SB_TOL),
              ("outflow_rate_g_per_s", rate * 1e3), ("inflow_rate_g_per_s", rho0 * Q * 1e3),
              ("outflow_mass_end_g", float(mass[-1]) * 1e3), ("water_matrix_end_m3", float(s["water_matrix"][-1])),
              ("max_water_drift", drift), ("steps", int(s["step"][-1])), ("run_s", wall)]
    return ok, fields


# --------------------------------------------------------------- fracture-permeable-walls

FW_Q = [6.0e-7, 1.8e-6, 4.0e-6]          # m^3/s: the published 3e-6, 9e-6, 2e-5 over 5 cm, per 1 cm
FW_Q_PUBLISHED = [3.0e-6, 9.0e-6, 2.0e-5]
FW_TSTAR_PUBLISHED = [2.11, 1.38, 1.24]
FW_DETA_PUBLISHED = [0.71, 0.25, 0.18]   # at t = 3 s
FW_TSTAR_MIN = 0.95   # no t* below this: permeable walls cannot speed the arrival (0.05: an arrival time's noise)
FW_APERTURE, FW_WIDTH = 2.0e-3, 1.0e-2


def _impermeable_case(T, study, permeable_case):
    """The impermeable sibling of the case: the same geometry with the rock material and no
    initial head (an impermeable solid has none)."""
    text = open(permeable_case).read()
    out = []
    for line in text.splitlines():
        if line.startswith("material = \"sandstone\""):
            line = 'material = "rock"'
        if line.startswith("psi = "):
            continue
        out.append(line)
    path = os.path.join(T.OUT, "runs", study, "impermeable.toml")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    new = "\n".join(out) + "\n"
    if not os.path.exists(path) or open(path).read() != new:
        with open(path, "w") as f:
            f.write(new)
    return path


def study_fracture_walls(T):
    study = "fracture-permeable-walls"
    perm_case = os.path.join(T.CASES, f"{study}.toml")
    imp_case = _impermeable_case(T, study, perm_case)
    rows, fields = [], []
    res = {}

    def flow_sets(Q):
        q = Q / (FW_APERTURE * FW_WIDTH)
        return [f"inflow.top.Q={Q!r}", f"inflow.top.velocity=[0.0, {-q!r}, 0.0]"]

    # The six runs together (validate.py --jobs), the permeable ones first: they take longest.
    T.pf.prefetch(study, [(f"{walls}-Q{Q:.1e}", case, flow_sets(Q))
                          for walls, case in (("permeable", perm_case), ("impermeable", imp_case))
                          for Q in reversed(FW_Q)])
    for Q in FW_Q:
        sets = flow_sets(Q)
        for walls, case in (("impermeable", imp_case), ("permeable", perm_case)):
            rd, wall, _ = T.pf.run(study, f"{walls}-Q{Q:.1e}", case, sets)
            r = T.pf.analyze_cmd(["infiltration", rd, "--no-snapshots"])
            s = _series(rd)
            src = json.load(open(os.path.join(rd, "run.json")))["inflow"][0]
            res[(Q, walls)] = {"arrival": r["arrival"], "eta": r["eta_final"], "t_end": float(s["time"][-1]),
                               "delivered": src["injected_volume"] / src["requested_volume"],
                               "drift": float(np.max(np.abs(s["water_drift"]))), "wall": wall,
                               "t": s["time"], "eta_t": 1.0 - s["removed_volume"] / np.where(s["requested_volume"] > 0, s["requested_volume"], np.nan),
                               "matrix": float(s["water_matrix"][-1] - s["water_matrix"][0])}
            T.log(study, f"Q = {Q:.1e} {walls}: arrival {r['arrival']} s, eta(end) {r['eta_final']}, "
                         f"matrix took {res[(Q, walls)]['matrix']:.3g} m^3")
    tstars, detas, bounds = [], [], []
    for k, Q in enumerate(FW_Q):
        a, b = res[(Q, "impermeable")], res[(Q, "permeable")]
        t_im, t_p = a["arrival"], b["arrival"]
        # t* as the thesis's values read: permeable over impermeable (> 1 = delayed; the
        # printed Eq. 6.28 has the ratio the other way round).
        # Not arrived by the end of the run: t* is at least t_end / t_im (a lower bound).
        bound = bool(t_im and not t_p)
        tstar = t_p / t_im if (t_im and t_p) else (b["t_end"] / t_im if bound else float("nan"))
        bounds.append(bound)
        deta = (b["eta"] - a["eta"]) if (a["eta"] is not None and b["eta"] is not None) else float("nan")
        tstars.append(tstar)
        detas.append(deta)
        rows.append([Q, FW_Q_PUBLISHED[k], t_im, t_p if t_p else float("nan"), tstar, FW_TSTAR_PUBLISHED[k],
                     a["eta"], b["eta"], deta, FW_DETA_PUBLISHED[k], b["matrix"], a["delivered"], b["delivered"],
                     a["t_end"]])
        fields += [(f"delivered_im_Q{k + 1}", a["delivered"]), (f"delivered_p_Q{k + 1}", b["delivered"]),
                   (f"t_im_Q{k + 1}_s", t_im), (f"t_p_Q{k + 1}_s", t_p if t_p else float("nan")),
                   (f"tstar_Q{k + 1}" + ("_at_least" if bound else ""), tstar), (f"deta_Q{k + 1}", deta)]
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"),
                ["Q_m3_per_s", "Q_published_m3_per_s", "t_im_s", "t_p_s", "t_star", "t_star_published",
                 "eta_impermeable", "eta_permeable", "delta_eta", "delta_eta_published_3s", "matrix_uptake_m3",
                 "delivered_impermeable", "delivered_permeable", "t_end_s"], rows)
    plt = T.plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for k, Q in enumerate(FW_Q):
        for walls, ls in (("impermeable", "--"), ("permeable", "-")):
            r = res[(Q, walls)]
            a1.plot(r["t"], r["eta_t"], ls, color=f"C{k}", label=f"Q = {Q:.1e} {walls}")
    _axes(a1, "t (s)", "outflow ratio eta = 1 - V_out/(Q t)", "Fractures with impermeable/permeable walls (Ch. 6.5, Fig. 6.15)")
    a2.plot(FW_Q, tstars, "o-", label="t* = t_p/t_im (pfsph)")
    a2.plot(FW_Q, FW_TSTAR_PUBLISHED, "s--", label="t* published (Table 6.2, Q x 5)")
    a2.plot(FW_Q, detas, "o-", label="Delta eta at the end (pfsph)")
    a2.plot(FW_Q, FW_DETA_PUBLISHED, "s--", label="Delta eta(3 s) published")
    a2.set_xscale("log")
    _axes(a2, "Q per 1 cm of width (m^3/s)")
    _save(T, fig, study)
    drift = float(np.max([r["drift"] for r in res.values()]))  # (np.max keeps a NaN, max() drops it)
    finite = all(math.isfinite(v) for v in tstars + detas)
    # Table 6.2's trends: t* above 1 at the lowest Q and approaching 1 at the highest (a lower
    # bound at the lowest Q is enough: the true t* is larger still; not at the highest), no
    # t* below 1 beyond the noise of an arrival time (permeable walls cannot make the water
    # arrive sooner), Delta eta positive and falling with Q.
    ok = (finite and not bounds[-1] and tstars[0] > 1.0 and abs(tstars[-1] - 1.0) < abs(tstars[0] - 1.0)
          and all(t > FW_TSTAR_MIN for t in tstars)
          and all(d > 0 for d in detas) and detas[0] > detas[1] > detas[2] and drift < 1e-9)
    fields += [("max_water_drift", drift), ("t_end_s", res[(FW_Q[0], "permeable")]["t_end"]),
               ("run_s", sum(r["wall"] for r in res.values()))]
    return ok, fields


# ------------------------------------------------------------------------ disc-infiltration

DI_DISC_DIAMETER = 3.9e-3        # m: the published pinned contact diameter (Ch. 6.3.2)
DI_SLAB, DI_DEPTH = 12e-3, 2.2e-3  # m: the drop-imbibition slice (60 x 11 x 60 sites)
DI_PSI0 = -3.8                   # m
DI_DROP_VOLUME = 4.0 / 3.0 * math.pi * 1.8e-3 ** 3  # m^3: the 1.8 mm droplet, 24.4 uL
DI_CELL = 5e-5                   # m: the reference's grid (a quarter of dx)
DI_COMPARE_FROM = 0.1            # s: after the first 0.1 s, when the front is within h
DI_TOL = 0.10                    # relative uptake difference allowed
DI_PUBLISHED_ABSORPTION = (2.676, 2.588)  # s: experiment, the thesis's simulation


def study_disc_infiltration(T):
    study = "disc-infiltration"
    case = os.path.join(T.CASES, f"{study}.toml")
    rd, wall, _ = T.pf.run(study, "disc", case, [])
    s = _series(rd)
    t_sph, u_sph = s["time"], s["water_boundary_in"]
    t_end = float(t_sph[-1])
    mat = richards1d.sandstone_material()
    # The equal-area cylinder of the square slice; the disc rounded to whole reference cells.
    R_out = DI_SLAB / math.sqrt(math.pi)
    T.log(study, f"reference: axisymmetric finite volumes, {DI_CELL * 1e3:g} mm cells, to {t_end:g} s")
    ref = richards_axisym.disc_uptake(mat, R_out, DI_DEPTH, 0.5 * DI_DISC_DIAMETER, DI_PSI0, t_end, DI_CELL)
    t_ref = np.array([t for t, _ in ref])
    u_ref = np.array([u for _, u in ref])
    sel = t_sph >= DI_COMPARE_FROM
    ratio = u_sph[sel] / np.interp(t_sph[sel], t_ref, u_ref)
    err = float(np.max(np.abs(ratio - 1.0)))
    t_drop_sph = richards_axisym.time_to(list(zip(t_sph, u_sph)), DI_DROP_VOLUME)
    t_drop_ref = richards_axisym.time_to(ref, DI_DROP_VOLUME)
    rows = [[float(t), float(u), float(np.interp(t, t_ref, u_ref))] for t, u in zip(t_sph, u_sph)]
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"), ["t_s", "uptake_pfsph_m3", "uptake_reference_m3"], rows)
    fig, ax = T.plt.subplots(figsize=(6, 4.2))
    ax.plot(t_sph, u_sph * 1e9, "-", label="pfsph (Richards-only, held disc)")
    ax.plot(t_ref, u_ref * 1e9, "--", label=f"axisymmetric reference ({DI_CELL * 1e3:g} mm cells)")
    ax.axhline(DI_DROP_VOLUME * 1e9, color="grey", ls=":", lw=0.8, label="the 1.8 mm droplet (24.4 uL)")
    ax.axvline(DI_PUBLISHED_ABSORPTION[0], color="k", ls=":", lw=0.8, label="published absorption 2.676 s")
    _axes(ax, "t (s)", "water taken up (uL)", "3.9 mm disc of free water on Seeberger sandstone (Ch. 6.3.2)")
    _save(T, fig, study)
    drift = float(np.max(np.abs(s["water_drift"])))
    T.log(study, f"uptake ratio pfsph/reference from {DI_COMPARE_FROM} s: {ratio.min():.4f}..{ratio.max():.4f}; "
                 f"droplet volume taken up at {t_drop_sph} s (reference {t_drop_ref} s)")
    ok = err <= DI_TOL and drift < 1e-9
    nan = float("nan")
    return ok, [("uptake_err_max", err), ("tolerance", DI_TOL), ("ratio_min", float(ratio.min())),
                ("ratio_max", float(ratio.max())),
                ("drop_volume_time_s", t_drop_sph if t_drop_sph is not None else nan),
                ("drop_volume_time_reference_s", t_drop_ref if t_drop_ref is not None else nan),
                ("published_absorption_s", DI_PUBLISHED_ABSORPTION[0]),
                ("thesis_sim_absorption_s", DI_PUBLISHED_ABSORPTION[1]),
                ("max_water_drift", drift), ("steps", int(s["step"][-1])), ("run_s", wall)]


# ----------------------------------------------------------------- free-drainage-column

FD_TIMES = [600.0, 1800.0, 3600.0]  # s
FD_L = 0.4                          # m, the column above the drain (z = 0 .. 0.4 m)
FD_PSI0 = -0.2                      # m, the column's and the drain's initial head
FD_DX = 5e-3                        # m
FD_AREA = 0.02 * 0.02               # m^2, the column's section
FD_PSI_TOL = 0.01                   # m, the largest layer-mean error allowed
FD_LOSS_TOL = 0.02                  # relative error of the water the column lost


def fd_material():
    """The sand of validation/cases/free-drainage-column.toml."""
    return richards1d.Material(theta_s=0.35, theta_r=0.05, alpha=3.0, n=2.0, K_s=1e-4, S_s=1e-6)


def _pvd_snapshots(rd):
    """A run's snapshots by simulated time (its snapshots.pvd)."""
    snaps = {}
    for line in open(os.path.join(rd, "snapshots.pvd")):
        if "<DataSet" in line:
            t = float(line.split('timestep="')[1].split('"')[0])
            snaps[t] = os.path.join(rd, line.split('file="')[1].split('"')[0])
    return snaps


def _drained_column(T, path, dx, area):
    """A column over a drain at z < 0 (free-drainage-column, rain-infiltration-column): its
    layer heights and mean psi above the drain, and its water per unit area (m)."""
    d = T.read_vtu(path)
    pos, psi, W = d["Points"], d["psi"], d["storage"].astype(float)
    free = pos[:, 2] > 0
    k = np.rint((pos[free, 2] - 0.5 * dx) / dx).astype(int)
    layers = np.unique(k)
    zl = (layers + 0.5) * dx
    pl = np.array([float(psi[free][k == l].mean()) for l in layers])
    return zl, pl, float(W[free].sum()) * dx ** 3 / area


def study_free_drainage_column(T):
    study = "free-drainage-column"
    case = os.path.join(T.CASES, f"{study}.toml")
    rd, wall, _ = T.pf.run(study, "column", case, [])
    drained = {}
    z_ref, prof = richards1d.solve(fd_material(), FD_L, FD_PSI0, 0.0, FD_TIMES, cells=400, dt_max=2.0,
                                   free_drainage=True, drained=drained)
    snaps = _pvd_snapshots(rd)

    def column(t):
        return _drained_column(T, snaps[t], FD_DX, FD_AREA)

    t0 = min(snaps)
    _, _, water0 = column(t0)
    rows, psi_err, loss_err, fields = [], 0.0, 0.0, []
    fig, (a1, a2) = T.plt.subplots(1, 2, figsize=(11, 4.2))
    for t in FD_TIMES:
        near = min(snaps, key=lambda s: abs(s - t))
        if abs(near - t) > 1e-6 * t:
            raise T.RunError(f"{study}: no snapshot at t = {t} s (nearest {near} s)")
        zl, pl, water = column(near)
        ref = np.interp(zl, z_ref, prof[t])
        err = float(np.max(np.abs(pl - ref)))
        lost, lost_ref = water0 - water, drained[t]
        rel = lost / lost_ref - 1.0
        psi_err, loss_err = max(psi_err, err), max(loss_err, abs(rel))
        rows += [[t / 60, float(z), float(p), float(r)] for z, p, r in zip(zl, pl, ref)]
        fields += [(f"t{t / 60:g}min_psi_err_m", err), (f"t{t / 60:g}min_lost_m", lost),
                   (f"t{t / 60:g}min_lost_reference_m", lost_ref)]
        T.log(study, f"t = {t:g} s: layer psi within {err:.2e} m of the reference; the column lost {lost:.5g} m "
                     f"of water (reference {lost_ref:.5g} m, {100 * rel:+.2f} %)")
        a1.plot(pl, zl, "o", ms=3, label=f"pfsph {t / 60:g} min")
        a1.plot(prof[t], z_ref, "-", lw=1, color=a1.lines[-1].get_color())
        a2.plot(t / 60, lost * 1e3, "o", color="C0")
        a2.plot(t / 60, lost_ref * 1e3, "s", mfc="none", color="C1")
    a2.plot([], [], "o", color="C0", label="pfsph: the column's loss")
    a2.plot([], [], "s", mfc="none", color="C1", label="1-D reference: out through the boundary")
    _axes(a1, "psi (m)", "z above the free-drainage boundary (m)", "psi(z): points pfsph, lines 1-D reference")
    _axes(a2, "t (min)", "water drained (mm)", "water the column lost")
    _save(T, fig, study)
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"), ["t_min", "z_m", "psi_m", "psi_reference_m"], rows)
    s = _series(rd)
    drift = float(np.max(np.abs(s["water_drift"])))
    ok = psi_err <= FD_PSI_TOL and loss_err <= FD_LOSS_TOL and drift < 1e-9
    return ok, [("psi_err_max_m", psi_err), ("psi_tolerance_m", FD_PSI_TOL), ("lost_err_max", loss_err),
                ("lost_tolerance", FD_LOSS_TOL)] + fields + [("max_water_drift", drift),
                                                             ("steps", int(s["step"][-1])), ("run_s", wall)]


# ------------------------------------------------------------- rain-infiltration-column

RI_TIMES = [600.0, 1200.0, 1800.0, 2400.0, 3000.0, 3600.0]  # s: 3 under the rain, 3 after it
RI_L = 0.4                          # m, the column above the drain (z = 0 .. 0.4 m)
RI_PSI0 = -1.0                      # m, the column's and the drain's initial head
RI_Q = 2e-5                         # m/s, the rain until 1800 s, then to 0 by 1860 s
RI_SCHEDULE = [[1800.0, RI_Q], [1860.0, 0.0]]
RI_DEPTH = 0.01                     # m, the top two layers the [[matrix_source]] feeds
RI_DX = 5e-3                        # m
RI_AREA = 0.02 * 0.02               # m^2, the column's section
RI_PSI_TOL = 0.01                   # m, the largest layer-mean error allowed
RI_GAIN_TOL = 0.02                  # relative error of the water the column gained


def study_rain_infiltration_column(T):
    study = "rain-infiltration-column"
    case = os.path.join(T.CASES, f"{study}.toml")
    rd, wall, _ = T.pf.run(study, "column", case, [])
    mat = fd_material()  # (the same sand as free-drainage-column)
    q = richards1d.held_head(RI_SCHEDULE)
    # the rain as pfsph gives it (spread over the top 1 cm), and through the top face: the
    # difference is what spreading it does
    z_ref, prof = richards1d.solve(mat, RI_L, RI_PSI0, 0.0, RI_TIMES, cells=400, dt_max=2.0, free_drainage=True,
                                   top_flux=q, flux_depth=RI_DEPTH, breaks=(1800.0, 1860.0))
    _, prof_face = richards1d.solve(mat, RI_L, RI_PSI0, 0.0, RI_TIMES, cells=400, dt_max=2.0, free_drainage=True,
                                    top_flux=q, breaks=(1800.0, 1860.0))
    dz_ref = RI_L / len(z_ref)
    W0_ref = float(mat.W(np.array([RI_PSI0]))[0]) * RI_L
    snaps = _pvd_snapshots(rd)

    def column(t):
        return _drained_column(T, snaps[t], RI_DX, RI_AREA)

    _, _, water0 = column(min(snaps))
    rows, psi_err, face_diff, gain_err, fields = [], 0.0, 0.0, 0.0, []
    fig, (a1, a2) = T.plt.subplots(1, 2, figsize=(11, 4.2))
    for t in RI_TIMES:
        near = min(snaps, key=lambda s: abs(s - t))
        if abs(near - t) > 1e-6 * t:
            raise T.RunError(f"{study}: no snapshot at t = {t} s (nearest {near} s)")
        zl, pl, water = column(near)
        ref = np.interp(zl, z_ref, prof[t])
        err = float(np.max(np.abs(pl - ref)))
        face_diff = max(face_diff, float(np.max(np.abs(np.interp(zl, z_ref, prof_face[t]) - ref))))
        gain, gain_ref = water - water0, float(np.sum(mat.W(prof[t]))) * dz_ref - W0_ref
        rel = gain / gain_ref - 1.0
        psi_err, gain_err = max(psi_err, err), max(gain_err, abs(rel))
        rows += [[t / 60, float(z), float(p), float(r)] for z, p, r in zip(zl, pl, ref)]
        fields += [(f"t{t / 60:g}min_psi_err_m", err), (f"t{t / 60:g}min_gain_m", gain),
                   (f"t{t / 60:g}min_gain_reference_m", gain_ref)]
        T.log(study, f"t = {t:g} s: layer psi within {err:.2e} m of the reference; the column gained {gain:.5g} m "
                     f"of water (reference {gain_ref:.5g} m, {100 * rel:+.3f} %)")
        a1.plot(pl, zl, "o", ms=3, label=f"pfsph {t / 60:g} min")
        a1.plot(prof[t], z_ref, "-", lw=1, color=a1.lines[-1].get_color())
        a2.plot(t / 60, gain * 1e3, "o", color="C0")
        a2.plot(t / 60, gain_ref * 1e3, "s", mfc="none", color="C1")
    a2.plot([], [], "o", color="C0", label="pfsph")
    a2.plot([], [], "s", mfc="none", color="C1", label="1-D reference")
    _axes(a1, "psi (m)", "z above the free-drainage boundary (m)", "psi(z): points pfsph, lines 1-D reference")
    _axes(a2, "t (min)", "water gained (mm)", "the column's water: rain in, drainage out")
    _save(T, fig, study)
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"), ["t_min", "z_m", "psi_m", "psi_reference_m"], rows)
    s = _series(rd)
    drift = float(np.max(np.abs(s["water_drift"])))
    # the water the source gave: the integral of its rate, q A over 30 min and half a minute
    given, want = float(s["water_source_in"][-1]), RI_Q * RI_AREA * (1800.0 + 30.0)
    given_err = abs(given / want - 1.0)
    T.log(study, f"the rain gave {given:.9g} m^3 (q A over 1830 s: {want:.9g}); spreading it over the top "
                 f"{RI_DEPTH * 100:g} cm instead of the face changes the reference's psi by up to {face_diff:.2e} m")
    ok = psi_err <= RI_PSI_TOL and gain_err <= RI_GAIN_TOL and drift < 1e-9 and given_err < 1e-9
    return ok, [("psi_err_max_m", psi_err), ("psi_tolerance_m", RI_PSI_TOL), ("gain_err_max", gain_err),
                ("gain_tolerance", RI_GAIN_TOL), ("given_m3", given), ("given_err", given_err),
                ("face_vs_spread_psi_m", face_diff)] + fields + [("max_water_drift", drift),
                                                                 ("steps", int(s["step"][-1])), ("run_s", wall)]

"""Chapter 6 studies of water moving between free surfaces and the porous matrix
(docs/validation.md §9-11), measured with `pfsph analyze infiltration` and `analyze front`:

- water-column-infiltration (6.3.3, Fig. 6.7-6.8): water ponded on sandstone; the water level
  and the infiltration against an independent 1-D Richards solution of the same problem
  (validation/richards1d.py, head held at psi = 0 at the surface while water is ponded);
- sandstone-block-flow (6.3.4, Fig. 6.9-6.10): water dripped onto the corner of a sandstone
  block; the outflow onset (published: 44 s simulated, 42 s measured) and outflow mass;
- fracture-permeable-walls (6.5, Table 6.2): rough fractures with impermeable and permeable
  walls at three injection rates; the arrival-time ratio t* = t_p / t_im and the difference
  in outflow ratio (Eq. 6.29).

Each `study_*` takes the validate.py context T (pf, log, write_csv, OUT, CASES, plt,
RunError) and returns (ok, fields) like the studies in validate.py.
"""
import csv
import json
import math
import os

import numpy as np

import richards1d

# ------------------------------------------------------------- water-column-infiltration

WC_TIMES = [3.0, 16.0, 30.0, 50.0, 100.0]   # s, the frames of Fig. 6.7
WC_CHECK_FROM = 16.0                          # s: from here on the infiltration is compared
WC_TOL = 0.10                                 # relative infiltration error allowed
WC_DEPTH = 0.048                              # m, the block (24 layers of 2 mm)
WC_PSI0 = -3.8                                # m, Chapter 6.3.2's fitted initial head


def _series(rd):
    rows = list(csv.DictReader(open(os.path.join(rd, "series.csv"))))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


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

    times = sorted(set([t for t in WC_TIMES if t <= t_ser[-1] + 1e-9] + [float(x["time"]) for x in snaps if x["time"] > 0]))
    ref = richards1d.infiltration(mat, WC_DEPTH, WC_PSI0, 0.0, times, cells=480, dt_max=0.25)
    coarse = richards1d.infiltration(mat, WC_DEPTH, WC_PSI0, 0.0, WC_TIMES, cells=240, dt_max=0.5)

    def ref_front(z, psi):
        wetz = z[mat.Se(psi) >= wet]
        return float(wetz.max() + 0.5 * (z[1] - z[0])) if len(wetz) else 0.0

    rows, fields, worst = [], [], 0.0
    by_time = {round(x["time"], 9): x for x in snaps}
    for t in times:
        snap = by_time.get(round(t, 9))
        if snap is None:
            continue
        i_sph = float(np.interp(t, t_ser, infil))
        i_ref, z, psi = ref[t]
        level_ref = level0 - i_ref
        rows.append([t, snap["level"], level_ref, i_sph, i_ref, snap["depth_mean"], ref_front(z, psi),
                     snap["saturation_mean"]])
    for t in WC_TIMES:
        r = next((row for row in rows if abs(row[0] - t) < 1e-9), None)
        if r is None:
            raise T.RunError(f"no snapshot at t = {t} s")
        rel = abs(r[3] - r[4]) / r[4]
        if t >= WC_CHECK_FROM:
            worst = max(worst, rel)
        fields += [(f"level_{t:g}s_mm", r[1] * 1e3), (f"level_ref_{t:g}s_mm", r[2] * 1e3),
                   (f"infiltration_err_{t:g}s", rel), (f"front_{t:g}s_mm", r[5] * 1e3),
                   (f"front_ref_{t:g}s_mm", r[6] * 1e3)]
        T.log(study, f"t = {t:5.1f} s: level {r[1] * 1e3:6.3f} mm (reference {r[2] * 1e3:6.3f}), infiltration "
                     f"{r[3] * 1e3:6.3f} mm vs {r[4] * 1e3:6.3f} mm ({100 * rel:5.1f} %), front {r[5] * 1e3:5.1f} "
                     f"mm vs {r[6] * 1e3:5.1f} mm")
    ref_unc = max(abs(ref[t][0] - coarse[t][0]) / ref[t][0] for t in WC_TIMES)
    T.write_csv(os.path.join(T.OUT, f"{study}.csv"),
                ["t_s", "level_m", "level_reference_m", "infiltration_m", "infiltration_reference_m",
                 "front_depth_m", "front_depth_reference_m", "saturation_mean"], rows)
    plt = T.plt
    arr = np.array(rows)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(arr[:, 0], arr[:, 1] * 1e3, "o", ms=3, label="pfsph: water above the surface / area")
    a1.plot(arr[:, 0], arr[:, 2] * 1e3, "-", label="1-D Richards reference: pond - infiltration")
    a1.set_xlabel("t (s)")
    a1.set_ylabel("water level above the sandstone (mm)")
    a1.set_title("Water-column infiltration (Ch. 6.3.3, Fig. 6.8)", fontsize=9)
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    a2.plot(arr[:, 0], arr[:, 5] * 1e3, "o", ms=3, label="pfsph: mean wetting-front depth")
    a2.plot(arr[:, 0], arr[:, 6] * 1e3, "-", label="reference")
    a2.set_xlabel("t (s)")
    a2.set_ylabel(f"infiltration depth, Se >= {wet:.2f} (mm)")
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(T.OUT, f"{study}.png"), dpi=120)
    plt.close(fig)
    drift = float(np.max(np.abs(s["water_drift"])))
    ok = worst <= WC_TOL and drift < 1e-9
    fields = [("infiltration_err_max", worst), ("tolerance", WC_TOL), ("compared_from_s", WC_CHECK_FROM),
              ("pond_mm", level0 * 1e3)] + fields
    fields += [("reference_uncertainty", ref_unc), ("max_water_drift", drift),
               ("particles", int(s["n_fluid"][0] + s["n_solid"][0])), ("steps", int(s["step"][-1])), ("run_s", wall)]
    return ok, fields

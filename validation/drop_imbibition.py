"""Study `drop-imbibition` (Chapter 6.3.2, Fig. 6.4): a 1.8 mm water droplet released above a
slice of Seeberger sandstone imbibes into it; s_sf ramps with Eq. 6.27 (in the case file,
validation/cases/drop-imbibition.toml). Measured, from the run's series.csv and snapshots:

- absorption time: the first output time at which the water in fluid particles
  (series.csv `water_fluid`) is at most ABSORBED_FRACTION (1 %) of its initial value; also
  the time the last fluid particle is gone (n_fluid = 0), reported as `last_particle_s` (the
  case's time.stop_when_no_fluid ends the run at that step, its last series row);
- contact diameter over time: the fluid particles in the lowest layer band (y below the lowest
  fluid particle + dx, counted only while that particle is within 2 dx of the surface y = 0),
  diameter = mean of their x and z extents + dx (one particle's width); also the
  area-equivalent sqrt(4 N dx^2 / pi);
- the droplet height H (highest fluid particle + dx/2) and the spherical-cap angle
  2 atan(2 H / d);
- the water balance drift (series.csv `water_drift`).

PASS: absorption time within 15 % of the experiment's 2.676 s, median contact diameter over
the pinned phase (0.4 s to 80 % of the absorption time) within 15 % of 3.9 mm, and
|drift| < 1e-9. A run shorter than the absorption (VALIDATE_DROP_END_S, below) cannot pass:
it reports absorption_time_s=not_reached with the remaining fluid fraction and an
extrapolation from the last 20 % of the run.

Environment: VALIDATE_DROP_END_S=<s> shortens the run (`--set time.end=<s>`), for a quick look.
"""
import csv
import math
import os

import numpy as np

DX = 2.0e-4
ABSORBED_FRACTION = 0.01
T_PUBLISHED = 2.676        # s, experiment (Ch. 6.3.2)
T_SIM_PUBLISHED = 2.588    # s, the thesis's simulation
D_PUBLISHED = 3.9e-3       # m, pinned contact diameter
TOLERANCE = 0.15
PINNED_FROM = 0.4          # s, t_eq of the text


def contact_geometry(d):
    """(contact diameter by extent, by area, droplet height, n in contact) of one snapshot's
    arrays, or None when no fluid touches the surface."""
    fluid = d["type"] == 0
    pos = d["Points"][fluid]
    if len(pos) == 0:
        return None
    y = pos[:, 1]
    ymin = float(y.min())
    if ymin > 2 * DX:
        return None
    band = pos[y < ymin + DX]
    ext = 0.5 * ((band[:, 0].max() - band[:, 0].min()) + (band[:, 2].max() - band[:, 2].min())) + DX
    area = math.sqrt(4 * len(band) * DX * DX / math.pi)
    height = float(y.max()) + 0.5 * DX
    return float(ext), area, height, len(band)


def study(pf, h, read_vtu, snapshots, write_csv, log, out_dir, cases_dir, plt):
    name = "drop-imbibition"
    case = os.path.join(cases_dir, f"{name}.toml")
    sets = []
    end = os.environ.get("VALIDATE_DROP_END_S")
    if end:
        sets.append(f"time.end={float(end)!r}")
        log(name, f"VALIDATE_DROP_END_S: run shortened to {float(end)} s")
    rd, wall, _ = pf.run(name, "drop", case, sets)
    series = list(csv.DictReader(open(os.path.join(rd, "series.csv"))))
    t = np.array([float(r["time"]) for r in series])
    wf = np.array([float(r["water_fluid"]) for r in series])
    nf = np.array([float(r["n_fluid"]) for r in series])
    wm = np.array([float(r["water_matrix"]) for r in series])
    drift = float(np.max(np.abs([float(r["water_drift"]) for r in series])))
    # The free water left, as a fraction of the water that stayed: the fluid's and the carried
    # remainder's over the initial water less what left the domain (escape = "remove" flings
    # a few particles off; counted as absorbed, their water would shorten the time).
    wr = np.array([float(r["water_removed"]) for r in series])
    wc = np.array([float(r.get("water_carried") or 0.0) for r in series])
    escaped = int(float(series[-1].get("escaped") or 0))
    w0 = wf[0]
    frac = (wf + wc) / (w0 - wr)
    hit = np.nonzero(frac <= ABSORBED_FRACTION)[0]
    absorption = float(t[hit[0]]) if len(hit) else None
    gone = np.nonzero(nf == 0)[0]
    last_particle = float(t[gone[0]]) if len(gone) else None

    import json
    sched = json.load(open(os.path.join(rd, "run.json")))["case"]["material"][0].get("s_sf_schedule", [])

    def s_sf(tt):
        if not sched:
            return 0.0
        ts, vs = zip(*sched)
        return float(np.interp(tt, ts, vs))

    rows, pinned = [], []
    for ts, snap in snapshots(rd):
        d = read_vtu(snap)
        g = contact_geometry(d)
        k = int(np.argmin(np.abs(t - ts)))
        n_fluid = int(np.sum(d["type"] == 0))
        if g is None:
            rows.append([ts, n_fluid, float(frac[k]), float(wm[k]), "", "", "", "", s_sf(ts)])
            continue
        ext, area, height, n_band = g
        angle = math.degrees(2 * math.atan(2 * height / ext))
        rows.append([ts, n_fluid, float(frac[k]), float(wm[k]), ext * 1e3, area * 1e3, height * 1e3, angle, s_sf(ts)])
        t_hi = 0.8 * (absorption if absorption else t[-1])
        if PINNED_FROM <= ts <= t_hi:
            pinned.append(ext)
    write_csv(os.path.join(out_dir, f"{name}.csv"),
              ["t_s", "n_fluid", "fluid_water_fraction", "matrix_water_m3", "contact_diameter_mm",
               "contact_diameter_area_mm", "height_mm", "cap_angle_deg", "s_sf_N"], rows)

    fig, ax = plt.subplots(2, 1, figsize=(6, 7), sharex=True)
    ax[0].plot(t, frac, "-", label="pfsph: water in fluid particles / initial")
    ax[0].axvline(T_PUBLISHED, color="k", ls="--", lw=1, label="experiment: absorbed at 2.676 s")
    ax[0].axvline(T_SIM_PUBLISHED, color="grey", ls=":", lw=1, label="thesis simulation: 2.588 s")
    ax[0].set_ylabel("fluid water fraction")
    ax[0].legend(fontsize=7)
    ax[0].grid(alpha=0.3)
    td = [r[0] for r in rows if r[4] != ""]
    ax[1].plot(td, [r[4] for r in rows if r[4] != ""], ".-", label="contact diameter (extent)")
    ax[1].plot(td, [r[5] for r in rows if r[5] != ""], ".", label="contact diameter (area)")
    ax[1].axhline(D_PUBLISHED * 1e3, color="k", ls="--", lw=1, label="experiment: 3.9 mm")
    ax[1].set_ylabel("mm")
    ax[1].set_xlabel("t (s)")
    ax[1].legend(fontsize=7)
    ax[1].grid(alpha=0.3)
    fig.suptitle("Drop imbibition into Seeberger sandstone (Ch. 6.3.2)")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f"{name}.png"), dpi=120)
    plt.close(fig)

    d_med = float(np.median(pinned)) if pinned else float("nan")
    fields = []
    if absorption is not None:
        err = abs(absorption - T_PUBLISHED) / T_PUBLISHED
        fields += [("absorption_time_s", absorption), ("error_pct", 100 * err)]
        ok_t = err <= TOLERANCE
    else:
        # Extrapolate the mean absorption rate of the last 20 % of the run.
        k0 = int(0.8 * (len(t) - 1))
        rate = (frac[k0] - frac[-1]) / max(t[-1] - t[k0], 1e-12)
        est = t[-1] + (frac[-1] - ABSORBED_FRACTION) / rate if rate > 0 else float("inf")
        fields += [("absorption_time_s", "not_reached"), ("run_end_s", float(t[-1])),
                   ("fluid_fraction_left", float(frac[-1])), ("absorption_extrapolated_s", float(est))]
        ok_t = False
    # pinned: the median near 3.9 mm and the diameter's range over the window within the
    # tolerance too (a receding contact line has the right median on its way down)
    d_range = (max(pinned) - min(pinned)) / D_PUBLISHED if pinned else float("nan")
    ok_d = bool(pinned) and abs(d_med - D_PUBLISHED) / D_PUBLISHED <= TOLERANCE and d_range <= TOLERANCE
    fields += [("published_s", T_PUBLISHED), ("thesis_sim_s", T_SIM_PUBLISHED),
               ("last_particle_s", last_particle if last_particle is not None else "not_reached"),
               ("contact_diameter_mm", d_med * 1e3), ("published_diameter_mm", D_PUBLISHED * 1e3),
               ("contact_diameter_min_mm", 1e3 * min(pinned) if pinned else float("nan")),
               ("contact_diameter_max_mm", 1e3 * max(pinned) if pinned else float("nan")),
               ("contact_diameter_range_rel", d_range), ("escaped_particles", escaped),
               ("escaped_water_fraction", float(wr[-1] / w0)),
               ("max_water_drift", drift), ("fluid_particles", int(nf[0])),
               ("solid_particles", int(float(series[0]["n_solid"]))),
               ("steps", int(float(series[-1]["step"]))), ("run_s", wall)]
    return ok_t and ok_d and drift < 1e-9, fields

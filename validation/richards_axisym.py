#!/usr/bin/env python3
"""Independent axisymmetric (r, z) reference for the drop-imbibition study (Chapter 6.3.2;
docs/validation.md section 8): how long the Richards model of spec §4 takes to draw a
droplet's volume into a sandstone slab through a wetted disc.

Written from the equations of spec §4, not from the SPH code, with the closures and the
storage W(psi) = Theta(psi) + rho g S_s G(psi) of validation/richards1d.py. The slab is a
cylinder of radius R_out (the equal-area circle of the simulated square slice) and depth D,
no flow through its side and bottom. Free water (psi = 0) is held on the top face inside
r < a, the droplet's contact disc; the rest of the top face is closed. Finite volumes on a
uniform cell-centred (r, z) grid, face conductivities the arithmetic (or, with --mean, the
harmonic) mean of the two cells' K_s k_r (the held face: K_s with k_r = 1 on the water side,
half a cell away), backward
Euler with the mass-conserving modified Picard iteration of Celia et al. (1990):

    V C^k (psi^{k+1} - psi^k)/dt + V (W(psi^k) - W^n)/dt = sum_faces T^k (H_nb^{k+1} - H^{k+1}),

H = psi + z, T = K_face area / distance. Uptake U(t) = sum V (W(psi) - W(psi0)).

    python3 validation/richards_axisym.py [--disc-diameter 3.9e-3] [--cell 5e-5] [--mean harmonic]

prints U(t) and the time at which U reaches the droplet's volume (1.8 mm radius: 24.4 uL).
"""
import argparse
import math
import os
import sys

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from richards1d import sandstone_material  # noqa: E402


def face_mean(ka, kb, mean):
    """The face conductivity from the two sides': "arithmetic" (the default) or "harmonic"."""
    if mean == "harmonic":
        s = ka + kb
        return np.where(s > 0, 2.0 * ka * kb / np.where(s > 0, s, 1.0), 0.0)
    return 0.5 * (ka + kb)


def disc_uptake(mat, R_out, depth, a, psi0, t_end, cell, dt_max=5e-3, tol=1e-10, every=0.01,
                mean="arithmetic"):
    """[(t, U)] every `every` s up to t_end: the water (m^3) taken up through the held disc
    r < a (rounded to whole cells) on top of a cylinder of radius R_out and depth `depth`.
    `mean`: the face conductivity, "arithmetic" or "harmonic" of the two cells' K_s k_r."""
    nr, nz = int(round(R_out / cell)), int(round(depth / cell))
    dr, dz = R_out / nr, depth / nz
    rf = np.arange(nr + 1) * dr                      # radial faces
    zc = (np.arange(nz) + 0.5) * dz                  # cell centres, z up, top face at `depth`
    ring = math.pi * (rf[1:] ** 2 - rf[:-1] ** 2)    # area of each ring (vertical faces)
    V = np.repeat(ring * dz, nz)                     # cell volumes, index i * nz + k
    n = nr * nz
    idx = np.arange(n).reshape(nr, nz)
    held = np.zeros(nr, bool)
    held[: int(round(a / dr))] = True                # rings under the disc
    # Face lists: (cell p, cell q, area/distance, z_q - z_p).
    rp, rq = idx[:-1, :].ravel(), idx[1:, :].ravel()
    r_geo = np.repeat(2 * math.pi * rf[1:-1] * dz / dr, nz)
    zp, zq = idx[:, :-1].ravel(), idx[:, 1:].ravel()
    z_geo = np.repeat(ring / dz, nz - 1)
    P = np.concatenate([rp, zp])
    Q = np.concatenate([rq, zq])
    geo = np.concatenate([r_geo, z_geo])
    dzq = np.concatenate([np.zeros(len(rp)), np.full(len(zp), dz)])
    top = idx[held, nz - 1]                          # cells under the held disc
    top_geo = ring[held] / (0.5 * dz)
    z_cell = np.tile(zc, nr)
    psi = np.full(n, float(psi0))
    W0 = float(mat.W(np.array([float(psi0)]))[0])
    out = [(0.0, 0.0)]
    t, dt = 0.0, 1e-5
    next_out = every
    while t < t_end - 1e-12:
        step = min(dt, next_out - t)
        W_old = mat.W(psi)
        p = psi.copy()
        for _ in range(100):
            K = mat.K_s * mat.kr(p)
            T = geo * face_mean(K[P], K[Q], mean)
            Tt = top_geo * face_mean(mat.K_s, K[top], mean)
            C = mat.capacity(p)
            diag = V * C / step
            diag = diag + np.bincount(P, T, n) + np.bincount(Q, T, n)
            diag[top] += Tt
            A = sp.coo_matrix((np.concatenate([diag, -T, -T]),
                               (np.concatenate([np.arange(n), P, Q]), np.concatenate([np.arange(n), Q, P]))),
                              shape=(n, n)).tocsc()
            rhs = V * C / step * p - V * (mat.W(p) - W_old) / step
            rhs += np.bincount(P, T * dzq, n) - np.bincount(Q, T * dzq, n)     # gravity: z_q - z_p
            rhs[top] += Tt * (0.0 + depth - z_cell[top])                        # held psi = 0 at z = depth
            new = spla.spsolve(A, rhs)
            change = float(np.max(np.abs(new - p)))
            p = new
            if change < tol * max(1.0, float(np.max(np.abs(p)))):
                break
        else:
            # No convergence in 100 iterations: retry the step with half of it.
            if step < 1e-9:
                raise RuntimeError(f"Picard did not converge at t = {t} s (dt = {step} s)")
            dt = 0.5 * step
            continue
        psi = p
        t += step
        if abs(t - next_out) < 1e-12:
            out.append((t, float(np.sum(V * (mat.W(psi) - W0)))))
            next_out += every
        dt = min(dt * 1.3, dt_max)
    return out


def time_to(series, volume):
    """The time at which the uptake reaches `volume` (linear interpolation), or None."""
    for (t0, u0), (t1, u1) in zip(series, series[1:]):
        if u1 >= volume:
            return t0 + (volume - u0) / (u1 - u0) * (t1 - t0)
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--disc-diameter", type=float, default=3.9e-3, help="m (published: 3.9 mm, pinned)")
    ap.add_argument("--slab", type=float, default=12e-3, help="side of the square slice, m")
    ap.add_argument("--depth", type=float, default=2.2e-3, help="m (11 sites of 0.2 mm)")
    ap.add_argument("--psi0", type=float, default=-3.8, help="initial head, m")
    ap.add_argument("--drop-radius", type=float, default=1.8e-3, help="m")
    ap.add_argument("--cell", type=float, default=5e-5, help="grid spacing, m")
    ap.add_argument("--t-end", type=float, default=4.0, help="s")
    ap.add_argument("--mean", choices=["arithmetic", "harmonic"], default="arithmetic",
                    help="face conductivity from the two cells' K_s k_r")
    args = ap.parse_args()
    mat = sandstone_material()
    R_out = args.slab / math.sqrt(math.pi)
    vol = 4.0 / 3.0 * math.pi * args.drop_radius ** 3
    s = disc_uptake(mat, R_out, args.depth, 0.5 * args.disc_diameter, args.psi0, args.t_end, args.cell,
                    mean=args.mean)
    print("t_s,uptake_uL,uptake_over_drop")
    for t, u in s[:: max(1, len(s) // 40)]:
        print(f"{t:.3f},{u * 1e9:.4f},{u / vol:.4f}")
    tt = time_to(s, vol)
    print(f"disc_diameter_mm={args.disc_diameter * 1e3:g} cell_mm={args.cell * 1e3:g} mean={args.mean} "
          f"drop_volume_uL={vol * 1e9:.3f} time_to_drop_volume_s={tt if tt is None else round(tt, 4)}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Independent 1-D reference solution of the Richards equation (validation study
"richards-column", Chapter 6.3.1; docs/validation.md).

Written from the equations of spec §4 (not from the SPH code): the mixed form

    dW/dt = d/dz [ K_s k_r(psi) (dpsi/dz + 1) ],   W(psi) = Theta(psi) + rho g S_s G(psi),
    dW/dpsi = C_m(psi) + rho g S_s Se(psi),         G(psi) = int_0^psi Se dpsi',

with van Genuchten-Mualem closures, z up. Finite volumes on a uniform cell-centred grid
over 0 <= z <= L, head held at psi_b at z = 0 (the bottom face), no flow through z = L;
face conductivities are arithmetic means of the neighbouring cells (the boundary face uses
the held head's conductivity and cell's mean, half a cell away). Backward Euler in time with
the modified Picard iteration of Celia, Bouloutas & Zarba (1990), which conserves W exactly:

    C^k (psi^{k+1} - psi^k) / dt + (W(psi^k) - W^n) / dt = div(K^k grad(psi^{k+1} + z)),

iterated until max |psi^{k+1} - psi^k| < tol. G is -asinh(alpha |psi|)/alpha for n = 2,
otherwise integrated by Gauss-Legendre quadrature.

    python3 validation/richards1d.py [--cells N] [--dt S] [--times 3600,21600,57600]

prints psi at z = 0, 0.25, ..., 2.0 m; the validation imports `solve`.
"""
import argparse
import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # small arrays: BLAS threads only spin

import numpy as np  # noqa: E402

RHO, G_ACC = 1000.0, 9.81


class Material:
    def __init__(self, theta_s, theta_r, alpha, n, K_s, S_s):
        self.theta_s, self.theta_r, self.alpha, self.n = theta_s, theta_r, alpha, n
        self.m = 1.0 - 1.0 / n
        self.K_s = K_s
        self.rho_g_Ss = RHO * G_ACC * S_s
        self.gl_x, self.gl_w = np.polynomial.legendre.leggauss(200)

    def Se(self, psi):
        psi = np.asarray(psi, float)
        out = np.ones_like(psi)
        neg = psi < 0
        out[neg] = (1.0 + np.abs(self.alpha * psi[neg]) ** self.n) ** (-self.m)
        return out

    def kr(self, psi):
        se = self.Se(psi)
        return np.sqrt(se) * (1.0 - (1.0 - se ** (1.0 / self.m)) ** self.m) ** 2

    def Cm(self, psi):
        psi = np.asarray(psi, float)
        se = self.Se(psi)
        s1m = se ** (1.0 / self.m)
        c = self.alpha * self.m / (1 - self.m) * (self.theta_s - self.theta_r) * s1m * (1 - s1m) ** self.m
        return np.where(psi < 0, c, 0.0)

    def G(self, psi):
        """int_0^psi Se: closed form for n = 2 (-asinh(alpha |psi|)/alpha), otherwise
        psi * int_0^1 Se(psi t) dt by 200-point Gauss-Legendre."""
        psi = np.asarray(psi, float)
        if self.n == 2.0:
            neg = np.minimum(psi, 0.0)
            return -np.arcsinh(self.alpha * -neg) / self.alpha + np.maximum(psi, 0.0)
        t = 0.5 * (self.gl_x + 1.0)
        w = 0.5 * self.gl_w
        neg = np.minimum(psi, 0.0)
        vals = self.Se(neg[..., None] * t) @ w
        return neg * vals + np.maximum(psi, 0.0)

    def W(self, psi):
        return self.theta_r + (self.theta_s - self.theta_r) * self.Se(psi) + self.rho_g_Ss * self.G(psi)

    def capacity(self, psi):
        return self.Cm(psi) + self.rho_g_Ss * self.Se(psi)


def _thomas(a, b, c, d):
    """Tridiagonal solve: a sub-, b main, c super-diagonal."""
    n = len(b)
    cp, dp = np.empty(n), np.empty(n)
    cp[0], dp[0] = c[0] / b[0], d[0] / b[0]
    for i in range(1, n):
        den = b[i] - a[i] * cp[i - 1]
        cp[i] = c[i] / den if i < n - 1 else 0.0
        dp[i] = (d[i] - a[i] * dp[i - 1]) / den
    x = np.empty(n)
    x[-1] = dp[-1]
    for i in range(n - 2, -1, -1):
        x[i] = dp[i] - cp[i] * x[i + 1]
    return x


def solve(mat, L, psi0, psi_b, times, cells=800, dt_max=10.0, tol=1e-10, held_on_top=False,
          free_drainage=False, drained=None, top_flux=None, flux_depth=0.0, breaks=()):
    """psi profiles at `times` (s): returns (z_centres, {t: psi array}). The step grows
    from 0.01 s to dt_max and lands exactly on every requested time. z runs from the held
    face into the medium: up (gravity along -z, the column of Chapter 6.3.1), or with
    held_on_top down from a held top face (infiltration from above, Chapter 6.3.3), where the
    elevation is -z and the gravity term changes sign. psi_b is a number or a function of
    time (a water table that moves, e.g. `held_head(points)`), taken at each step's end.
    free_drainage: the bottom face lets water out at the unit gradient (dpsi/dz = 0 there,
    the flux K(psi) of the lowest cell) instead of holding psi_b (ignored); `drained`, a
    dict, then gets {t: the water per unit area out through it since t = 0, m} at `times`.
    top_flux: a prescribed flux q(t) (m/s, a number or a function of t; > 0 into the
    column: rain) through the top face z = L instead of no flow; with flux_depth > 0 it is
    given as a source spread evenly over the cells within flux_depth of the top (pfsph's
    [[matrix_source]] on the top layers) rather than through the face. Each step takes the
    mean of q over it, 0.5 (q(t) + q(t + dt)), exact for a q linear over the step: pass
    the times where q changes slope as `breaks`, which the steps then land on."""
    g_sign = -1.0 if held_on_top else 1.0
    psi_b_at = boundary_function(psi_b)
    q_at = boundary_function(top_flux) if top_flux is not None else (lambda _t: 0.0)
    try:
        from scipy.linalg import solve_banded
    except ImportError:  # pragma: no cover
        solve_banded = None
    dz = L / cells
    z = (np.arange(cells) + 0.5) * dz
    psi = np.full(cells, float(psi0))
    out = {}
    out_flux = 0.0  # free drainage: water out through the bottom face, m
    t, dt = 0.0, min(0.01, dt_max)
    targets = sorted(set(times) | {b for b in breaks if 0 < b < max(times)})
    outputs = set(times)
    # the top source: over the top face (flux_depth 0), or the cells whose centres lie within
    # flux_depth of the top, each its share by width
    top_cells = np.zeros(cells)
    if flux_depth > 0:
        inside = z > L - flux_depth
        top_cells[inside] = 1.0 / (np.count_nonzero(inside) * dz)
    else:
        top_cells[-1] = 1.0 / dz
    while targets:
        step = min(dt, targets[0] - t)
        q_mean = 0.5 * (q_at(t) + q_at(t + step))  # m/s into the column over this step
        pb = psi_b_at(t + step)  # (backward Euler: the boundary at the new time)
        K_b = mat.K_s * float(mat.kr(np.array([pb]))[0]) if not free_drainage else 0.0
        W_old = mat.W(psi)
        p = psi.copy()
        for it in range(200):
            K = mat.K_s * mat.kr(p)
            Kf = 0.5 * (K[1:] + K[:-1])           # interior faces i+1/2
            # bottom face, distance dz/2 to the held head; free drainage: no head difference
            # across it, its flux the lowest cell's K (lagged one Picard iteration)
            Kb = 0.5 * (K[0] + K_b) if not free_drainage else K[0]
            C = mat.capacity(p)
            # rows: C/dt psi_i - [Kf_up (psi_{i+1} - psi_i) - Kf_dn (psi_i - psi_{i-1})]/dz^2
            #       = C/dt p_i - (W(p) - W_old)/dt + (Kf_up - Kf_dn)/dz   (gravity)
            up = np.append(Kf, 0.0) / dz ** 2       # no flow at the top face
            dn = np.insert(Kf, 0, 0.0) / dz ** 2
            dn_b = np.zeros(cells)
            dn_b[0] = Kb / (0.5 * dz) / dz if not free_drainage else 0.0
            main = C / step + up + dn + dn_b
            sub = -dn
            sup = -up
            grav = g_sign * (np.append(Kf, 0.0) - np.insert(Kf, 0, Kb)) / dz
            rhs = C / step * p - (mat.W(p) - W_old) / step + grav + q_mean * top_cells
            rhs[0] += dn_b[0] * pb
            if solve_banded is not None:
                ab = np.zeros((3, cells))
                ab[0, 1:] = sup[:-1]
                ab[1] = main
                ab[2, :-1] = sub[1:]
                new = solve_banded((1, 1), ab, rhs)
            else:
                new = _thomas(sub, main, sup, rhs)
            change = np.max(np.abs(new - p))
            p = new
            if change < tol:
                break
        else:
            raise RuntimeError(f"Picard did not converge at t = {t} s (dt = {step} s)")
        psi = p
        if free_drainage:
            out_flux += step * mat.K_s * float(mat.kr(p[:1])[0])  # (the converged iterate's Kb)
        t += step
        if abs(t - targets[0]) < 1e-9 * max(1.0, t):
            if targets[0] in outputs:
                if drained is not None:
                    drained[targets[0]] = out_flux
                out[targets[0]] = psi.copy()
            targets.pop(0)
        dt = min(dt * 1.2, dt_max)
    return z, out


def boundary_function(psi_b):
    """A held head given as a number or as a function of t, as a function of t."""
    return psi_b if callable(psi_b) else (lambda _t, v=float(psi_b): v)


def held_head(points):
    """psi_b(t) through [[t0, psi0], [t1, psi1], ...]: linear between the points, the first
    value before them and the last after (pfsph's { schedule = ... }, docs/case-format.md)."""
    ts = np.array([p[0] for p in points], float)
    vs = np.array([p[1] for p in points], float)
    return lambda t: float(np.interp(t, ts, vs))


def infiltration(mat, L, psi0, psi_top, times, cells=800, dt_max=1.0):
    """Cumulative infiltration through a held top face into a column of depth L with a
    no-flow bottom (Chapter 6.3.3): returns {t: (I, depth profile z, psi)} with
    I = int_0^L (W(psi) - W(psi0)) dz, the water per unit area taken in (m)."""
    z, prof = solve(mat, L, psi0, psi_top, times, cells, dt_max, held_on_top=True)
    dz = L / cells
    W0 = float(mat.W(np.array([float(psi0)]))[0])
    return {t: (float(np.sum(mat.W(p) - W0) * dz), z, p) for t, p in prof.items()}


def sandstone_material():
    """Seeberger sandstone (Chapter 6.3.2, spec §5); Theta_r not printed: 0."""
    return Material(theta_s=0.186, theta_r=0.0, alpha=1.0, n=2.0, K_s=6.39e-6, S_s=3.09e-6)


def column_material():
    """Chapter 6.3.1 / spec §5."""
    return Material(theta_s=0.25, theta_r=0.0, alpha=1.0, n=2.0, K_s=1e-4, S_s=7.5e-5)


def sample(z, psi, z_at, psi_b):
    """psi at heights z_at by linear interpolation between the cell centres, the held head at
    z = 0 and, at the no-flow top face z = L, psi_N - (L - z_N) (dH/dz = 0 there)."""
    L = z[-1] + (z[-1] - z[-2]) / 2
    zz = np.concatenate([[0.0], z, [L]])
    pp = np.concatenate([[psi_b], psi, [psi[-1] - (L - z[-1])]])
    return np.interp(z_at, zz, pp)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cells", type=int, default=800)
    ap.add_argument("--dt", type=float, default=10.0, help="largest time step, s")
    ap.add_argument("--times", default="3600,21600,57600", help="output times, s")
    ap.add_argument("--length", type=float, default=2.0)
    args = ap.parse_args()
    times = [float(s) for s in args.times.split(",")]
    z, prof = solve(column_material(), args.length, -2.0, -0.5, times, args.cells, args.dt)
    zs = np.linspace(0, 2.0, 9)
    print("t_h," + ",".join(f"z={v:.2f}" for v in zs))
    for t in times:
        print(f"{t / 3600:g}," + ",".join(f"{v:.6f}" for v in sample(z, prof[t], zs, -0.5)))


if __name__ == "__main__":
    main()

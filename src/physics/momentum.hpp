#pragma once
// Momentum equation of a fluid particle (spec §3): pressure gradient, Morris viscosity with
// the extrapolated velocity vbar, and the pairwise force, summed over fluid and solid j != i:
//   dv_i/dt = - sum_j m (P_i/rho_i^2 + P_j/rho_j^2) dW/dr e_ij
//             + 2 mu sum_j m vbar_ij / (rho_i rho_j r_ij) dW/dr
//             + (1/m) sum_j s_ij (A W~(r,h/2) + B W~(r,h)) e_ij          (+ g, added outside)
// Every term is antisymmetric in (i, j) to the last bit (float sums and products are
// commutative), so total momentum is conserved to round-off.
#include <cmath>
#include <cstdint>

#include "physics/kernels.hpp"
#include "physics/pairwise_force.hpp"

namespace pfsph {

// Per-particle inputs of the force pass, read for partners j.
struct MomentumFields {
  const float* inv_rho;                // 1/rho (a product in the pair loop, not a division)
  const float* p_over_rho2;            // P/rho^2
  const float *vbx, *vby, *vbz;        // extrapolated velocity
  const float* strength;               // pairwise-force strength s_ij of each partner j (N):
                                       // s_ff for fluid, the material's s_sf for solid
};

struct MomentumEquation {
  WendlandC2 W;
  PairwiseForce pf;
  double mass = 0;              // kg
  double mu = 0;                // Pa s

  // The pair function for one particle i (see core/pair_loop.hpp): c = acceleration terms.
  // It reads kFields per-partner fields (`fields`), by index j or, for sum_pairs_packed,
  // as values gathered beforehand: the same arithmetic either way.
  struct Pair {
    const MomentumEquation* eq;
    MomentumFields f;
    float pri, inv_rhoi, vxi, vyi, vzi;
    float m, visc, inv_m;
    static constexpr int kFields = 6;
    const float* fields[kFields];  // P/rho^2, s_ij, 1/rho, vbar (x, y, z)
    void operator()(std::size_t j, float dx, float dy, float dz, float r2, float (&c)[3]) const {
      const float v[kFields] = {f.p_over_rho2[j], f.strength[j], f.inv_rho[j],
                                f.vbx[j], f.vby[j], f.vbz[j]};
      packed(v, dx, dy, dz, r2, c);
    }
    void packed(const float (&v)[kFields], float dx, float dy, float dz, float r2,
                float (&c)[3]) const {
      const float r = std::sqrt(r2);
      const float inv_r = 1.0f / r;
      const float dW_r = eq->W.dWdr_over_r(r);  // dW/dr / r
      const float radial = -m * (pri + v[0]) * dW_r +
                           v[1] * eq->pf.shape(r) * (inv_m * inv_r);
      const float vfac = visc * dW_r * (inv_rhoi * v[2]);
      c[0] = radial * dx + vfac * (vxi - v[3]);
      c[1] = radial * dy + vfac * (vyi - v[4]);
      c[2] = radial * dz + vfac * (vzi - v[5]);
    }
  };
  Pair pair(std::size_t i, const MomentumFields& f) const {
    return {this, f, f.p_over_rho2[i], f.inv_rho[i], f.vbx[i], f.vby[i], f.vbz[i],
            float(mass), float(2.0 * mu * mass), float(1.0 / mass),
            {f.p_over_rho2, f.strength, f.inv_rho, f.vbx, f.vby, f.vbz}};
  }
};

}  // namespace pfsph

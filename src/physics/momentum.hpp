#pragma once
// Momentum equation of a fluid particle (spec §3): pressure gradient, Morris viscosity with
// the extrapolated velocity vbar, and the pairwise force, summed over fluid and solid j != i:
//   dv_i/dt = - sum_j m (P_i/rho_i^2 + P_j/rho_j^2) dW/dr e_ij
//             + 2 mu sum_j m vbar_ij / (rho_i rho_j r_ij) dW/dr
//             + (1/m) sum_j s_ij (A W~(r,h/2) + B W~(r,h)) e_ij          (+ g, added outside)
// Every term is antisymmetric in (i, j) to the last bit (float sums are commutative), so
// total momentum is conserved to round-off.
#include <cstdint>

#include "core/neighbours.hpp"
#include "physics/kernels.hpp"
#include "physics/pairwise_force.hpp"

namespace pfsph {

// Per-particle inputs of the force pass, read for partners j through nb.j.
struct MomentumFields {
  const double* rho;
  const float* p_over_rho2;         // P/rho^2
  const float *vbx, *vby, *vbz;     // extrapolated velocity
  const std::uint8_t* strength_class;  // 0 fluid, 1 + material for solids
};

struct MomentumEquation {
  WendlandC2 W;
  PairwiseForce pf;
  double mass = 0;             // kg
  double mu = 0;               // Pa s
  bool pairwise_force = true;
  float strength[64] = {};     // s_ij by partner class (N); [0] = s_ff
  static constexpr int kMaxClasses = 64;

  struct Result { double ax, ay, az; };

  Result eval(std::size_t i, const Neighbours& nb, const MomentumFields& f) const {
    const float pri = f.p_over_rho2[i];
    const float rhoi = float(f.rho[i]);
    const float vxi = f.vbx[i], vyi = f.vby[i], vzi = f.vbz[i];
    const float m = float(mass), visc = float(2.0 * mu * mass);
    const float inv_m = float(1.0 / mass);
    double ax = 0, ay = 0, az = 0;
    for (std::size_t k = 0; k < nb.n; ++k) {
      const std::uint32_t j = nb.j[k];
      const float r = nb.r[k];
      const float inv_r = 1.0f / r;
      const float dW = W.dWdr(r);
      // Pressure: scalar along e_ij.
      float radial = -m * (pri + f.p_over_rho2[j]) * dW * inv_r;
      if (pairwise_force) radial += strength[f.strength_class[j]] * pf.shape(r) * inv_m * inv_r;
      // Viscosity: along v_ij.
      const float vfac = visc * dW * inv_r / (rhoi * float(f.rho[j]));
      ax += radial * nb.dx[k] + vfac * (vxi - f.vbx[j]);
      ay += radial * nb.dy[k] + vfac * (vyi - f.vby[j]);
      az += radial * nb.dz[k] + vfac * (vzi - f.vbz[j]);
    }
    return {ax, ay, az};
  }
};

}  // namespace pfsph

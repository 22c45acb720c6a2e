#pragma once
// Density by summation (spec §3) and the proximity ratio of the wall treatment (spec §3,
// Chapter 5.2), which needs the same kernel sums:
//   rho_i = sum_j m_j W(r_ij,h)  (j over fluid and solid, including j = i)
//   phi_i = n_i^s / n_i,  n_i = sum_j W,  n_i^s = sum_{j fluid} W   (i fluid)
#include "core/neighbours.hpp"
#include "physics/kernels.hpp"

namespace pfsph {

struct DensitySummation {
  WendlandC2 W;
  double mass = 0;  // kg, equal for all particles (spec §1)

  struct Result { double rho; float proximity_ratio; };

  Result eval(const Neighbours& nb, const Kind* kind, bool i_is_fluid) const {
    double all = W.W0(), fluid = i_is_fluid ? W.W0() : 0.0;
    for (std::size_t k = 0; k < nb.n; ++k) {
      const float w = W.W(nb.r[k]);
      all += w;
      fluid += kind[nb.j[k]] == Kind::fluid ? w : 0.0f;
    }
    return {mass * all, float(fluid / all)};
  }
};

}  // namespace pfsph

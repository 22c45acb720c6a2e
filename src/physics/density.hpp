#pragma once
// Density by summation (spec §3) and the proximity ratio of the wall treatment (spec §3,
// Chapter 5.2), which needs the same kernel sums:
//   rho_i = sum_j m_j W(r_ij,h)  (j over fluid and solid, including j = i)
//   phi_i = n_i^s / n_i,  n_i = sum_j W,  n_i^s = sum_{j fluid} W   (i fluid)
// phi_i < 0.5 marks a particle that has penetrated a wall only where fluid surrounds it on its
// own side: for a lone particle, a rivulet's edge or a fingertip resting on a wall that side is
// partly empty, and phi_i falls below 0.5 with the particle still outside the wall. With
// physics.wall_penetration = "solid_density" the ratio is raised to 1 - n_i^w dx^3
// (n_i^w = n_i - n_i^s, the wall's number density; a full lattice has 1/dx^3), which is
// below 0.5 only past the wall's surface, where the wall fills half the kernel:
//   phi_i = max(n_i^s / n_i, 1 - n_i^w dx^3).
// Where fluid fills its side the two agree (n_i ~ 1/dx^3), so the push-back is the same.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/particles.hpp"
#include "physics/kernels.hpp"

namespace pfsph {

struct DensitySummation {
  WendlandC2 W;
  double mass = 0;  // kg, equal for all particles (spec §1)
  double wall_volume = 0;  // dx^3 with wall_penetration = "solid_density", else 0 (spec's phi)

  // Per-pair contributions: c[0] = W (all partners), c[1] = W for fluid partners.
  struct Pair {
    WendlandC2 W;
    const float* fluid_flag;  // 1 for fluid partners, 0 for solid (a float: SIMD-friendly)
    void operator()(std::size_t j, float, float, float, float r2, float (&c)[2]) const {
      const float w = W.W(std::sqrt(r2));
      c[0] = w;
      c[1] = w * fluid_flag[j];
    }
  };
  Pair pair(const float* fluid_flag) const { return {W, fluid_flag}; }

  struct Result { double rho; float proximity_ratio; };
  // From the pair sums (self term W(0) added here).
  Result finish(const double (&s)[2], bool i_is_fluid) const {
    const double all = s[0] + W.W0();
    const double fluid = s[1] + (i_is_fluid ? W.W0() : 0.0);
    double phi = fluid / all;
    if (wall_volume > 0) phi = std::max(phi, 1.0 - (all - fluid) * wall_volume);
    return {mass * all, float(phi)};
  }
};

}  // namespace pfsph

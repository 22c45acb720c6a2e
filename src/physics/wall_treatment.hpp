#pragma once
// No-slip / no-penetration on arbitrary walls (spec §3, Chapter 5.2). A fluid particle
// whose proximity ratio phi_i = n_i^s/n_i fell below 0.5 has penetrated a wall: its velocity
// is inverted and it is moved back along the fluid normal n_i = grad c_i / |grad c_i| by
//   d = omega dx (1 - phi_i / 0.5),
// with c_i = sum_{j fluid} (m/rho_j) W(r_ij, h); grad c points from the wall into the fluid.
//
// What happens to the velocity is a named choice (physics.wall_velocity):
//   invert       v -> -v, always (Chapter 5.2 as printed; the default);
//   approaching  v -> -v only while the particle still moves into the wall (v.n < 0), so a
//                particle that stays below phi = 0.5 for two steps (the push is small when
//                phi is near 0.5) is not turned back into the wall on the second;
//   reflect      v -> v - 2 (v.n) n while v.n < 0: only the normal part turns round, so
//                the wall stops penetration without sending fluid that slides along it back
//                upstream (no-slip is left to the viscous term with the wall's particles).
#include <cmath>

#include "core/neighbours.hpp"
#include "physics/kernels.hpp"
#include "physics/wall_rules.hpp"

namespace pfsph {

struct WallTreatment {
  WendlandC2 W;
  double mass = 0;
  double omega = 1.0;
  double dx = 0;
  WallVelocity velocity_rule = WallVelocity::invert;
  static constexpr float kThreshold = 0.5f;

  bool penetrated(float proximity_ratio) const { return proximity_ratio < kThreshold; }
  double push_distance(float proximity_ratio) const {
    return omega * dx * (1.0 - double(proximity_ratio) / kThreshold);
  }
  // The velocity of a penetrated particle after the correction; n is its unit normal (into the
  // fluid; zero when undefined, in which case approaching and reflect leave v alone).
  void new_velocity(double v[3], const double n[3]) const {
    const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    switch (velocity_rule) {
      case WallVelocity::invert:
        for (int a = 0; a < 3; ++a) v[a] = -v[a];
        break;
      case WallVelocity::approaching:
        if (vn < 0)
          for (int a = 0; a < 3; ++a) v[a] = -v[a];
        break;
      case WallVelocity::reflect:
        if (vn < 0)
          for (int a = 0; a < 3; ++a) v[a] -= 2 * vn * n[a];
        break;
    }
  }
  // Unit normal from fluid neighbours only (gather with Partners::fluid_only); zero vector if
  // undefined (isolated particle).
  void normal(const Neighbours& nb, const double* rho, double n[3]) const {
    double g[3] = {0, 0, 0};
    for (std::size_t k = 0; k < nb.n; ++k) {
      const double f = mass / rho[nb.j[k]] * W.dWdr(nb.r[k]) / nb.r[k];
      // grad_i W(|r_i - r_j|) = dW/dr e_ij; the sum points towards the fluid partners.
      g[0] += f * nb.dx[k]; g[1] += f * nb.dy[k]; g[2] += f * nb.dz[k];
    }
    // (each f < 0 and r_ij = r_i - r_j points away from partner j, so sum f r_ij points from i
    // towards the fluid partners: that is grad c)
    const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    for (int a = 0; a < 3; ++a) n[a] = len > 0 ? g[a] / len : 0.0;
  }
};

}  // namespace pfsph

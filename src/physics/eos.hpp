#pragma once
// Tait equation of state (spec §3): P = P0 ((rho/rho0)^gamma - 1), P0 = c^2 rho0 / gamma,
// optionally raised to a floor (fluid.pressure_floor): a few-particle drop, whose summation
// density is far below rho0, then feels no Tait tension (down to -P0) but only the pairwise
// force's cohesion.
#include <algorithm>
#include <cmath>

namespace pfsph {

struct TaitEOS {
  double rho0 = 1000, gamma = 7, P0 = 0;
  double floor = -1e300;  // Pa
  static TaitEOS make(double rho0, double c, double gamma, double floor = -1e300) {
    return {rho0, gamma, c * c * rho0 / gamma, floor};
  }
  double pressure(double rho) const { return std::max(tait(rho), floor); }
  double tait(double rho) const {
    // Integer gamma (3, 7: the dissertation's values) by multiplication: pow is slow and
    // not needed.
    const double s = rho / rho0;
    if (gamma == 7.0) { const double s2 = s * s; return P0 * (s2 * s2 * s2 * s - 1.0); }
    if (gamma == 3.0) return P0 * (s * s * s - 1.0);
    return P0 * (std::pow(s, gamma) - 1.0);
  }
};

}  // namespace pfsph

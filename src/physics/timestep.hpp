#pragma once
// Time-step constraints (spec §3, Chapter 3.2; h/3 is the conventional smoothing length):
//   dt <= 0.25 (h/3) / c
//   dt <= 0.25 min_i sqrt((h/3) / |a_i|)
//   dt <= min_i rho_i h^2 / (9 mu)
#include <algorithm>
#include <cmath>
#include <limits>

namespace pfsph {

struct TimeStepLimits {
  double h = 0, c = 0, mu = 0, safety = 1.0;

  double acoustic() const { return 0.25 * (h / 3.0) / c; }
  double force(double max_accel) const {
    return max_accel > 0 ? 0.25 * std::sqrt((h / 3.0) / max_accel)
                         : std::numeric_limits<double>::infinity();
  }
  double viscous(double min_rho) const {
    return mu > 0 ? min_rho * h * h / (9.0 * mu) : std::numeric_limits<double>::infinity();
  }
  double dt(double max_accel, double min_rho) const {
    return safety * std::min({acoustic(), force(max_accel), viscous(min_rho)});
  }
};

}  // namespace pfsph

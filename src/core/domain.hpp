#pragma once
// The simulation box: an axis-aligned region, periodic or closed per axis.
#include <cmath>

namespace pfsph {

struct Domain {
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
  bool periodic[3] = {false, false, false};

  double length(int a) const { return hi[a] - lo[a]; }
  // Map a coordinate into [lo, hi) on a periodic axis.
  double wrap(int a, double v) const {
    if (!periodic[a]) return v;
    const double L = length(a);
    v -= L * std::floor((v - lo[a]) / L);
    return v >= hi[a] ? v - L : v;
  }
};

}  // namespace pfsph

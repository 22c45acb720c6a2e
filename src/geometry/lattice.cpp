#include "geometry/lattice.hpp"

#include <algorithm>
#include <cmath>

namespace pfsph {

Lattice::Lattice(const CaseConfig& cfg) : lo(cfg.lo), dx(cfg.dx) {
  for (int a = 0; a < 3; ++a) {
    // Sites whose centre lies below hi; the epsilon keeps a site exactly at hi out and one
    // a rounding error below a whole number of spacings in.
    // (counted in double and held below 2^62 before the cast, which beyond int64 would be
    // undefined; the loader refuses a domain of more than 2^40 sites, the builder too)
    const double sites = std::floor((cfg.hi[a] - cfg.lo[a]) / dx + 0.5 - 1e-9);
    n[a] = sites < 4.6e18 ? static_cast<std::int64_t>(std::max(sites, 0.0)) : (std::int64_t(1) << 62);
    periodic[a] = cfg.periodic[a];
  }
}

std::pair<std::int64_t, std::int64_t> Lattice::range(int axis, double a, double b) const {
  auto first = static_cast<std::int64_t>(std::ceil((a - lo[axis]) / dx - 0.5)) - 1;
  auto last = static_cast<std::int64_t>(std::floor((b - lo[axis]) / dx - 0.5)) + 1;
  if (!periodic[axis]) {
    first = std::max<std::int64_t>(first, 0);
    last = std::min<std::int64_t>(last, n[axis] - 1);
  }
  return {first, last};
}

bool Lattice::wrap(std::int64_t idx[3]) const {
  for (int a = 0; a < 3; ++a) {
    if (periodic[a]) {
      idx[a] %= n[a];
      if (idx[a] < 0) idx[a] += n[a];
    } else if (idx[a] < 0 || idx[a] >= n[a]) {
      return false;
    }
  }
  return true;
}

}  // namespace pfsph

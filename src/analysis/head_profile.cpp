#include "analysis/head_profile.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace pfsph {

HeadProfile measure_head_profile(const HeadProfileFrame& f, const HeadProfileOptions& o) {
  if (!(o.dx > 0)) throw std::invalid_argument("head profile: dx must be positive");
  if (!f.position || !f.porous || !f.psi || !f.theta || !f.saturation)
    throw std::invalid_argument("head profile: position, porous, psi, theta and saturation are required");
  const std::size_t n = f.position->size();
  if (f.porous->size() != n || f.psi->size() != n || f.theta->size() != n || f.saturation->size() != n)
    throw std::invalid_argument("head profile: the per-particle arrays differ in length");
  auto elevation = [&](std::size_t i) { return o.up.sign * (*f.position)[i][o.up.axis]; };
  double origin = o.origin;
  if (!std::isfinite(origin)) {
    origin = INFINITY;
    for (std::size_t i = 0; i < n; ++i)
      if ((*f.porous)[i]) origin = std::min(origin, elevation(i));
  }
  // Sums per layer in index order (deterministic), the head's spread from its sum of squares
  // about the layer's first value (no cancellation for nearly uniform heads).
  struct Sums { std::size_t n = 0; double e = 0, psi0 = 0, dpsi = 0, dpsi2 = 0, theta = 0, se = 0; };
  std::map<long, Sums> by_layer;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(*f.porous)[i]) continue;
    const double e = elevation(i), psi = (*f.psi)[i];
    Sums& s = by_layer[std::lround((e - origin) / o.dx)];
    if (s.n == 0) s.psi0 = psi;
    ++s.n;
    s.e += e;
    s.dpsi += psi - s.psi0;
    s.dpsi2 += (psi - s.psi0) * (psi - s.psi0);
    s.theta += (*f.theta)[i];
    s.se += (*f.saturation)[i];
  }
  HeadProfile out;
  for (const auto& [k, s] : by_layer) {
    HeadLayer l;
    const double m = double(s.n);
    l.n = s.n;
    l.elevation = s.e / m;
    l.psi_mean = s.psi0 + s.dpsi / m;
    l.psi_sd = std::sqrt(std::max(0.0, s.dpsi2 / m - (s.dpsi / m) * (s.dpsi / m)));
    l.theta_mean = s.theta / m;
    l.saturation_mean = s.se / m;
    l.head_mean = l.psi_mean + l.elevation;
    out.layers.push_back(l);
  }
  for (std::size_t k = 0; k + 1 < out.layers.size(); ++k) {
    const HeadLayer &a = out.layers[k], &b = out.layers[k + 1];
    if (a.psi_mean >= 0 && b.psi_mean < 0) {
      out.water_table = a.elevation + (0 - a.psi_mean) * (b.elevation - a.elevation) / (b.psi_mean - a.psi_mean);
      break;
    }
  }
  return out;
}

}  // namespace pfsph

#include "analysis/velocity_bands.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pfsph {

std::vector<VelocityBand> velocity_bands(const std::vector<Vec3>& r, const std::vector<Vec3>& v,
                                         const VelocityBandsOptions& o) {
  if (o.axis < 0 || o.axis > 2) throw std::invalid_argument("axis must be x, y or z");
  if (o.side != -1 && o.side != 1) throw std::invalid_argument("side must be below or above");
  if (o.edges.size() < 2) throw std::invalid_argument("at least two band edges are needed");
  for (std::size_t k = 0; k + 1 < o.edges.size(); ++k)
    if (!(o.edges[k + 1] > o.edges[k]) || !(o.edges[k] >= 0))
      throw std::invalid_argument("band edges must be >= 0 and increasing");
  if (r.size() != v.size()) throw std::invalid_argument("positions and velocities differ in number");
  const std::size_t nb = o.edges.size() - 1;
  std::vector<VelocityBand> bands(nb);
  std::vector<double> away(nb, 0.0), across(nb, 0.0);  // sums
  for (std::size_t k = 0; k < nb; ++k) bands[k].near = o.edges[k], bands[k].far = o.edges[k + 1];
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double d = o.side * (r[i][o.axis] - o.plane);
    if (!(d >= o.edges.front() && d < o.edges.back())) continue;
    const std::size_t k =
        std::size_t(std::upper_bound(o.edges.begin(), o.edges.end(), d) - o.edges.begin()) - 1;
    const double va = v[i][o.axis];
    const double vt = std::hypot(v[i][(o.axis + 1) % 3], v[i][(o.axis + 2) % 3]);
    const double speed = norm(v[i]);
    VelocityBand& b = bands[k];
    ++b.n;
    away[k] += o.side * va;
    across[k] += vt;
    b.speed_max = std::max(b.speed_max, speed);
  }
  // (an empty band: nan, not 0, which would read as still liquid)
  for (std::size_t k = 0; k < nb; ++k) {
    bands[k].v_away = bands[k].n > 0 ? away[k] / double(bands[k].n) : std::nan("");
    bands[k].v_across = bands[k].n > 0 ? across[k] / double(bands[k].n) : std::nan("");
  }
  return bands;
}

}  // namespace pfsph

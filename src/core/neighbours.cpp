#include "core/neighbours.hpp"

#include <algorithm>

#include "core/pair_loop.hpp"

namespace pfsph {

std::size_t max_candidates(const CellGrid&) {
  return 4096;  // initial buffer; gather_neighbours grows it on demand
}

void gather_neighbours(const Particles& p, const CellGrid& g, std::size_t i, double radius,
                       Partners partners, Neighbours& nb) {
  CandidateRanges cr;
  find_candidate_ranges(p, g, i, cr, g.cut, partners);
  nb.n = 0;
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
  const float r2max = float(radius * radius);
  for (int r = 0; r < cr.n; ++r) {
    const std::uint32_t b = cr.begin[r], e = cr.end[r];
    if (nb.j.size() < nb.n + (e - b)) nb.reserve(2 * (nb.n + (e - b)));
    for (std::uint32_t j = b; j < e; ++j) {
      const float dx = float(xi - p.x[j]), dy = float(yi - p.y[j]), dz = float(zi - p.z[j]);
      const float r2 = dx * dx + dy * dy + dz * dz;
      if (!(r2 < r2max) || j == i) continue;
      const std::size_t n = nb.n++;
      nb.j[n] = j; nb.dx[n] = dx; nb.dy[n] = dy; nb.dz[n] = dz; nb.r[n] = std::sqrt(r2);
    }
  }
}

}  // namespace pfsph

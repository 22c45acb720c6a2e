#include "core/neighbours.hpp"

#include <algorithm>

namespace pfsph {

std::size_t max_candidates(const CellGrid& grid) {
  // Generous: the stencil volume times a dense packing bound, grown on demand anyway.
  return 4096;
}

namespace {
inline void gather_range(const Particles& p, std::size_t i, std::uint32_t b, std::uint32_t e,
                         float r2max, Partners partners, Neighbours& nb) {
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
  const double* __restrict X = p.x.data();
  const double* __restrict Y = p.y.data();
  const double* __restrict Z = p.z.data();
  std::size_t n = nb.n;
  if (nb.j.size() < n + (e - b)) nb.reserve(2 * (n + (e - b)));
  for (std::uint32_t j = b; j < e; ++j) {
    const float dx = float(xi - X[j]), dy = float(yi - Y[j]), dz = float(zi - Z[j]);
    const float r2 = dx * dx + dy * dy + dz * dz;
    // Branch-free append: always write, advance only for accepted partners.
    nb.j[n] = j; nb.dx[n] = dx; nb.dy[n] = dy; nb.dz[n] = dz; nb.r[n] = r2;
    bool ok = r2 < r2max && j != i;
    if (partners == Partners::fluid_only) ok = ok && p.kind[j] == Kind::fluid;
    n += ok;
  }
  nb.n = n;
}
}  // namespace

void gather_neighbours(const Particles& p, const CellGrid& g, std::size_t i, double radius,
                       Partners partners, Neighbours& nb) {
  nb.n = 0;
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
  const int cy = g.coord(1, yi), cz = g.coord(2, zi);
  // Prune cells with the search radius `cut` = h (1 + skin), not with `radius`: a particle
  // may have left its cell by up to half the skin since the grid was built.
  const double cs = g.cell_size, R = std::max(g.cut, radius), R2 = R * R;
  const float r2max = float(radius * radius);
  const int rc = g.reach;
  for (int dz = -rc; dz <= rc; ++dz) {
    const int z = cz + dz;
    if (z < 0 || z >= g.nc[2]) continue;
    // Distance from i to the slab of cell layer z along the z axis.
    const double zlo = g.origin[2] + z * cs, zhi = zlo + cs;
    const double ddz = zi < zlo ? zlo - zi : (zi > zhi ? zi - zhi : 0.0);
    if (ddz >= R) continue;
    for (int dy = -rc; dy <= rc; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= g.nc[1]) continue;
      const double ylo = g.origin[1] + y * cs, yhi = ylo + cs;
      const double ddy = yi < ylo ? ylo - yi : (yi > yhi ? yi - yhi : 0.0);
      const double d2 = ddy * ddy + ddz * ddz;
      if (d2 >= R2) continue;
      // Trim the x extent of this row to the sphere's chord.
      const double w = std::sqrt(R2 - d2);
      const int x0 = std::max(0, g.coord(0, xi - w)), x1 = std::min(g.nc[0] - 1, g.coord(0, xi + w));
      const std::uint32_t c0 = g.index(x0, y, z), c1 = g.index(x1, y, z) + 1;
      gather_range(p, i, g.local_start[c0], g.local_start[c1], r2max, partners, nb);
      if (!g.ghost_start.empty())
        gather_range(p, i, g.ghost_start[c0], g.ghost_start[c1], r2max, partners, nb);
    }
  }
  // Distances from squared distances, in one vectorisable pass.
  for (std::size_t k = 0; k < nb.n; ++k) nb.r[k] = std::sqrt(nb.r[k]);
}

}  // namespace pfsph

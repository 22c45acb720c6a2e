#include "core/cell_grid.hpp"

#include <algorithm>
#include <cmath>

namespace pfsph {

void CellGrid::define(const Domain& d, double cut_radius) {
  cut = cut_radius;
  for (int a = 0; a < 3; ++a) {
    origin[a] = d.lo[a] - cut;
    const double extent = d.length(a) + 2 * cut;
    // As many cells as fit with each at least cut/reach wide.
    nc[a] = std::max(1, int(std::floor(extent / (cut / reach[a]))));
    cell_size[a] = extent / nc[a];
  }
}

std::vector<std::uint32_t> sort_locals_by_cell(Particles& p, CellGrid& grid) {
  const std::size_t n = p.n_local, nc = grid.n_cells();
  std::vector<std::uint32_t> key(n);
  for (std::size_t i = 0; i < n; ++i)
    key[i] = (p.kind[i] == Kind::solid ? 0u : std::uint32_t(nc)) + grid.cell_of(p.x[i], p.y[i], p.z[i]);
  std::vector<std::uint32_t> count(2 * nc + 1, 0);
  for (auto k : key) ++count[k + 1];
  for (std::size_t c = 0; c < 2 * nc; ++c) count[c + 1] += count[c];
  grid.solid_start.assign(count.begin(), count.begin() + nc + 1);
  grid.fluid_start.assign(count.begin() + nc, count.end());
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[count[key[i]]++] = std::uint32_t(i);
  p.permute(order);
  return order;
}

}  // namespace pfsph

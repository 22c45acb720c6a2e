#include "core/cell_grid.hpp"

#include <algorithm>
#include <cmath>

namespace pfsph {

double CellGrid::cells_for(const Domain& d, double cut_radius) {
  const int reach_of[3] = {CellGrid{}.reach[0], CellGrid{}.reach[1], CellGrid{}.reach[2]};
  double n = 1;
  for (int a = 0; a < 3; ++a)
    n *= std::max(1.0, std::floor((d.length(a) + 2 * cut_radius) / (cut_radius / reach_of[a])));
  return n;
}

void CellGrid::define(const Domain& d, double cut_radius) {
  cut = cut_radius;
  solids_sorted = false;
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
  // The solids of the last sort kept: where they still lead the locals and only fluid
  // follows, they are in place, and the stable sort of the fluid alone puts it where the
  // whole sort would (after every solid, in the same order).
  std::size_t s = grid.solids_sorted && grid.solid_start.size() == nc + 1 ? grid.solid_start.back() : n + 1;
  for (std::size_t i = 0; s <= n && i < n; ++i)
    if ((p.kind[i] == Kind::solid) != (i < s)) s = n + 1;
  if (s <= n) {
    const std::size_t nf = n - s;
    std::vector<std::uint32_t> key(nf);
#pragma omp parallel for schedule(static) if (nf > 16384)
    for (long k = 0; k < long(nf); ++k)
      key[std::size_t(k)] = grid.cell_of(p.x[s + std::size_t(k)], p.y[s + std::size_t(k)], p.z[s + std::size_t(k)]);
    std::vector<std::uint32_t>& count = grid.sort_bins;
    count.assign(nc + 1, 0);
    for (auto k : key) ++count[k + 1];
    count[0] = std::uint32_t(s);
    for (std::size_t c = 0; c < nc; ++c) count[c + 1] += count[c];
    grid.fluid_start = count;
    std::vector<std::uint32_t> order(n);
    for (std::size_t i = 0; i < s; ++i) order[i] = std::uint32_t(i);
    for (std::size_t k = 0; k < nf; ++k) order[count[key[k]]++] = std::uint32_t(s + k);
    p.permute(order);
    return order;
  }
  std::vector<std::uint32_t> key(n);
#pragma omp parallel for schedule(static) if (n > 16384)
  for (long li = 0; li < long(n); ++li) {
    const std::size_t i = std::size_t(li);
    key[i] = (p.kind[i] == Kind::solid ? 0u : std::uint32_t(nc)) + grid.cell_of(p.x[i], p.y[i], p.z[i]);
  }
  std::vector<std::uint32_t>& count = grid.sort_bins;
  count.assign(2 * nc + 1, 0);
  for (auto k : key) ++count[k + 1];
  for (std::size_t c = 0; c < 2 * nc; ++c) count[c + 1] += count[c];
  grid.solid_start.assign(count.begin(), count.begin() + nc + 1);
  grid.fluid_start.assign(count.begin() + nc, count.end());
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[count[key[i]]++] = std::uint32_t(i);
  p.permute(order);
  grid.solids_sorted = true;
  ++grid.solid_generation;
  return order;
}

}  // namespace pfsph

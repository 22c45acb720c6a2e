#include "core/halo.hpp"

namespace pfsph {

void PeriodicHalo::build(Particles& p, const Domain& d, CellGrid& grid) {
  p.drop_ghosts();
  const std::size_t n = p.n_local;
  const double cut = grid.cut;
  struct Image { std::uint32_t src; double sx, sy, sz; std::uint32_t key; };  // key: kind, cell
  std::vector<Image> images;
  for (std::size_t i = 0; i < n; ++i) {
    const double r[3] = {p.x[i], p.y[i], p.z[i]};
    // Candidate shifts per axis: 0 plus +L near lo, -L near hi.
    double s[3][2];
    int ns[3];
    for (int a = 0; a < 3; ++a) {
      ns[a] = 0;
      if (!d.periodic[a]) continue;
      const double L = d.length(a);
      if (r[a] < d.lo[a] + cut) s[a][ns[a]++] = L;
      if (r[a] >= d.hi[a] - cut) s[a][ns[a]++] = -L;
    }
    if (ns[0] + ns[1] + ns[2] == 0) continue;
    for (int ix = -1; ix < ns[0]; ++ix)
      for (int iy = -1; iy < ns[1]; ++iy)
        for (int iz = -1; iz < ns[2]; ++iz) {
          if (ix < 0 && iy < 0 && iz < 0) continue;  // the particle itself
          const double sx = ix < 0 ? 0 : s[0][ix], sy = iy < 0 ? 0 : s[1][iy],
                       sz = iz < 0 ? 0 : s[2][iz];
          images.push_back({std::uint32_t(i), sx, sy, sz,
                            std::uint32_t(p.kind[i]) * std::uint32_t(grid.n_cells()) +
                                grid.cell_of(r[0] + sx, r[1] + sy, r[2] + sz)});
        }
  }
  // Counting sort of the images by (kind, cell) (stable: deterministic order).
  const std::size_t nc = grid.n_cells();
  std::vector<std::uint32_t> start(2 * nc + 1, 0);
  for (const auto& im : images) ++start[im.key + 1];
  for (std::size_t c = 0; c < 2 * nc; ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> slot(start.begin(), start.end() - 1);
  std::vector<std::uint32_t> sorted(images.size());
  for (std::size_t k = 0; k < images.size(); ++k) sorted[slot[images[k].key]++] = std::uint32_t(k);

  const std::size_t ng = images.size();
  {
    const std::size_t keep = p.n_local;
    p.resize(n + ng);
    p.n_local = keep;
  }
  p.ghost_source.resize(ng);
  shift_x_.resize(ng); shift_y_.resize(ng); shift_z_.resize(ng);
  for (std::size_t k = 0; k < ng; ++k) {
    const Image& im = images[sorted[k]];
    const std::size_t g = n + k;
    p.ghost_source[k] = im.src;
    shift_x_[k] = im.sx; shift_y_[k] = im.sy; shift_z_[k] = im.sz;
    p.kind[g] = p.kind[im.src];
    p.material[g] = p.material[im.src];
    p.id[g] = p.id[im.src];
  }
  update_positions(p);
  grid.ghost_fluid_start.resize(nc + 1);
  grid.ghost_solid_start.resize(nc + 1);
  for (std::size_t c = 0; c <= nc; ++c) {
    grid.ghost_fluid_start[c] = std::uint32_t(n + start[c]);
    grid.ghost_solid_start[c] = std::uint32_t(n + start[nc + c]);
  }
  if (ng == 0) { grid.ghost_fluid_start.clear(); grid.ghost_solid_start.clear(); }
}

void PeriodicHalo::restore(Particles& p, const std::vector<std::uint32_t>& sources,
                           const std::vector<double> (&shifts)[3]) {
  p.drop_ghosts();
  const std::size_t n = p.n_local, ng = sources.size();
  p.resize(n + ng);
  p.n_local = n;
  p.ghost_source = sources;
  shift_x_ = shifts[0]; shift_y_ = shifts[1]; shift_z_ = shifts[2];
  for (std::size_t k = 0; k < ng; ++k) {
    p.kind[n + k] = p.kind[sources[k]];
    p.material[n + k] = p.material[sources[k]];
    p.id[n + k] = p.id[sources[k]];
  }
  update_positions(p);
}

void PeriodicHalo::update_positions(Particles& p) const {
  const std::size_t n = p.n_local;
  for (std::size_t k = 0; k < p.ghost_source.size(); ++k) {
    const std::uint32_t s = p.ghost_source[k];
    p.x[n + k] = p.x[s] + shift_x_[k];
    p.y[n + k] = p.y[s] + shift_y_[k];
    p.z[n + k] = p.z[s] + shift_z_[k];
  }
}

}  // namespace pfsph

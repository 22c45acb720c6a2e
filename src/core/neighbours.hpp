#pragma once
// Neighbour gathering and the CPU loop driver (OpenMP). Physics code never sees OpenMP: it
// provides a functor f(i, const Neighbours&) and the driver calls it for every selected
// local particle with that particle's neighbours inside radius h, gathered into compact
// float buffers (relative positions r_ij = r_i - r_j and distances), so the physics loop
// over them is contiguous and vectorisable. Each particle's sums are formed by one thread
// in a fixed order: results do not depend on the thread count.
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/cell_grid.hpp"
#include "core/particles.hpp"

namespace pfsph {

struct Neighbours {
  std::size_t n = 0;
  std::vector<std::uint32_t> j;
  std::vector<float> dx, dy, dz, r;  // r_ij components (i minus j) and |r_ij|, m
  void reserve(std::size_t m) {
    if (j.size() >= m) return;
    j.resize(m); dx.resize(m); dy.resize(m); dz.resize(m); r.resize(m);
  }
};

enum class Partners { all, fluid_only };

// Gather the neighbours j != i of particle i within radius `radius` (<= grid.cut).
void gather_neighbours(const Particles& p, const CellGrid& grid, std::size_t i, double radius,
                       Partners partners, Neighbours& nb);

// Upper bound of candidates one gather can produce (for buffer sizing).
std::size_t max_candidates(const CellGrid& grid);

// Call f(i, nb) for each local particle i with select(i) true.
template <class Select, class F>
void for_each_particle_with_neighbours(const Particles& p, const CellGrid& grid, double radius,
                                       Partners partners, Select&& select, F&& f) {
  const std::size_t cap = max_candidates(grid);
  const long nc = long(grid.n_cells());
#pragma omp parallel
  {
    Neighbours nb;
    nb.reserve(cap);
#pragma omp for schedule(dynamic, 32)
    for (long c = 0; c < nc; ++c) {
      for (std::uint32_t i = grid.local_start[c]; i < grid.local_start[c + 1]; ++i) {
        if (!select(i)) continue;
        gather_neighbours(p, grid, i, radius, partners, nb);
        f(i, nb);
      }
    }
  }
}

// Parallel loop over local particles without neighbours.
template <class F>
void for_each_local(std::size_t n, F&& f) {
#pragma omp parallel for schedule(static)
  for (long i = 0; i < long(n); ++i) f(std::size_t(i));
}

}  // namespace pfsph

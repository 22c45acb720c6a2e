#pragma once
// Compact neighbour lists of single particles, for the rare passes that need an explicit
// list (wall-treatment normals, analysis): the partners j within a radius, with r_ij = r_i -
// r_j and |r_ij| in float. The per-step passes use the SIMD driver in core/pair_loop.hpp.
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/cell_grid.hpp"
#include "core/pair_loop.hpp"
#include "core/particles.hpp"

namespace pfsph {

struct Neighbours {
  std::size_t n = 0;
  std::vector<std::uint32_t> j;
  std::vector<float> dx, dy, dz, r;  // r_ij components (i minus j) and |r_ij|, m
  void reserve(std::size_t m) {
    if (j.size() >= m) return;
    // (j last: its size says all five hold m, also after a bad_alloc in between)
    dx.resize(m); dy.resize(m); dz.resize(m); r.resize(m); j.resize(m);
  }
};

// Gather the neighbours j != i of particle i within radius `radius` (<= grid.cut).
void gather_neighbours(const Particles& p, const CellGrid& grid, std::size_t i, double radius,
                       Partners partners, Neighbours& nb);

// Upper bound of candidates one gather can produce (for buffer sizing).
std::size_t max_candidates(const CellGrid& grid);

}  // namespace pfsph

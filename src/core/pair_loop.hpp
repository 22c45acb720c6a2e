#pragma once
// The CPU pair-loop driver (OpenMP + SIMD). For a particle i it visits the candidate
// partners j — contiguous index ranges of cell-sorted particles, one per row of cells
// (see CellGrid) — eight at a time, evaluates a physics term's per-pair function on each
// lane and accumulates N sums in fixed lanes. Pairs outside radius h (and j == i) are
// masked out. Because the lane a candidate lands in depends only on its place in its
// range, the sums do not depend on the thread count, memory alignment or schedule.
//
// A physics term provides   void operator()(std::uint32_t j, float dx, float dy, float dz,
//                                           float r2, float (&c)[N]) const
// filling its N contributions for one pair (r_ij = r_i - r_j = (dx, dy, dz)); the driver
// never sees the physics, the physics never sees OpenMP. A CUDA driver would call the same
// per-pair function from one thread per (i, j-chunk).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/cell_grid.hpp"
#include "core/particles.hpp"

namespace pfsph {

struct CandidateRanges {
  static constexpr int kMax = 128;
  int n = 0;
  std::uint32_t begin[kMax], end[kMax];
};

// Ranges of particles that can lie within grid.cut of particle i (rows of cells clipped to
// the sphere's chord; locals and ghosts separately).
inline void find_candidate_ranges(const Particles& p, const CellGrid& g, std::size_t i,
                                  CandidateRanges& cr) {
  cr.n = 0;
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
  const int cy = g.coord(1, yi), cz = g.coord(2, zi);
  const double R = g.cut, R2 = R * R;
  const bool ghosts = !g.ghost_start.empty();
  for (int dz = -g.reach[2]; dz <= g.reach[2]; ++dz) {
    const int z = cz + dz;
    if (z < 0 || z >= g.nc[2]) continue;
    const double zlo = g.origin[2] + z * g.cell_size[2], zhi = zlo + g.cell_size[2];
    const double ddz = zi < zlo ? zlo - zi : (zi > zhi ? zi - zhi : 0.0);
    if (ddz >= R) continue;
    for (int dy = -g.reach[1]; dy <= g.reach[1]; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= g.nc[1]) continue;
      const double ylo = g.origin[1] + y * g.cell_size[1], yhi = ylo + g.cell_size[1];
      const double ddy = yi < ylo ? ylo - yi : (yi > yhi ? yi - yhi : 0.0);
      const double d2 = ddy * ddy + ddz * ddz;
      if (d2 >= R2) continue;
      // The row of cells along x, clipped to the sphere's chord at this (y, z) distance.
      const double w = std::sqrt(R2 - d2);
      const int x0 = g.coord(0, xi - w), x1 = g.coord(0, xi + w);
      const std::uint32_t c0 = g.index(x0, y, z), c1 = g.index(x1, y, z) + 1;
      if (g.local_start[c0] < g.local_start[c1]) {
        cr.begin[cr.n] = g.local_start[c0];
        cr.end[cr.n++] = g.local_start[c1];
      }
      if (ghosts && g.ghost_start[c0] < g.ghost_start[c1]) {
        cr.begin[cr.n] = g.ghost_start[c0];
        cr.end[cr.n++] = g.ghost_start[c1];
      }
    }
  }
}

// Positions the pair loop reads: float copies relative to the grid origin (see
// Simulation::refresh_pair_positions), so a relative position costs one float subtraction.
// Float keeps |r_ij| to about 1e-7 of the domain size, and r_ij = -r_ji exactly.
struct PairPositions {
  const float *x, *y, *z;
};

// Sum a physics term over the partners of i within radius h. out[a] receives sum a.
template <int N, class Term>
inline void sum_pairs(const PairPositions& pos, std::size_t i, const CandidateRanges& cr, double h,
                      const Term& term, double (&out)[N]) {
  constexpr int L = 8;
  const float xi = pos.x[i], yi = pos.y[i], zi = pos.z[i];
  const float* __restrict X = pos.x;
  const float* __restrict Y = pos.y;
  const float* __restrict Z = pos.z;
  const float h2 = float(h * h);
  double acc[N][L] = {};
  // One candidate on lane l: contributions masked unless lo <= j < hi and 0 < r < h.
  auto lane = [&](std::size_t j, int l, std::size_t lo, std::size_t hi) {
    const float dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
    const float r2 = dx * dx + dy * dy + dz * dz;
    const bool in = (j >= lo) & (j < hi) & (r2 < h2) & (r2 > 0.0f);  // no short-circuit: SIMD
    const float r2_safe = in ? r2 : h2;   // keeps masked lanes finite
    const float keep = in ? 1.0f : 0.0f;  // multiply, not branch: stays a SIMD select
    float c[N];
    term(j, dx, dy, dz, r2_safe, c);
    for (int a = 0; a < N; ++a) acc[a][l] += double(keep * c[a]);
  };
  for (int r = 0; r < cr.n; ++r) {
    const std::uint32_t b = cr.begin[r], e = cr.end[r];
    if (e < std::uint32_t(L)) {  // tiny systems: no full window below e
      for (std::uint32_t j = b; j < e; ++j) lane(j, int(j - b) % L, b, e);
      continue;
    }
    for (std::uint32_t k = b; k < e; k += L) {
      // A window of L contiguous candidates [w, w + L): the chunk itself, or for the last,
      // partial chunk the L candidates ending at e with the already-visited lanes masked.
      // Contiguous loads vectorise; the lane of a candidate depends only on b and e.
      const std::uint32_t w = k + L <= e ? k : e - L;
#pragma omp simd
      for (int l = 0; l < L; ++l) lane(std::size_t(w) + l, l, k, e);
    }
  }
  for (int a = 0; a < N; ++a) {
    double s = 0;
    for (int l = 0; l < L; ++l) s += acc[a][l];
    out[a] = s;
  }
}

// Parallel loop over selected local particles: for each, find its candidates and call
// body(i, ranges). Particles are visited cell by cell (dynamic schedule: load balance).
template <class Select, class Body>
void for_each_particle(const Particles& p, const CellGrid& grid, Select&& select, Body&& body) {
  const long nc = long(grid.n_cells());
#pragma omp parallel
  {
    CandidateRanges cr;
#pragma omp for schedule(dynamic, 16)
    for (long c = 0; c < nc; ++c) {
      for (std::uint32_t i = grid.local_start[c]; i < grid.local_start[c + 1]; ++i) {
        if (!select(i)) continue;
        find_candidate_ranges(p, grid, i, cr);
        body(i, cr);
      }
    }
  }
}

}  // namespace pfsph

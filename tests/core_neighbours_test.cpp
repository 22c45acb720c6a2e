// Cell-list neighbour search with periodic ghosts against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "core/cell_grid.hpp"
#include "core/halo.hpp"
#include "core/neighbours.hpp"

using namespace pfsph;

namespace {
// Minimum-image distance on the periodic axes.
double min_image(double d, double L, bool periodic) {
  if (!periodic) return d;
  return d - L * std::round(d / L);
}

void check_against_brute_force(bool px, bool py, bool pz) {
  Domain dom;
  for (int a = 0; a < 3; ++a) { dom.lo[a] = -0.5; dom.hi[a] = 1.5 + 0.25 * a; }
  dom.periodic[0] = px; dom.periodic[1] = py; dom.periodic[2] = pz;
  Particles p;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 3000; ++i)
    p.add(i % 3 ? Kind::fluid : Kind::solid, dom.lo[0] + u(rng) * dom.length(0),
          dom.lo[1] + u(rng) * dom.length(1), dom.lo[2] + u(rng) * dom.length(2));
  const double h = 0.23;
  CellGrid g;
  g.define(dom, h * 1.1);
  sort_locals_by_cell(p, g);
  PeriodicHalo halo;
  halo.build(p, dom, g);
  const std::size_t n = p.n_local;
  Neighbours nb;
  nb.reserve(max_candidates(g));
  for (std::size_t i = 0; i < n; i += 7) {
    for (Partners which : {Partners::all, Partners::fluid_only, Partners::solid_only}) {
      gather_neighbours(p, g, i, h, which, nb);
      std::multiset<std::uint64_t> got, want;
      for (std::size_t k = 0; k < nb.n; ++k) {
        got.insert(p.id[nb.j[k]]);
        ASSERT_NEAR(nb.r[k], std::sqrt(nb.dx[k] * nb.dx[k] + nb.dy[k] * nb.dy[k] + nb.dz[k] * nb.dz[k]), 1e-6);
      }
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        if (which == Partners::fluid_only && p.kind[j] != Kind::fluid) continue;
        if (which == Partners::solid_only && p.kind[j] != Kind::solid) continue;
        const double dx = min_image(p.x[i] - p.x[j], dom.length(0), px);
        const double dy = min_image(p.y[i] - p.y[j], dom.length(1), py);
        const double dz = min_image(p.z[i] - p.z[j], dom.length(2), pz);
        if (dx * dx + dy * dy + dz * dz < h * h) want.insert(p.id[j]);
      }
      ASSERT_EQ(got, want) << "particle " << i << " partners " << int(which);
    }
  }
}
}  // namespace

TEST(Neighbours, ClosedBoxMatchesBruteForce) { check_against_brute_force(false, false, false); }
TEST(Neighbours, PeriodicXZMatchesBruteForce) { check_against_brute_force(true, false, true); }
TEST(Neighbours, FullyPeriodicMatchesBruteForce) { check_against_brute_force(true, true, true); }

TEST(Neighbours, SortIsByCellAndStable) {
  Domain dom;
  for (int a = 0; a < 3; ++a) { dom.lo[a] = 0; dom.hi[a] = 1; }
  Particles p;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 500; ++i) p.add(Kind::fluid, u(rng), u(rng), u(rng));
  CellGrid g;
  g.define(dom, 0.2);
  sort_locals_by_cell(p, g);
  for (std::size_t c = 0; c < g.n_cells(); ++c) {
    for (auto i = g.fluid_start[c]; i < g.fluid_start[c + 1]; ++i)
      ASSERT_EQ(g.cell_of(p.x[i], p.y[i], p.z[i]), c);
    EXPECT_EQ(g.solid_start[c], g.solid_start[c + 1]);  // fluid only
  }
  const auto before = p.id;
  sort_locals_by_cell(p, g);  // sorting a sorted set changes nothing (restart relies on it)
  EXPECT_EQ(before, p.id);
}

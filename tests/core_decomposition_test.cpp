// Slab decomposition for several processes (core/decomposition.hpp) and the particle
// packing that migration and gathering use. The halo exchange itself needs several ranks:
// tests/cli_mpi_test.sh runs it end to end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "core/decomposition.hpp"
#include "core/particles.hpp"

using namespace pfsph;

namespace {
Domain box(double lx, double ly, double lz, bool periodic_x = false) {
  Domain d;
  d.hi[0] = lx; d.hi[1] = ly; d.hi[2] = lz;
  d.periodic[0] = periodic_x;
  return d;
}
}  // namespace

TEST(SlabDecomposition, OneRankIsTheWholeDomain) {
  Particles p;
  p.add(Kind::fluid, 0.5, 0.5, 0.5);
  const auto s = SlabDecomposition::balanced(p, box(1, 2, 3), 1, 0, 0.1);
  EXPECT_FALSE(s.split());
  EXPECT_EQ(s.lo(), 0.0);
  EXPECT_EQ(s.hi(), 3.0);
  EXPECT_EQ(s.owner(-10.0), 0);
  EXPECT_EQ(s.owner(10.0), 0);
  EXPECT_EQ(s.lower(), -1);
  EXPECT_EQ(s.upper(), -1);
}

TEST(SlabDecomposition, CutsTheLongestAxisIntoSlabsOfEqualWork) {
  // Fluid uniform along z in [0, 4); the slabs hold a quarter each.
  Particles p;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 40000; ++i) p.add(Kind::fluid, u(rng), u(rng), 4 * u(rng));
  const auto s = SlabDecomposition::balanced(p, box(1, 1, 4), 4, 1, 0.1);
  EXPECT_EQ(s.axis, 2);
  ASSERT_EQ(s.bounds.size(), 5u);
  EXPECT_EQ(s.bounds.front(), 0.0);
  EXPECT_EQ(s.bounds.back(), 4.0);
  for (int r = 1; r < 4; ++r) EXPECT_NEAR(s.bounds[r], r, 0.05) << r;
  std::vector<int> count(4, 0);
  for (std::size_t i = 0; i < p.n_local; ++i) ++count[std::size_t(s.owner(p.z[i]))];
  for (int c : count) EXPECT_NEAR(c, 10000, 300);
  EXPECT_DOUBLE_EQ(s.lo(), s.bounds[1]);
  EXPECT_EQ(s.lower(), 0);
  EXPECT_EQ(s.upper(), 2);
}

// Lattice layers (10 along z, 100 particles each): 2 slabs hold 5 layers each. The layer that
// reaches the half exactly went wholly up before (4 / 6 layers).
TEST(SlabDecomposition, ALayerReachingTheShareGoesToTheNearerSide) {
  Particles p;
  for (int l = 0; l < 10; ++l)
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j) p.add(Kind::fluid, (i + 0.5) * 0.1, (j + 0.5) * 0.1, (l + 0.5) * 0.4);
  const auto s = SlabDecomposition::balanced(p, box(1, 1, 4), 2, 1, 0.1);
  ASSERT_EQ(s.axis, 2);
  int lower = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) lower += s.owner(p.z[i]) == 0;
  EXPECT_EQ(lower, 500);
}

TEST(SlabDecomposition, SolidsWeighLessThanFluid) {
  // Fluid in the lower half, fifty times as many solid particles in the upper: one fluid
  // particle counts 1, a solid 0.02, so the halves weigh the same and the cut sits between.
  Particles p;
  for (int i = 0; i < 1000; ++i) p.add(Kind::fluid, 0.5, 0.5, 0.5 * (i + 0.5) / 1000);
  for (int i = 0; i < 50000; ++i) p.add(Kind::solid, 0.5, 0.5, 0.5 + 0.5 * (i + 0.5) / 50000);
  const auto s = SlabDecomposition::balanced(p, box(0.2, 0.2, 1), 2, 0, 0.01);
  EXPECT_NEAR(s.bounds[1], 0.5, 0.01);
}

TEST(SlabDecomposition, NoSlabThinnerThanTheSearchRadius) {
  // All the fluid in a thin sheet: the equal-work cuts would coincide; each slab keeps the
  // minimum width.
  Particles p;
  for (int i = 0; i < 3000; ++i) p.add(Kind::fluid, 0.5 + 1e-4 * (i % 10), 0.5, 0.5);
  const double w = 0.05;
  const auto s = SlabDecomposition::balanced(p, box(1, 0.5, 0.5), 3, 0, w);
  EXPECT_EQ(s.axis, 0);
  for (int r = 0; r < 3; ++r) EXPECT_GE(s.bounds[r + 1] - s.bounds[r], w * (1 - 1e-12)) << r;
  // A domain too short for that many slabs is an error that says how many fit.
  try {
    SlabDecomposition::balanced(p, box(1, 0.5, 0.5), 30, 0, w);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run on at most 20 ranks"), std::string::npos) << e.what();
  }
}

TEST(SlabDecomposition, OwnersAndNeighboursOnClosedAndPeriodicAxes) {
  Particles p;
  for (int i = 0; i < 300; ++i) p.add(Kind::fluid, (i + 0.5) / 100.0, 0.5, 0.5);
  for (bool periodic : {false, true}) {
    auto s = SlabDecomposition::balanced(p, box(3, 1, 1, periodic), 3, 0, 0.2);
    EXPECT_EQ(s.periodic, periodic);
    EXPECT_EQ(s.owner(-1.0), 0);  // (the end slabs reach past a closed wall)
    EXPECT_EQ(s.owner(s.bounds[1]), 1);
    EXPECT_EQ(s.owner(std::nextafter(s.bounds[1], 0.0)), 0);
    EXPECT_EQ(s.owner(9.0), 2);
    EXPECT_EQ(s.lower(), periodic ? 2 : -1);
    EXPECT_EQ(s.upper(), 1);
    s.rank = 2;
    EXPECT_EQ(s.upper(), periodic ? 0 : -1);
    // The local domain: the slab, periodic there no more (the neighbours carry the images).
    const Domain l = s.local_domain(box(3, 1, 1, periodic));
    EXPECT_EQ(l.lo[0], s.bounds[2]);
    EXPECT_EQ(l.hi[0], 3.0);
    EXPECT_FALSE(l.periodic[0]);
    // The checkpoint's bytes give the same cuts back.
    const auto t = SlabDecomposition::from_state(s.state(), 1);
    EXPECT_EQ(t.bounds, s.bounds);
    EXPECT_EQ(t.axis, s.axis);
    EXPECT_EQ(t.periodic, s.periodic);
    EXPECT_EQ(t.length, s.length);
    EXPECT_EQ(t.rank, 1);
  }
  EXPECT_THROW(SlabDecomposition::from_state("short", 0), std::runtime_error);
}

TEST(Particles, PackAndAppendCarryEveryArray) {
  Particles p;
  for (int i = 0; i < 5; ++i) {
    const std::size_t k = p.add(i % 2 ? Kind::solid : Kind::fluid, i, 2.0 * i, 3.0 * i, std::uint16_t(i), 0.1 * i);
    p.id[k] = 100 + std::uint64_t(i);
    p.ax[k] = -1.0 * i; p.rho[k] = 990 + i; p.theta[k] = 0.25 * i; p.psi[k] = -0.5 * i;
    p.head_fixed[k] = std::uint8_t(i); p.p[k] = 7.0 * i; p.vbz[k] = 0.5f * float(i);
    p.proximity_ratio[k] = 0.125f * float(i);
  }
  Particles q;
  q.add(Kind::fluid, 9, 9, 9);
  q.append_packed(p.pack({4, 1}));
  ASSERT_EQ(q.n_local, 3u);
  ASSERT_EQ(q.size(), 3u);
  for (std::size_t k = 1; k < 3; ++k) {
    const std::size_t i = k == 1 ? 4 : 1;
    EXPECT_EQ(q.x[k], p.x[i]); EXPECT_EQ(q.z[k], p.z[i]); EXPECT_EQ(q.vx[k], p.vx[i]);
    EXPECT_EQ(q.ax[k], p.ax[i]); EXPECT_EQ(q.rho[k], p.rho[i]); EXPECT_EQ(q.kind[k], p.kind[i]);
    EXPECT_EQ(q.material[k], p.material[i]); EXPECT_EQ(q.id[k], p.id[i]);
    EXPECT_EQ(q.theta[k], p.theta[i]); EXPECT_EQ(q.psi[k], p.psi[i]);
    EXPECT_EQ(q.head_fixed[k], p.head_fixed[i]); EXPECT_EQ(q.p[k], p.p[i]);
    EXPECT_EQ(q.vbz[k], p.vbz[i]); EXPECT_EQ(q.proximity_ratio[k], p.proximity_ratio[i]);
  }
  q.append_packed(p.pack({}));  // (nothing to append)
  EXPECT_EQ(q.n_local, 3u);
  std::string cut = p.pack({0, 2});
  cut.pop_back();
  EXPECT_THROW(q.append_packed(cut), std::runtime_error);
}

TEST(SlabDecomposition, RebalancedFollowsTheWork) {
  // Four slabs of [0, 4) cut at 1, 2, 3; then the work gathers in [3, 4): the new cuts share
  // it (at bin edges), keeping each slab at least min_width wide.
  Particles p;
  for (int i = 0; i < 4000; ++i) p.add(Kind::fluid, 0.5, 0.5, (i + 0.5) / 1000.0);
  const auto s = SlabDecomposition::balanced(p, box(1, 1, 4), 4, 2, 0.1);
  ASSERT_EQ(s.axis, 2);
  std::vector<double> weight(400, 0.0);  // bins 0.01 wide
  for (std::size_t k = 300; k < 400; ++k) weight[k] = 1.0;
  const auto t = s.rebalanced(weight, 0.1);
  EXPECT_EQ(t.rank, 2);
  EXPECT_EQ(t.bounds.front(), 0.0);
  EXPECT_EQ(t.bounds.back(), 4.0);
  EXPECT_NEAR(t.bounds[1], 3.25, 1e-9);
  EXPECT_NEAR(t.bounds[2], 3.50, 1e-9);
  EXPECT_NEAR(t.bounds[3], 3.75, 1e-9);
  // All of it in the last bin: the cuts pile up against it, each slab min_width wide.
  std::fill(weight.begin(), weight.end(), 0.0);
  weight.back() = 5.0;
  const auto u = s.rebalanced(weight, 0.1);
  EXPECT_NEAR(u.bounds[3], 3.9, 1e-9);
  EXPECT_NEAR(u.bounds[2], 3.8, 1e-9);
  EXPECT_NEAR(u.bounds[1], 3.7, 1e-9);
  // No work at all: the cuts stay.
  EXPECT_EQ(s.rebalanced(std::vector<double>(400, 0.0), 0.1).bounds, s.bounds);
  const WorkWeights weights;
  EXPECT_FLOAT_EQ(weights(Kind::fluid, 0), 1.0f);
  EXPECT_LT(weights(Kind::solid, 0), 0.1f);
}

// The slabs placed from a WorkProfile summed over parts (as a build that stores nothing, or
// several ranks, sum it) are those placed from all the particles at once, within a bin of
// the sorted particles' quantiles; a profile without work gives slabs of equal width.
TEST(SlabDecomposition, WorkProfileSummedOverPartsGivesTheSameCuts) {
  Particles p;
  for (int i = 0; i < 2000; ++i)
    p.add(i % 3 ? Kind::fluid : Kind::solid, 0.01 * std::sin(i), 0.5 * std::fmod(i * 0.618, 1.0), 0.0);
  Domain d;
  d.lo[0] = -0.01; d.hi[0] = 0.01;
  d.lo[1] = 0; d.hi[1] = 0.5;
  d.lo[2] = 0; d.hi[2] = 0.01;
  d.periodic[1] = true;
  for (int ranks : {2, 3, 5}) {
    const SlabDecomposition a = SlabDecomposition::balanced(p, d, ranks, 0, 0.01);
    WorkProfile lower(0, 0.5, 0.0025), upper(0, 0.5, 0.0025);  // (balanced: bins of min_width / 4)
    for (std::size_t i = 0; i < p.n_local; ++i) (i % 2 ? lower : upper).add(p.y[i], WorkWeights{}(p.kind[i], 0));
    for (std::size_t b = 0; b < lower.weight.size(); ++b) {
      lower.weight[b] += upper.weight[b];
      lower.count[b] += upper.count[b];
      lower.first[b] = std::min(lower.first[b], upper.first[b]);
    }
    const SlabDecomposition b = SlabDecomposition::balanced(lower, d, ranks, 0, 0.01, 1);
    EXPECT_EQ(a.axis, 1);
    EXPECT_EQ(a.bounds, b.bounds);
    for (int r = 1; r < ranks; ++r) EXPECT_NEAR(a.bounds[r], 0.5 * r / ranks, 0.02) << ranks;
    // The cuts are particles' coordinates: the quantiles of the sorted particles.
    std::vector<std::pair<double, float>> sorted;
    for (std::size_t i = 0; i < p.n_local; ++i) sorted.push_back({p.y[i], WorkWeights{}(p.kind[i], 0)});
    std::sort(sorted.begin(), sorted.end());
    double total = 0, acc = 0;
    for (const auto& [v, w] : sorted) total += w;
    std::size_t k = 0;
    for (int r = 1; r < ranks; ++r) {
      while (acc + sorted[k].second < total * r / ranks) acc += sorted[k++].second;
      EXPECT_NEAR(a.bounds[r], sorted[k].first, 0.0025) << ranks << " " << r;  // (within a bin)
    }
  }
  const SlabDecomposition e = SlabDecomposition::balanced(WorkProfile(0, 0.5, 0.0025), d, 4, 0, 0.01, 1);
  EXPECT_EQ(e.bounds, (std::vector<double>{0, 0.125, 0.25, 0.375, 0.5}));
}

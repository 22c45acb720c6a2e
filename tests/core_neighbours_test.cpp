// Cell-list neighbour search with periodic ghosts against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "core/cell_grid.hpp"
#include "core/halo.hpp"
#include "core/neighbours.hpp"
#include "core/pair_loop.hpp"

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
  Halo halo;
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

// The range table found at a "rebuild" with radius cut = h (1 + skin) must still hold every
// partner within h after each particle has moved by D = skin h / 2 (the most the rebuild
// rule allows), ghosts included; the same table found with radius h must not (the check can
// fail).
namespace {
std::size_t partners_missed_after_moves(double table_radius_over_h) {
  Domain dom;
  for (int a = 0; a < 3; ++a) { dom.lo[a] = -0.5; dom.hi[a] = 1.5 + 0.25 * a; }
  dom.periodic[0] = true; dom.periodic[2] = true;
  Particles p;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 3000; ++i)
    p.add(i % 3 ? Kind::fluid : Kind::solid, dom.lo[0] + u(rng) * dom.length(0),
          dom.lo[1] + 0.1 + u(rng) * (dom.length(1) - 0.2), dom.lo[2] + u(rng) * dom.length(2));
  const double h = 0.23, skin = 0.1, cut = h * (1 + skin);
  CellGrid g;
  g.define(dom, cut);
  sort_locals_by_cell(p, g);
  Halo halo;
  halo.build(p, dom, g);
  const std::size_t n = p.n_local;
  RangeTable table;
  table.build(g, 0, n, table_radius_over_h * h, Partners::all,
              [&](std::size_t k, double& x, double& y, double& z) { x = p.x[k]; y = p.y[k]; z = p.z[k]; });
  EXPECT_TRUE(table.covers(0, n));
  // Move every local by D in a random direction; ghosts follow their sources.
  const double D = 0.5 * skin * h;
  std::normal_distribution<double> gauss(0, 1);
  for (std::size_t i = 0; i < n; ++i) {
    double d[3] = {gauss(rng), gauss(rng), gauss(rng)};
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    p.x[i] += D * d[0] / len; p.y[i] += D * d[1] / len; p.z[i] += D * d[2] / len;
  }
  halo.update_positions(p);
  std::size_t missed = 0;
  for (std::size_t i = 0; i < n; i += 3) {
    std::multiset<std::uint64_t> got, want;
    const RangeView cr = table.of(i);
    for (int r = 0; r < cr.n; ++r)
      for (std::uint32_t j = cr.begin[r]; j < cr.end[r]; ++j) {
        const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        if (j != i && dx * dx + dy * dy + dz * dz < h * h) got.insert(p.id[j]);
      }
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double dx = min_image(p.x[i] - p.x[j], dom.length(0), true);
      const double dy = p.y[i] - p.y[j];
      const double dz = min_image(p.z[i] - p.z[j], dom.length(2), true);
      if (dx * dx + dy * dy + dz * dz < h * h) want.insert(p.id[j]);
    }
    for (auto id : got) EXPECT_TRUE(want.count(id)) << "particle " << i << ": partner " << id << " twice or wrong";
    for (auto id : want) missed += got.count(id) ? 0 : 1;
  }
  return missed;
}
}  // namespace

TEST(Neighbours, RangeTableHoldsPartnersUntilTheNextRebuild) {
  EXPECT_EQ(partners_missed_after_moves(1.1 * (1 + 1e-6)), 0u);
  EXPECT_GT(partners_missed_after_moves(1.0), 0u);  // a table found with radius h misses some
}

// sum_pairs puts each candidate on a lane that depends only on its range (pair_lane), by
// windows of 8 read in place, also for a range that ends below index 8 (a window from its
// begin, the lanes past its end masked). The candidate-by-candidate path for systems of
// fewer than 16 particles must give the same sums to the bit, and both the sums of the
// partners within h.
namespace {
struct WeightedTerm {  // c = weight of j over r2: magnitudes over 24 decades, so order shows
  const double* weight;
  void operator()(std::uint32_t j, float, float, float, float r2, float (&c)[2]) const {
    c[0] = float(weight[j] / (1.0 + r2));
    c[1] = float(weight[j] * r2);
  }
};
// A term for sum_pairs_packed: two partner fields, the direction, magnitudes over decades.
struct PackedTerm {
  static constexpr int kFields = 2;
  static constexpr bool kDirection = true;
  const float* fields[kFields];
  void operator()(std::uint32_t j, float dx, float dy, float dz, float r2, float (&c)[3]) const {
    const float v[kFields] = {fields[0][j], fields[1][j]};
    packed(v, dx, dy, dz, r2, c);
  }
  void packed(const float (&v)[kFields], float dx, float dy, float dz, float r2,
              float (&c)[3]) const {
    const float r = std::sqrt(r2);
    c[0] = v[0] * dx / r;
    c[1] = v[1] * dy * r2 + v[0] * dz;
    c[2] = (v[0] - v[1]) / (1.0f + r);
  }
};
}  // namespace

TEST(PairLoop, PackedSumsMatchWindowed) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  const std::size_t n = 60;
  std::vector<float> x(n), y(n), z(n), f0(n), f1(n);
  for (std::size_t j = 0; j < n; ++j) {
    x[j] = float(u(rng)); y[j] = float(u(rng)); z[j] = float(u(rng));
    f0[j] = float(std::pow(10.0, 16.0 * u(rng) - 8.0));
    f1[j] = float(-std::pow(10.0, 16.0 * u(rng) - 8.0));
  }
  const PairPositions pos{x.data(), y.data(), z.data(), n};
  const PackedTerm term{{f0.data(), f1.data()}};
  const double h = 0.7;
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> shapes = {
      {0, 5}, {2, 7}, {3, 8}, {5, 11}, {8, 16}, {9, 30}, {17, 60}, {40, 43}};
  for (std::size_t i : {0u, 3u, 12u, 33u, 59u}) {
    for (std::size_t s = 0; s < shapes.size(); ++s) {
      // one range; with two others; repeated 20 times (more partners than one batch holds)
      for (int combo = 0; combo < 3; ++combo) {
        CandidateRanges cr;
        auto add = [&](std::uint32_t b, std::uint32_t e) { cr.begin[cr.n] = b; cr.end[cr.n++] = e; };
        for (int rep = 0; rep < (combo == 2 ? 20 : 1); ++rep) {
          if (combo) add(20, 37);
          add(shapes[s].first, shapes[s].second);
          if (combo) add(1, 4);
          if (combo == 2) add(0, 60);
        }
        double windowed[3], packed[3];
        sum_pairs(pos, i, cr, h, term, windowed);
        sum_pairs_packed(pos, i, cr, h, term, packed);
        for (int a = 0; a < 3; ++a)
          EXPECT_EQ(windowed[a], packed[a]) << "i " << i << " shape " << s << " combo " << combo;
      }
    }
  }
}

TEST(PairLoop, WindowedSumsMatchCandidateByCandidate) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const std::size_t n = 60;
  std::vector<float> x(n), y(n), z(n);
  std::vector<double> weight(n);
  for (std::size_t j = 0; j < n; ++j) {
    x[j] = float(u(rng)); y[j] = float(u(rng)); z[j] = float(u(rng));
    weight[j] = std::pow(10.0, 24.0 * u(rng) - 12.0);
  }
  const PairPositions pos{x.data(), y.data(), z.data(), n};
  const WeightedTerm term{weight.data()};
  const double h = 0.7;
  // Ranges of every shape: ending below 8 (from 0 and not), shorter than 8 ending above it,
  // several full windows, a last partial window.
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> shapes = {
      {0, 5}, {2, 7}, {3, 8}, {5, 11}, {8, 16}, {9, 30}, {17, 60}, {40, 43}};
  int differ_from_reordered = 0;
  for (std::size_t i : {0u, 3u, 12u, 33u, 59u}) {
    for (std::size_t s = 0; s < shapes.size(); ++s) {
      // one range, then the shape together with two others
      for (int combo = 0; combo < 2; ++combo) {
        CandidateRanges cr;
        auto add = [&](std::uint32_t b, std::uint32_t e) { cr.begin[cr.n] = b; cr.end[cr.n++] = e; };
        if (combo) add(20, 37);
        add(shapes[s].first, shapes[s].second);
        if (combo) add(1, 4);
        double windowed[2], few[2];
        sum_pairs(pos, i, cr, h, term, windowed);
        sum_pairs_few(pos, i, cr, h, term, few);
        EXPECT_EQ(windowed[0], few[0]) << "i " << i << " shape " << s << " combo " << combo;
        EXPECT_EQ(windowed[1], few[1]) << "i " << i << " shape " << s << " combo " << combo;
        // The partners within h, summed in double in plain order.
        double plain[2] = {0, 0};
        for (int r = 0; r < cr.n; ++r)
          for (std::uint32_t j = cr.begin[r]; j < cr.end[r]; ++j) {
            const float dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
            const float r2 = dx * dx + dy * dy + dz * dz;
            if (r2 < float(h * h) && r2 > 0.0f) {
              float c[2];
              term(j, dx, dy, dz, r2, c);
              plain[0] += c[0];
              plain[1] += c[1];
            }
          }
        EXPECT_NEAR(windowed[0], plain[0], 1e-12 * std::abs(plain[0]) + 1e-300);
        EXPECT_NEAR(windowed[1], plain[1], 1e-12 * std::abs(plain[1]) + 1e-300);
        differ_from_reordered += windowed[0] != plain[0] || windowed[1] != plain[1];
      }
    }
  }
  // The lanes reorder the additions: with weights over 24 decades some sums differ from the
  // plain order in the last bits, so the bit-equality above is a real check.
  EXPECT_GT(differ_from_reordered, 0);
  // A system of fewer than 16 particles takes the candidate-by-candidate path.
  const PairPositions few_pos{x.data(), y.data(), z.data(), 12};
  CandidateRanges cr;
  cr.begin[0] = 0; cr.end[0] = 12; cr.n = 1;
  double a[2], b[2];
  sum_pairs(few_pos, 3, cr, h, term, a);
  sum_pairs_few(few_pos, 3, cr, h, term, b);
  EXPECT_EQ(a[0], b[0]);
  EXPECT_EQ(a[1], b[1]);
}

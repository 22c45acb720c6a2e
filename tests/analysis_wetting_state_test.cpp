// Wetting state of a droplet on a rough surface (Chapter 4.5-4.9: Cassie or Wenzel) on synthetic
// lattice droplets over square blocks: gaps empty, filled, and half-filled in the lower half.
#include "analysis/wetting_state.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace pfsph;

namespace {

constexpr double kDx = 1e-4;
constexpr int kN = 40;        // sites per lateral axis (x, z in [0, 40 dx))
constexpr int kDepth = 4;     // gap depth H = 4 dx: tops at y = 0, floors at y = -4 dx
constexpr int kBelow = 3;     // solid layers below the floors
constexpr double kR = 8.5;    // droplet base radius, dx
constexpr int kLayers = 6;    // fluid layers above the tops

double site(int i) { return (i + 0.5) * kDx; }
double layer(int j) { return (j + 0.5) * kDx; }  // j = -1: the gaps' top layer
// Blocks of side 2 dx with gaps of 2 dx (period 4 dx) from x = z = 0.
bool on_block(int i, int k) { return i % 4 < 2 && k % 4 < 2; }

std::vector<Vec3> blocks(bool flat = false) {
  std::vector<Vec3> s;
  for (int i = 0; i < kN; ++i)
    for (int k = 0; k < kN; ++k)
      for (int j = -kDepth - kBelow; j < 0; ++j)
        if (j < -kDepth || flat || on_block(i, k)) s.push_back({site(i), layer(j), site(k)});
  return s;
}

// Whether column (i, k) lies under a droplet whose base is centred on (ci, ck) (site units).
bool in_base(int i, int k, double ci, double ck) {
  const double a = i + 0.5 - ci, b = k + 0.5 - ck;
  return a * a + b * b < kR * kR;
}

// A droplet on the tops: a cylinder of radius kR over the base, kLayers high, and in the gap
// sites under it the layers j with fill(i, j, k) true (j = -1 .. -kDepth).
std::vector<Vec3> droplet(const std::function<bool(int, int, int)>& fill, double ci = 20, double ck = 20) {
  std::vector<Vec3> f;
  for (int i = -kN; i < 2 * kN; ++i)
    for (int k = -kN; k < 2 * kN; ++k) {
      if (!in_base(i, k, ci, ck)) continue;
      for (int j = 0; j < kLayers; ++j) f.push_back({site(i), layer(j), site(k)});
      const int iw = (i % kN + kN) % kN, kw = (k % kN + kN) % kN;
      if (on_block(iw, kw)) continue;
      for (int j = -kDepth; j < 0; ++j)
        if (fill(i, j, k)) f.push_back({site(i), layer(j), site(k)});
    }
  return f;
}

WettingStateOptions options() {
  WettingStateOptions o;
  o.top = 0;
  o.depth = kDepth * kDx;
  o.dx = kDx;
  o.lattice_site = {0.5 * kDx, 0.5 * kDx, 0.5 * kDx};
  return o;
}

// The gap sites under the base: columns in the base off the blocks, kDepth / 2 in each half.
std::size_t gap_sites_half(double ci = 20, double ck = 20) {
  std::size_t n = 0;
  for (int i = 0; i < kN; ++i)
    for (int k = 0; k < kN; ++k) n += in_base(i, k, ci, ck) && !on_block(i, k);
  return n * kDepth / 2;
}

}  // namespace

TEST(WettingStateRule, Thresholds) {
  EXPECT_EQ(wetting_state_of(0), "Cassie");
  EXPECT_EQ(wetting_state_of(0.099), "Cassie");
  EXPECT_EQ(wetting_state_of(0.1), "Cassie-Wenzel");
  EXPECT_EQ(wetting_state_of(0.499), "Cassie-Wenzel");
  EXPECT_EQ(wetting_state_of(0.5), "Wenzel");
  EXPECT_EQ(wetting_state_of(1.2), "Wenzel");
  EXPECT_THROW(wetting_state_of(NAN), std::invalid_argument);
}

TEST(WettingState, EmptyGapsAreCassie) {
  const auto f = droplet([](int, int, int) { return false; });
  const WettingState w = measure_wetting_state(f, blocks(), options());
  EXPECT_EQ(w.state, "Cassie");
  EXPECT_EQ(w.n_droplet, f.size());
  EXPECT_EQ(w.upper.n_fluid, 0u);
  EXPECT_EQ(w.lower.n_fluid, 0u);
  EXPECT_DOUBLE_EQ(w.lower.fill, 0);
  EXPECT_DOUBLE_EQ(w.upper.fill, 0);
  EXPECT_EQ(w.n_below_top, 0u);
  // The footprint is the base (rows and columns of a disc are filled), its gaps the base's.
  EXPECT_EQ(w.upper.n_sites, gap_sites_half());
  EXPECT_EQ(w.lower.n_sites, gap_sites_half());
  EXPECT_NEAR(w.upper.y_lo, -2 * kDx, 1e-15);
  EXPECT_NEAR(w.lower.y_lo, -4 * kDx, 1e-15);
}

TEST(WettingState, FilledGapsAreWenzel) {
  const auto f = droplet([](int, int, int) { return true; });
  const WettingState w = measure_wetting_state(f, blocks(), options());
  EXPECT_EQ(w.state, "Wenzel");
  EXPECT_DOUBLE_EQ(w.upper.fill, 1);
  EXPECT_DOUBLE_EQ(w.lower.fill, 1);
  EXPECT_EQ(w.n_below_top, 2 * gap_sites_half());
  EXPECT_EQ(w.n_gap_columns, gap_sites_half() / 2);
}

TEST(WettingState, HalfFilledLowerIsCassieWenzel) {
  // Upper half full; of the lower half the upper layer (j = -3) under every other row: a quarter.
  const auto f = droplet([](int i, int j, int) { return j >= -2 || (j == -3 && i % 2 == 0); });
  const WettingState w = measure_wetting_state(f, blocks(), options());
  EXPECT_EQ(w.state, "Cassie-Wenzel");
  EXPECT_DOUBLE_EQ(w.upper.fill, 1);
  EXPECT_NEAR(w.lower.fill, 0.25, 0.05);
}

TEST(WettingState, JitteredLatticeGivesNearlyTheSame) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.2 * kDx, 0.2 * kDx);
  for (bool full : {false, true}) {
    auto f = droplet([full](int, int, int) { return full; });
    for (Vec3& p : f) p = p + Vec3{u(rng), u(rng), u(rng)};
    const WettingState w = measure_wetting_state(f, blocks(), options());
    EXPECT_EQ(w.state, full ? "Wenzel" : "Cassie");
    EXPECT_NEAR(w.lower.fill, full ? 1.0 : 0.0, 0.05);
    EXPECT_NEAR(w.upper.fill, full ? 1.0 : 0.0, 0.05);
  }
}

TEST(WettingState, AcrossAPeriodicFaceAsAwayFromIt) {
  WettingStateOptions o = options();
  o.periodic.L[0] = o.periodic.L[2] = kN * kDx;
  const auto fill = [](int, int j, int) { return j >= -2; };
  const WettingState mid = measure_wetting_state(droplet(fill, 20, 20), blocks(), o);
  // Centred on the corner x = z = 0 (a block-pattern period away from 20, 20 in both): wrapped
  // into [0, L), the droplet's quarters lie at the four corners of the domain.
  auto f = droplet(fill, 0, 0);
  for (Vec3& p : f) {
    p.x -= kN * kDx * std::floor(p.x / (kN * kDx));
    p.z -= kN * kDx * std::floor(p.z / (kN * kDx));
  }
  const WettingState w = measure_wetting_state(f, blocks(), o);
  EXPECT_EQ(w.n_droplet, f.size());
  EXPECT_EQ(w.upper.n_sites, mid.upper.n_sites);
  EXPECT_EQ(w.lower.n_sites, mid.lower.n_sites);
  EXPECT_EQ(w.upper.n_fluid, mid.upper.n_fluid);
  EXPECT_EQ(w.lower.n_fluid, mid.lower.n_fluid);
  EXPECT_EQ(w.state, "Cassie");
  EXPECT_DOUBLE_EQ(w.upper.fill, 1);
  EXPECT_NEAR(w.x_hi - w.x_lo, mid.x_hi - mid.x_lo, 1e-12);
  // (closed axes: the four quarters are four droplets, the largest one quarter)
  const WettingState closed = measure_wetting_state(f, blocks(), options());
  EXPECT_LT(closed.n_droplet, f.size() / 3);
}

TEST(WettingState, OnlyTheDropletCounts) {
  // A stray cluster in a gap far from the droplet is neither droplet nor footprint.
  auto f = droplet([](int, int, int) { return false; });
  const std::size_t n = f.size();
  for (int j = -4; j < 0; ++j) f.push_back({site(2), layer(j), site(2)});
  const WettingState w = measure_wetting_state(f, blocks(), options());
  EXPECT_EQ(w.n_droplet, n);
  EXPECT_EQ(w.n_fluid, n + 4);
  EXPECT_EQ(w.lower.n_fluid, 0u);
  EXPECT_EQ(w.state, "Cassie");
}

TEST(WettingState, ColumnsBesideTheBodyAreNoGaps) {
  // The base centred on the body's edge x = 0 (closed axis): the half beyond it has no solid.
  const auto f = droplet([](int, int, int) { return false; }, 0, 20);
  const WettingState w = measure_wetting_state(f, blocks(), options());
  EXPECT_EQ(w.upper.n_sites, gap_sites_half(0, 20));
  EXPECT_EQ(w.state, "Cassie");
}

TEST(WettingState, RefusesWhatHasNoState) {
  const auto empty_gaps = [](int, int, int) { return false; };
  // A flat surface: no gap sites.
  try {
    measure_wetting_state(droplet(empty_gaps), blocks(true), options());
    FAIL() << "flat surface accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("flat surface has no gaps"), std::string::npos) << e.what();
  }
  // No fluid.
  try {
    measure_wetting_state({}, blocks(), options());
    FAIL() << "no fluid accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no fluid particles"), std::string::npos) << e.what();
  }
  // A droplet above the tops (before landing).
  auto high = droplet(empty_gaps);
  for (Vec3& p : high) p.y += 3 * kDx;
  try {
    measure_wetting_state(high, blocks(), options());
    FAIL() << "a droplet in the air accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("does not reach the roughness tops"), std::string::npos) << e.what();
  }
  // Gaps too shallow for a lower half.
  WettingStateOptions o = options();
  o.depth = 1.0 * kDx;  // (one layer, the upper half's)
  EXPECT_THROW(measure_wetting_state(droplet(empty_gaps), blocks(), o), std::runtime_error);
  o = options();
  o.depth = 0;
  EXPECT_THROW(measure_wetting_state(droplet(empty_gaps), blocks(), o), std::invalid_argument);
  o = options();
  o.periodic.L[0] = 40.5 * kDx;
  EXPECT_THROW(measure_wetting_state(droplet(empty_gaps), blocks(), o), std::invalid_argument);
}

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/infiltration.hpp"

using namespace pfsph;

namespace {

// A porous block 4 x 4 columns wide (dx = 1), 6 layers deep (centres at y = -0.5 .. -5.5,
// surface y = 0), wetted (Se = 1) down to `depth[c]` layers in column c, dry (Se = 0.1)
// below; `pond` layers of fluid (Theta_f = 1) above the surface.
struct Block {
  std::vector<Vec3> pos;
  std::vector<std::uint8_t> type, porous;
  std::vector<float> theta, se;
  void add(Vec3 r, bool fluid, bool por, float th, float s) {
    pos.push_back(r); type.push_back(fluid ? 0 : 1); porous.push_back(por); theta.push_back(th); se.push_back(s);
  }
  InfiltrationFrame frame(double t) const { return {t, &pos, &type, &porous, &theta, &se}; }
};

Block make_block(const int (&depth)[16], int pond) {
  Block b;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k) {
      const int c = i * 4 + k;
      for (int l = 0; l < 6; ++l) {
        const bool wet = l < depth[c];
        b.add({i + 0.5, -(l + 0.5), k + 0.5}, false, true, wet ? 0.2f : 0.02f, wet ? 1.0f : 0.1f);
      }
      for (int l = 0; l < pond; ++l) b.add({i + 0.5, l + 0.5, k + 0.5}, true, false, 1.0f, 1.0f);
    }
  b.add({0.5, -6.5, 0.5}, false, false, 0.0f, 0.0f);  // an impermeable base particle: ignored
  return b;
}

InfiltrationOptions options() {
  InfiltrationOptions o;
  o.down = {1, -1};
  o.surface = 0.0;
  o.dx = 1.0;
  o.v0 = 1.0;
  o.lateral_lo[0] = o.lateral_lo[1] = 0.0;
  o.lateral_hi[0] = o.lateral_hi[1] = 4.0;
  return o;
}

}  // namespace

TEST(AnalysisInfiltration, UniformFrontAndPond) {
  int depth[16];
  for (int& d : depth) d = 3;
  const Block b = make_block(depth, 2);
  const InfiltrationSample s = measure_infiltration(b.frame(1.5), options());
  EXPECT_EQ(s.time, 1.5);
  EXPECT_EQ(s.n_porous, 96u);
  EXPECT_EQ(s.n_wet, 48u);
  EXPECT_EQ(s.n_fluid, 32u);
  EXPECT_DOUBLE_EQ(s.depth_max, 3.0);   // lower face of the third layer
  EXPECT_DOUBLE_EQ(s.depth_mean, 3.0);
  EXPECT_DOUBLE_EQ(s.level, 2.0);       // 32 particles of water over 16 unit columns
  EXPECT_DOUBLE_EQ(s.level_max, 2.0);
  EXPECT_DOUBLE_EQ(s.wet_fraction, 0.5);
  EXPECT_NEAR(s.saturation_mean, 0.55, 1e-7);
  EXPECT_NEAR(s.water_matrix_theta, 48 * 0.2 + 48 * 0.02, 1e-5);
  EXPECT_DOUBLE_EQ(s.water_fluid, 32.0);
}

TEST(AnalysisInfiltration, LevelCountsTheWaterOverThePlanOnly) {
  // Water above the surface beside the plan (draped over an edge, poured next to the block)
  // is not ponded on the area A: it is counted apart, and a taller column of it beside the
  // plan does not raise level_max.
  int depth[16];
  for (int& d : depth) d = 1;
  Block b = make_block(depth, 1);
  for (int l = 0; l < 5; ++l) b.add({5.5, l + 0.5, 0.5}, true, false, 1.0f, 1.0f);     // beside, x > 4
  for (int l = 0; l < 3; ++l) b.add({1.5, l + 0.5, -0.5}, true, false, 0.5f, 1.0f);    // beside, z < 0
  const InfiltrationSample s = measure_infiltration(b.frame(0), options());
  EXPECT_EQ(s.n_fluid, 16u + 8u);
  EXPECT_DOUBLE_EQ(s.water_above, 16.0);
  EXPECT_DOUBLE_EQ(s.water_above_outside, 5.0 + 1.5);
  EXPECT_DOUBLE_EQ(s.level, 1.0);
  EXPECT_DOUBLE_EQ(s.level_max, 1.0);
  EXPECT_DOUBLE_EQ(s.water_fluid, 16.0 + 6.5);
  // A plan no whole number of dx wide (x to 3.5): the water at x = 3.5-4 lies beside it,
  // though its last column reaches to x = 4.
  InfiltrationOptions o = options();
  o.lateral_hi[0] = 3.5;
  const InfiltrationSample t = measure_infiltration(b.frame(0), o);
  EXPECT_DOUBLE_EQ(t.water_above, 12.0);
  EXPECT_DOUBLE_EQ(t.water_above_outside, 4.0 + 5.0 + 1.5);
  EXPECT_DOUBLE_EQ(t.level, 12.0 / (3.5 * 4.0));
}

TEST(AnalysisInfiltration, UnevenFrontMeanOverColumns) {
  int depth[16] = {};
  depth[5] = 6;   // one finger to the bottom
  depth[0] = 2;
  const Block b = make_block(depth, 0);
  InfiltrationOptions o = options();
  const InfiltrationSample s = measure_infiltration(b.frame(0), o);
  EXPECT_DOUBLE_EQ(s.depth_max, 6.0);
  EXPECT_DOUBLE_EQ(s.depth_mean, 8.0 / 16.0);
  EXPECT_DOUBLE_EQ(s.level, 0.0);
  EXPECT_DOUBLE_EQ(s.level_max, 0.0);
  // A higher threshold than every saturation: nothing is wetted.
  o.wet_saturation = 1.01;
  EXPECT_DOUBLE_EQ(measure_infiltration(b.frame(0), o).depth_max, 0.0);
  // A sideways depth axis (+x from x = 0): the wetted particles are the columns at x = 0.5
  // and x = 1.5, so the front is the face x = 2.
  o.wet_saturation = 0.5;
  o.down = {0, 1};
  o.lateral_lo[0] = -6; o.lateral_hi[0] = 4;  // y, z across
  EXPECT_DOUBLE_EQ(measure_infiltration(b.frame(0), o).depth_max, 2.0);
}

TEST(AnalysisInfiltration, RejectsIncompleteOptions) {
  int depth[16] = {};
  const Block b = make_block(depth, 1);
  InfiltrationOptions o = options();
  o.surface = NAN;
  EXPECT_THROW(measure_infiltration(b.frame(0), o), std::invalid_argument);
  o = options();
  o.lateral_hi[1] = o.lateral_lo[1];
  EXPECT_THROW(measure_infiltration(b.frame(0), o), std::invalid_argument);
}

TEST(AnalysisInfiltration, OutflowRatioAndArrival) {
  // Q = 2 m^3/s from t = 0; outflow starts between t = 2 and 3 and then matches half of Q.
  const std::vector<double> t = {0, 1, 2, 3, 4};
  const std::vector<double> req = {0, 2, 4, 6, 8}, inj = req;
  const std::vector<double> out = {0, 0, 0, 1, 2};
  const std::vector<double> zero(5, 0.0), drift = {0, 1e-12, -3e-12, 2e-12, 0};
  const OutflowResult r = outflow_series(t, req, inj, out, zero, zero, drift);
  ASSERT_EQ(r.samples.size(), 5u);
  EXPECT_TRUE(std::isnan(r.samples[0].eta));
  EXPECT_DOUBLE_EQ(r.samples[2].eta, 1.0);
  EXPECT_DOUBLE_EQ(r.samples[4].eta, 0.75);
  EXPECT_DOUBLE_EQ(r.arrival, 3.0);
  EXPECT_DOUBLE_EQ(r.arrival_after, 2.0);
  EXPECT_DOUBLE_EQ(r.max_abs_drift, 3e-12);
  EXPECT_DOUBLE_EQ(eta_at(r, 3.5), 0.5 * (1.0 - 1.0 / 6.0) + 0.5 * 0.75);
  EXPECT_TRUE(std::isnan(eta_at(r, 5.0)));
  // From a given Q instead of the requested volume: Q t = 4 t.
  const OutflowResult q = outflow_series(t, req, inj, out, zero, zero, drift, 4.0);
  EXPECT_DOUBLE_EQ(q.samples[4].eta, 1.0 - 2.0 / 16.0);
  // No outflow at all: no arrival.
  EXPECT_TRUE(std::isnan(outflow_series(t, req, inj, zero, zero, zero, drift).arrival));
}

TEST(AnalysisInfiltration, PeriodicPlanWrapsParticlesJustOutsideTheDomain) {
  // A run holds a particle up to a skin's drift outside a periodic domain between neighbour
  // rebuilds: on a periodic plan it is over the plan (its image), not beside it.
  int depth[16];
  for (int& d : depth) d = 1;
  Block b = make_block(depth, 1);
  b.add({4.05, 1.5, 0.5}, true, false, 1.0f, 1.0f);   // past x = 4 by 0.05
  b.add({1.5, 1.5, -0.02}, true, false, 1.0f, 1.0f);  // below z = 0 by 0.02
  const InfiltrationSample open = measure_infiltration(b.frame(0), options());
  EXPECT_DOUBLE_EQ(open.water_above_outside, 2.0);  // (a closed plan: beside it)
  InfiltrationOptions o = options();
  o.lateral_period[0] = o.lateral_period[1] = 4.0;
  const InfiltrationSample s = measure_infiltration(b.frame(0), o);
  EXPECT_DOUBLE_EQ(s.water_above_outside, 0.0);
  EXPECT_DOUBLE_EQ(s.water_above, 18.0);
  EXPECT_DOUBLE_EQ(s.level_max, 2.0);
}

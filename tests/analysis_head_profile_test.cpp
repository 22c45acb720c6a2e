// The head profile of a porous matrix (analysis/head_profile.hpp): layer means of a known
// hydrostatic column, the water table where psi crosses 0, other particles left out, none
// without a crossing, bad options rejected.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "analysis/head_profile.hpp"

using namespace pfsph;

namespace {
// A 4 x 4 x 20 lattice column (dx = 0.05 m, z from 0.025 to 0.975 m) at psi = table - z,
// plus two fluid particles that must not count.
struct Column {
  std::vector<Vec3> pos;
  std::vector<std::uint8_t> porous;
  std::vector<float> psi, theta, se;
  explicit Column(double table) {
    const double dx = 0.05;
    for (int k = 0; k < 20; ++k)
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
          const double z = (k + 0.5) * dx;
          pos.push_back({(i + 0.5) * dx, (j + 0.5) * dx, z});
          porous.push_back(1);
          psi.push_back(float(table - z));
          theta.push_back(float(0.1 + 0.01 * k));
          se.push_back(float(0.4 + 0.02 * k));
        }
    for (int m = 0; m < 2; ++m) {
      pos.push_back({0.1, 0.1, 0.5});
      porous.push_back(0);
      psi.push_back(999.0f);
      theta.push_back(1.0f);
      se.push_back(1.0f);
    }
  }
  HeadProfileFrame frame() const { return {&pos, &porous, &psi, &theta, &se}; }
};
}  // namespace

TEST(HeadProfile, HydrostaticColumnLayersAndWaterTable) {
  const Column c(0.31);
  HeadProfileOptions o;
  o.dx = 0.05;
  const HeadProfile p = measure_head_profile(c.frame(), o);
  ASSERT_EQ(p.layers.size(), 20u);
  for (std::size_t k = 0; k < p.layers.size(); ++k) {
    const HeadLayer& l = p.layers[k];
    const double z = (k + 0.5) * 0.05;
    EXPECT_EQ(l.n, 16u) << k;
    EXPECT_NEAR(l.elevation, z, 1e-12) << k;
    EXPECT_NEAR(l.psi_mean, 0.31 - z, 1e-6) << k;
    EXPECT_LT(l.psi_sd, 1e-6) << k;
    EXPECT_NEAR(l.head_mean, 0.31, 1e-6) << k;  // hydrostatic: H the same everywhere
    EXPECT_NEAR(l.theta_mean, 0.1 + 0.01 * k, 1e-6) << k;
    EXPECT_NEAR(l.saturation_mean, 0.4 + 0.02 * k, 1e-6) << k;
  }
  EXPECT_NEAR(p.water_table, 0.31, 1e-6);  // psi linear in z: the interpolation is exact
}

TEST(HeadProfile, SpreadWithinALayer) {
  Column c(0.31);
  // Layer 0's 16 heads alternate +-0.02 m about their mean.
  for (std::size_t i = 0; i < 16; ++i) c.psi[i] += float(i % 2 ? 0.02 : -0.02);
  HeadProfileOptions o;
  o.dx = 0.05;
  const HeadProfile p = measure_head_profile(c.frame(), o);
  EXPECT_NEAR(p.layers[0].psi_mean, 0.31 - 0.025, 1e-6);
  EXPECT_NEAR(p.layers[0].psi_sd, 0.02, 1e-6);
}

TEST(HeadProfile, NoWaterTableWithoutACrossing) {
  HeadProfileOptions o;
  o.dx = 0.05;
  EXPECT_TRUE(std::isnan(measure_head_profile(Column(-0.5).frame(), o).water_table));  // dry throughout
  EXPECT_TRUE(std::isnan(measure_head_profile(Column(2.0).frame(), o).water_table));   // saturated throughout
  // Elevation measured downwards (up = -z): psi now rises with elevation, saturated above
  // unsaturated, which is no water table.
  o.up = {2, -1};
  EXPECT_TRUE(std::isnan(measure_head_profile(Column(0.31).frame(), o).water_table));
}

TEST(HeadProfile, BadOptions) {
  const Column c(0.31);
  HeadProfileOptions o;
  EXPECT_THROW(measure_head_profile(c.frame(), o), std::invalid_argument);  // dx = 0
  o.dx = 0.05;
  HeadProfileFrame f = c.frame();
  f.psi = nullptr;
  EXPECT_THROW(measure_head_profile(f, o), std::invalid_argument);
  std::vector<float> short_psi(3, 0.0f);
  f.psi = &short_psi;
  EXPECT_THROW(measure_head_profile(f, o), std::invalid_argument);
}

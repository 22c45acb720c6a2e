// Velocity in bands of distance from a plane (analysis/velocity_bands.hpp): band membership,
// the mean velocity away from the plane, the mean speed along it, the fastest particle, and
// the option checks.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "analysis/velocity_bands.hpp"

using namespace pfsph;

TEST(VelocityBands, BandsBelowAPlane) {
  // Plane y = 1, bands [0, 0.1), [0.1, 0.3) below it. Particles above the plane, on it, and
  // beyond the last edge are in no band or the first (distance 0 counts).
  const std::vector<Vec3> r = {{0, 1.05, 0}, {0, 1.0, 0}, {0, 0.95, 0}, {0, 0.85, 0},
                               {0, 0.75, 0}, {0, 0.5, 0}};
  const std::vector<Vec3> v = {{9, 9, 9}, {0.3, -0.1, 0.4}, {0, -0.2, 0}, {3, 0, 4},
                               {0, 1, 0}, {7, 7, 7}};
  VelocityBandsOptions o;
  o.axis = 1;
  o.plane = 1.0;
  o.side = -1;
  o.edges = {0.0, 0.1, 0.3};
  const auto b = velocity_bands(r, v, o);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].n, 2u);  // y = 1.0 and 0.95
  EXPECT_NEAR(b[0].v_away, (0.1 + 0.2) / 2, 1e-12);   // downward is away from the plane
  EXPECT_NEAR(b[0].v_across, (0.5 + 0.0) / 2, 1e-12);  // |(0.3, 0.4)| = 0.5
  EXPECT_NEAR(b[0].speed_max, std::sqrt(0.26), 1e-12);  // |(0.3, -0.1, 0.4)|
  EXPECT_EQ(b[1].n, 2u);  // y = 0.85 and 0.75
  EXPECT_NEAR(b[1].v_away, (0.0 - 1.0) / 2, 1e-12);    // moving up: towards the plane
  EXPECT_NEAR(b[1].v_across, 5.0 / 2, 1e-12);
  EXPECT_NEAR(b[1].speed_max, 5.0, 1e-12);
  EXPECT_DOUBLE_EQ(b[1].near, 0.1);
  EXPECT_DOUBLE_EQ(b[1].far, 0.3);
}

TEST(VelocityBands, AboveAndOtherAxes) {
  const std::vector<Vec3> r = {{2.5, 0, 0}, {1.5, 0, 0}};
  const std::vector<Vec3> v = {{1, 0, 0}, {1, 0, 0}};
  VelocityBandsOptions o;
  o.axis = 0;
  o.plane = 2.0;
  o.side = 1;
  o.edges = {0.0, 1.0};
  const auto b = velocity_bands(r, v, o);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].n, 1u);
  EXPECT_DOUBLE_EQ(b[0].v_away, 1.0);
  EXPECT_DOUBLE_EQ(b[0].v_across, 0.0);
  // An empty band reports nan (not 0: still liquid), speed_max 0.
  o.edges = {5.0, 6.0};
  const auto e = velocity_bands(r, v, o);
  EXPECT_EQ(e[0].n, 0u);
  EXPECT_TRUE(std::isnan(e[0].v_away));
  EXPECT_TRUE(std::isnan(e[0].v_across));
}

TEST(VelocityBands, BadOptions) {
  VelocityBandsOptions o;
  o.edges = {0.0};
  EXPECT_THROW(velocity_bands({}, {}, o), std::invalid_argument);
  o.edges = {0.0, 0.2, 0.1};
  EXPECT_THROW(velocity_bands({}, {}, o), std::invalid_argument);
  o.edges = {-0.1, 0.1};
  EXPECT_THROW(velocity_bands({}, {}, o), std::invalid_argument);
  o.edges = {0.0, 0.1};
  o.axis = 3;
  EXPECT_THROW(velocity_bands({}, {}, o), std::invalid_argument);
  o.axis = 1;
  o.side = 0;
  EXPECT_THROW(velocity_bands({}, {}, o), std::invalid_argument);
  o.side = -1;
  EXPECT_THROW(velocity_bands({{0, 0, 0}}, {}, o), std::invalid_argument);
  EXPECT_NO_THROW(velocity_bands({}, {}, o));
}

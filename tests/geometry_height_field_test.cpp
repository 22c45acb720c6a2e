// Height fields read off lattice particles (`pfsph analyze roughness`): the surface of a
// column-wise solid recovers the generating field exactly, "first" and "last" pick the two
// walls of a fracture, an incomplete lattice is an error, and a self-affine wall built on the
// lattice (heights rounded to dx) measures back to its Hurst exponent.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "analysis/roughness.hpp"
#include "geometry/self_affine.hpp"

using namespace pfsph;

namespace {

constexpr double kDx = 2e-4;

struct Points {
  std::vector<double> x, y, z;
  void add(double a, double b, double c) { x.push_back(a), y.push_back(b), z.push_back(c); }
};

// Lattice columns along y over an nx x nz rectangle: a lower wall from -4 dx up to
// round(h / dx) dx (at least 5 layers deep), and (when gap > 0) an upper wall from there + gap
// up 4 dx.
Points walls(const std::vector<double>& h, int nx, int nz, int gap) {
  Points p;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      const long top = std::lround(h[i + nx * k] / kDx);
      for (long j = std::min(-4L, top - 4); j <= top; ++j) p.add((i + 0.5) * kDx, j * kDx, (k + 0.5) * kDx);
      if (gap > 0)
        for (long j = top + gap; j < top + gap + 4; ++j) p.add((i + 0.5) * kDx, j * kDx, (k + 0.5) * kDx);
    }
  return p;
}

}  // namespace

TEST(HeightField, RecoversTheColumnTopsAndBothWalls) {
  const int nx = 20, nz = 17;
  std::vector<double> h(nx * nz);
  for (int q = 0; q < nx * nz; ++q) h[q] = ((q * 7) % 5) * kDx;  // 0 .. 4 dx
  const Points p = walls(h, nx, nz, 6);
  const HeightField lower = height_field_from_points(p.x, p.y, p.z, 1, kDx, "first");
  ASSERT_EQ(lower.nx, nx);
  ASSERT_EQ(lower.nz, nz);
  const HeightField upper = height_field_from_points(p.x, p.y, p.z, 1, kDx, "last");
  for (int q = 0; q < nx * nz; ++q) {
    EXPECT_NEAR(lower.h[q], h[q], 1e-12) << q;
    EXPECT_NEAR(upper.h[q], h[q] + 6 * kDx, 1e-12) << q;
  }
  EXPECT_NEAR(lower.x0, 0.5 * kDx, 1e-15);
  EXPECT_NEAR(lower.z0, 0.5 * kDx, 1e-15);
}

TEST(HeightField, MissingColumnOrBadInputIsAnError) {
  std::vector<double> h(16 * 16, 0.0);
  Points p = walls(h, 16, 16, 0);
  Points holed;
  for (std::size_t i = 0; i < p.x.size(); ++i)
    if (!(p.x[i] < kDx && p.z[i] > 3 * kDx && p.z[i] < 4 * kDx)) holed.add(p.x[i], p.y[i], p.z[i]);
  EXPECT_THROW(height_field_from_points(holed.x, holed.y, holed.z, 1, kDx), std::invalid_argument);
  EXPECT_THROW(height_field_from_points(p.x, p.y, p.z, 1, kDx, "middle"), std::invalid_argument);
  EXPECT_THROW(height_field_from_points(p.x, p.y, p.z, 1, 0.0), std::invalid_argument);
  EXPECT_THROW(height_field_from_points({}, {}, {}, 1, kDx), std::invalid_argument);
}

TEST(HeightField, LatticeSelfAffineWallMeasuresBackToZeta) {
  const int n = 128;
  for (double zeta : {0.5, 0.75, 0.9}) {
    SelfAffineSpec spec;
    spec.zeta = zeta, spec.delta = 100 * kDx, spec.seed = 3;
    const std::vector<double> h = self_affine_field(spec, n, n, kDx);
    const Points p = walls(h, n, n, 0);
    const HeightField f = height_field_from_points(p.x, p.y, p.z, 1, kDx);
    EXPECT_NEAR(measure_hurst(f.h, f.nx, f.nz, f.dx), zeta, 0.05) << "zeta " << zeta;
  }
}

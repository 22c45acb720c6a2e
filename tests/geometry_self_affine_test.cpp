// Self-affine rough surfaces (spec §6, Chapter 5.3.2): the generated height fields have the
// asked-for Hurst exponent, are deterministic in the seed, periodic, scale with delta; a
// self-affine wall parses from a case file, builds on the lattice, and bad keys are named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "case_test_util.hpp"
#include "analysis/roughness.hpp"
#include "geometry/bodies.hpp"
#include "geometry/self_affine.hpp"
#include "geometry/surfaces.hpp"
#include "io/case_file.hpp"

using namespace pfsph;
namespace fs = std::filesystem;

namespace {

constexpr double kDx = 5e-5;

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

// Mean square of the lag-1 differences across the periodic seam (last node to first) and
// inside the field, along x (axis 0) or z (axis 2).
std::pair<double, double> seam_and_interior(const std::vector<double>& h, int nx, int nz,
                                            int axis) {
  double seam = 0, inner = 0;
  std::size_t ns = 0, ni = 0;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      const bool x = axis == 0;
      const int n = x ? nx : nz, at = x ? i : k;
      const int next = x ? (i + 1) % nx + nx * k : i + nx * ((k + 1) % nz);
      const double d = h[next] - h[i + nx * k];
      (at == n - 1 ? seam : inner) += d * d;
      ++(at == n - 1 ? ns : ni);
    }
  return {seam / ns, inner / ni};
}

}  // namespace

TEST(SelfAffine, HurstExponentMeasuredFromTheSpectrum) {
  const int n = 256;
  for (double zeta : {0.5, 0.75, 0.9}) {
    double sum = 0;
    const int seeds = 4;
    for (int seed = 1; seed <= seeds; ++seed) {
      const auto h = self_affine_field({zeta, 1e-3, static_cast<std::uint64_t>(seed)}, n, n, kDx);
      const double z = measure_hurst(h, n, n, kDx);
      EXPECT_NEAR(z, zeta, 0.06) << "zeta " << zeta << " seed " << seed;  // sd 0.014
      sum += z;
    }
    EXPECT_NEAR(sum / seeds, zeta, 0.05) << "zeta " << zeta;
  }
}

TEST(SelfAffine, NonPowerOfTwoSizesAndAnisotropicLattices) {
  // 200 x 120 nodes (Bluestein lengths): same exponent, zero mean, max |h| = delta.
  const int nx = 200, nz = 120;
  double sum = 0;
  for (int seed = 1; seed <= 4; ++seed) {
    const auto h = self_affine_field({0.75, 2e-4, static_cast<std::uint64_t>(seed)}, nx, nz, kDx);
    ASSERT_EQ(h.size(), std::size_t(nx) * nz);
    const double mean = std::accumulate(h.begin(), h.end(), 0.0) / h.size();
    double peak = 0;
    for (double v : h) peak = std::max(peak, std::abs(v));
    EXPECT_NEAR(mean, 0, 1e-18);
    EXPECT_NEAR(peak, 2e-4, 1e-18);
    sum += measure_hurst(h, nx, nz, kDx);
  }
  EXPECT_NEAR(sum / 4, 0.75, 0.05);
}

TEST(SelfAffine, DeterministicInTheSeed) {
  const auto a = self_affine_field({0.75, 1e-3, 7}, 96, 80, kDx);
  const auto b = self_affine_field({0.75, 1e-3, 7}, 96, 80, kDx);
  const auto c = self_affine_field({0.75, 1e-3, 8}, 96, 80, kDx);
  EXPECT_EQ(a, b);  // bit for bit
  double diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff += (a[i] - c[i]) * (a[i] - c[i]);
  EXPECT_GT(std::sqrt(diff / a.size()), 0.5 * rms(a));  // unrelated surfaces
}

TEST(SelfAffine, AmplitudeScalesWithDelta) {
  const auto a = self_affine_field({0.6, 1e-4, 3}, 64, 48, kDx);
  const auto b = self_affine_field({0.6, 3e-4, 3}, 64, 48, kDx);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(b[i], 3 * a[i], 1e-15);
  EXPECT_NEAR(*std::max_element(b.begin(), b.end()) -
                  std::min(*std::min_element(b.begin(), b.end()), 0.0),
              3 * (*std::max_element(a.begin(), a.end()) -
                   std::min(*std::min_element(a.begin(), a.end()), 0.0)),
              1e-15);
  // The RMS is a stable fraction of delta (reported in self_affine.hpp).
  EXPECT_GT(rms(b) / 3e-4, 0.15);
  EXPECT_LT(rms(b) / 3e-4, 0.5);
}

TEST(SelfAffine, PeriodicInBothDirections) {
  // Across the seam (last node -> first) the lag-1 differences have the statistics of the
  // interior ones; a non-periodic field (a window of a larger one) would show a jump of the
  // size of the whole relief there (ratio ~ (n)^(2 zeta) ~ 1e3 at zeta = 0.75).
  const int nx = 150, nz = 96;
  double seam[2] = {0, 0}, inner[2] = {0, 0};
  for (int seed = 1; seed <= 8; ++seed) {
    const auto h = self_affine_field({0.75, 1e-3, static_cast<std::uint64_t>(seed)}, nx, nz, kDx);
    for (int j = 0; j < 2; ++j) {
      const auto [s, i] = seam_and_interior(h, nx, nz, j == 0 ? 0 : 2);
      seam[j] += s, inner[j] += i;
    }
    // At larger lags too: wrapping pairs change the mean square by little.
    for (int r : {4, 16}) {
      const double wrap = height_difference_rms(h, nx, nz, r, true);
      const double open = height_difference_rms(h, nx, nz, r, false);
      EXPECT_NEAR(wrap / open, 1.0, 0.1) << "seed " << seed << " lag " << r;
    }
  }
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE(j == 0 ? "x" : "z");
    EXPECT_NEAR(seam[j] / inner[j], 1.0, 0.2);
  }
  // The control: a non-periodic window of a larger field fails the same test by far.
  const auto big = self_affine_field({0.75, 1e-3, 1}, 4 * nx, 4 * nz, kDx);
  std::vector<double> window(std::size_t(nx) * nz);
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) window[i + nx * k] = big[i + 4 * nx * k];
  const auto [s, i] = seam_and_interior(window, nx, nz, 0);
  EXPECT_GT(s / i, 10.0);
}

TEST(SelfAffine, HeightDifferenceCorrelationIsSelfAffine) {
  // Real-space cross-check, with its known finite-size bias (roughness.hpp): the slope over
  // 2..16 nodes on 256 x 256 orders the exponents and lies within 0.1 of them.
  double last = 0;
  for (double zeta : {0.5, 0.75, 0.9}) {
    double sum = 0;
    for (int seed = 1; seed <= 2; ++seed) {
      const auto h = self_affine_field({zeta, 1e-3, static_cast<std::uint64_t>(seed)}, 256, 256, kDx);
      sum += hdc_hurst(h, 256, 256, kDx, 2, 16).zeta;
    }
    EXPECT_NEAR(sum / 2, zeta, 0.1);
    EXPECT_GT(sum / 2, last + 0.05);
    last = sum / 2;
  }
}

TEST(SelfAffine, MeasureRejectsBadInput) {
  EXPECT_THROW(self_affine_field({1.2, 1e-3, 1}, 16, 16, kDx), std::invalid_argument);
  EXPECT_THROW(self_affine_field({0.5, 1e-3, 1}, 0, 16, kDx), std::invalid_argument);
  EXPECT_THROW(measure_hurst(std::vector<double>(100), 10, 10, kDx), std::invalid_argument);
  EXPECT_THROW(measure_hurst(std::vector<double>(32 * 32, 1.0), 32, 32, kDx),
               std::invalid_argument);
}

// ---------------------------------------------------------------- case file and builder

namespace {

const std::string kCase = R"([case]
name = "rough-wall"

[domain]
lo = [0.0, -1.0e-3, 0.0]
hi = [3.2e-3, 1.0e-3, 2.4e-3]
periodic = [true, false, true]

[particles]
dx = 5.0e-5
h = 1.71e-4

[fluid]
c = 4.5

[[material]]
name = "rock"

[time]
end = 0.01

[[body]]
name = "wall"
kind = "solid"
shape = "surface"
material = "rock"
[body.surface]
type = "self-affine"
base = 1.0e-4
zeta = 0.75
delta = 2.0e-4
seed = 42
thickness = 2.5e-4
)";

std::string write_case(const std::string& name, const std::string& text) {
  return case_test::write_case("geometry_self_affine", name, text);
}
using case_test::line_of;
using case_test::replaced;

using case_test::error_of;

}  // namespace

TEST(SelfAffineCase, ParsesAndBuildsAPeriodicWall) {
  const CaseConfig c = load_case(write_case("ok", kCase));
  ASSERT_EQ(c.bodies.size(), 1u);
  const SurfaceSpec& s = c.bodies[0].surface;
  EXPECT_EQ(s.type, "self-affine");
  EXPECT_DOUBLE_EQ(s.zeta, 0.75);
  EXPECT_DOUBLE_EQ(s.delta, 2e-4);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_DOUBLE_EQ(s.dx, 5e-5);
  EXPECT_DOUBLE_EQ(surface_lowest(s), 1e-4 - 2e-4);
  EXPECT_DOUBLE_EQ(surface_highest(s), 1e-4 + 2e-4);
  const nlohmann::json j = case_to_json(c);
  EXPECT_EQ(j["body"][0]["surface"]["seed"], 42);
  EXPECT_EQ(j["body"][0]["surface"]["zeta"], 0.75);
  EXPECT_EQ(load_case(write_case("ok", kCase), {"body.wall.surface.seed=7"}).bodies[0].surface.seed,
            7u);

  // The surface samples the generated field at the lattice sites (64 x 48 nodes).
  const SurfaceShape shape(c.bodies[0]);
  const auto h = self_affine_field({0.75, 2e-4, 42}, 64, 48, kDx);
  for (int k = 0; k < 48; k += 5)
    for (int i = 0; i < 64; i += 3) {
      const double x = (i + 0.5) * kDx, z = (k + 0.5) * kDx;
      EXPECT_NEAR(shape.height(x, z), 1e-4 + h[i + 64 * k], 1e-15);
      // Periodic over the body: one period on in x or z is the same height.
      EXPECT_NEAR(shape.height(x + 3.2e-3, z), shape.height(x, z), 1e-15);
      EXPECT_NEAR(shape.height(x, z + 2.4e-3), shape.height(x, z), 1e-15);
    }

  Particles p;
  build_bodies(c, p);
  const double bottom = surface_lowest(s) - s.thickness;
  std::map<std::pair<long, long>, double> top;  // column (i, k) -> highest site
  for (std::size_t n = 0; n < p.size(); ++n) {
    EXPECT_LT(p.y[n], shape.height(p.x[n], p.z[n]));
    EXPECT_GE(p.y[n], bottom - 1e-12);
    const std::pair<long, long> col{std::lround(p.x[n] / kDx - 0.5), std::lround(p.z[n] / kDx - 0.5)};
    auto [it, fresh] = top.try_emplace(col, p.y[n]);
    it->second = std::max(it->second, p.y[n]);
  }
  ASSERT_EQ(top.size(), 64u * 48u);  // every column of the periodic domain has its wall
  for (const auto& [col, y] : top)
    EXPECT_GE(y + kDx, 1e-4 + h[col.first + 64 * col.second] - 1e-12);
}

TEST(SelfAffineCase, BadValuesNameTheKey) {
  std::string text = replaced(kCase, "zeta = 0.75", "zeta = 1.2");
  std::string path = write_case("zeta", text);
  std::string msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "zeta = 1.2")) + ":");
  EXPECT_HAS(msg, "key 'body.wall.surface.zeta': expected a number with 0 < zeta < 1");
  EXPECT_HAS(msg, "got 1.2");

  text = replaced(kCase, "zeta = 0.75", "zeta = 0.0");
  EXPECT_HAS(error_of(write_case("zeta0", text)), "key 'body.wall.surface.zeta'");

  text = replaced(kCase, "delta = 2.0e-4", "delta = -1.0e-4");
  path = write_case("delta", text);
  msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "delta = -1.0e-4")) + ":");
  EXPECT_HAS(msg, "key 'body.wall.surface.delta': expected a positive number");

  text = replaced(kCase, "seed = 42\n", "");
  path = write_case("seed_missing", text);
  msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "[body.surface]")) + ":");
  EXPECT_HAS(msg, "key 'body.wall.surface.seed': required, expected a non-negative integer");

  text = replaced(kCase, "seed = 42", "seed = 4.5");
  EXPECT_HAS(error_of(write_case("seed_float", text)),
             "key 'body.wall.surface.seed': expected a non-negative integer");

  text = replaced(kCase, "delta = 2.0e-4\n", "");
  EXPECT_HAS(error_of(write_case("delta_missing", text)),
             "key 'body.wall.surface.delta': required");

  text = replaced(kCase, "type = \"self-affine\"", "type = \"flat\"");
  EXPECT_HAS(error_of(write_case("foreign", text)),
             "key 'body.wall.surface.zeta': only used with type = \"self-affine\"");

  // The lateral extent must be a whole number of spacings (the field is periodic over it).
  text = replaced(kCase, "material = \"rock\"\n[body.surface]",
                  "material = \"rock\"\nlo = [0.0, 0.0, 0.0]\nhi = [3.175e-3, 0.0, 2.4e-3]\n"
                  "[body.surface]");
  msg = error_of(write_case("extent", text));
  EXPECT_HAS(msg, "key 'body.wall.hi'");
  EXPECT_HAS(msg, "whole number of particles.dx");

  // A wall whose relief (base +- delta) leaves the closed y range is caught at parse time.
  text = replaced(kCase, "delta = 2.0e-4", "delta = 1.0e-3");
  EXPECT_HAS(error_of(write_case("too_tall", text)), "outside the non-periodic domain");
}

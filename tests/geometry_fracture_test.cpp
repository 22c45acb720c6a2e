// Fracture bodies (geometry/fracture.hpp): aperture measured from the generated particles,
// wall depth, inclination, periodic continuation, case-file checks; and oriented bars on an
// inclined surface (bars parallel / perpendicular to the downhill direction).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include <fmt/format.h>

#include "case_test_util.hpp"
#include "geometry/bodies.hpp"
#include "geometry/fracture.hpp"
#include "io/case_file.hpp"

using namespace pfsph;
using case_test::error_of;
using case_test::fracture_case;
using case_test::write_case;

namespace {

constexpr double kDx = 2e-4, kH = 6.84e-4, kB = 2e-3;

Particles build(const std::string& name, const std::string& text, CaseConfig* out = nullptr) {
  const CaseConfig c = load_case(write_case("geometry_fracture", name, text));
  Particles p;
  build_bodies(c, p);
  if (out) *out = c;
  return p;
}

struct Column {
  double top1 = -1e300, bottom2 = 1e300;
  int n1 = 0, n2 = 0;
};

std::set<std::tuple<long, long, long>> sites(const Particles& p, const CaseConfig& c) {
  std::set<std::tuple<long, long, long>> s;
  for (std::size_t i = 0; i < p.n_local; ++i)
    s.emplace(std::lround((p.x[i] - c.lo.x) / kDx - 0.5), std::lround((p.y[i] - c.lo.y) / kDx - 0.5),
              std::lround((p.z[i] - c.lo.z) / kDx - 0.5));
  return s;
}

}  // namespace

TEST(Fracture, FlatWallsApertureAndDepth) {
  const Particles p = build("flat", fracture_case("roughness = \"flat\""));
  // Each column: wall 1 below z = 0, wall 2 above z = b; the gap between the outermost
  // particle centres is b + dx (each particle stands for a dx cube): aperture = b.
  std::map<std::pair<long, long>, Column> cols;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    ASSERT_EQ(p.kind[i], Kind::solid);
    ASSERT_FALSE(p.z[i] > 0 && p.z[i] < kB) << "solid inside the aperture at z = " << p.z[i];
    Column& c = cols[{std::lround(p.x[i] / kDx - 0.5), std::lround(p.y[i] / kDx - 0.5)}];
    if (p.z[i] < 0) c.top1 = std::max(c.top1, p.z[i]), ++c.n1;
    else c.bottom2 = std::min(c.bottom2, p.z[i]), ++c.n2;
  }
  EXPECT_EQ(cols.size(), 40u * 30u);  // width x length columns
  for (const auto& [key, c] : cols) {
    EXPECT_NEAR(c.bottom2 - c.top1 - kDx, kB, 1e-9);
    // Default thickness: ceil(h/dx) = 4 layers, at least h deep.
    EXPECT_EQ(c.n1, 4);
    EXPECT_EQ(c.n2, 4);
    EXPECT_GE(c.n1 * kDx, kH);
  }
  EXPECT_EQ(p.n_local, 40u * 30u * 8u);
}

TEST(Fracture, MatedRoughWallsKeepTheApertureEverywhere) {
  const Particles p = build("mated", fracture_case(R"(roughness = "self-affine"
zeta = 0.75
delta = 1.0e-3
seed = 3)",
                                                   3.0e-3));
  // Wall 1 and wall 2 are told apart by which side of the (shifted) gap they lie on: sort each
  // column's z and find the one jump larger than dx.
  std::map<std::pair<long, long>, std::vector<double>> zs;
  for (std::size_t i = 0; i < p.n_local; ++i)
    zs[{std::lround(p.x[i] / kDx - 0.5), std::lround(p.y[i] / kDx - 0.5)}].push_back(p.z[i]);
  EXPECT_EQ(zs.size(), 40u * 30u);
  double lowest_top = 1e300, highest_top = -1e300;
  for (auto& [key, z] : zs) {
    std::sort(z.begin(), z.end());
    int jumps = 0;
    for (std::size_t k = 1; k < z.size(); ++k) {
      const double step = z[k] - z[k - 1];
      if (step > 1.5 * kDx) {
        ++jumps;
        EXPECT_NEAR(step - kDx, kB, 1e-9) << "column " << key.first << "," << key.second;
        lowest_top = std::min(lowest_top, z[k - 1]);
        highest_top = std::max(highest_top, z[k - 1]);
      } else {
        EXPECT_NEAR(step, kDx, 1e-9);
      }
    }
    EXPECT_EQ(jumps, 1);
  }
  // The walls are rough: the gap moves by several spacings over the fracture.
  EXPECT_GT(highest_top - lowest_top, 4 * kDx);
  EXPECT_LE(highest_top - lowest_top, 2 * 1.0e-3 + 1e-9);
}

TEST(Fracture, IndependentWallsDifferAndFollowBacking) {
  const std::string rough = R"(roughness = "self-affine"
zeta = 0.75
delta = 4.0e-4
seed = 3
walls = "independent")";
  CaseConfig c;
  const Particles p = build("independent", fracture_case(rough + "\nbacking = \"follow\""), &c);
  // follow: every column of each wall is exactly `thickness` deep (4 layers), whatever h.
  const FractureShape shape(c.bodies[0].fracture, kDx);
  std::map<std::pair<long, long>, std::pair<int, int>> n;
  double gap_min = 1e300, gap_max = -1e300;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const Vec3 l = shape.frame().to_local({p.x[i], p.y[i], p.z[i]});
    const int wall = shape.wall_at_local(l);
    ASSERT_NE(wall, 0);
    auto& e = n[{std::lround(p.x[i] / kDx - 0.5), std::lround(p.y[i] / kDx - 0.5)}];
    (wall == 1 ? e.first : e.second)++;
    const double gap = shape.wall2_bottom(l.x, l.y) - shape.wall1_top(l.x, l.y);
    gap_min = std::min(gap_min, gap), gap_max = std::max(gap_max, gap);
  }
  for (const auto& [key, e] : n) {
    EXPECT_EQ(e.first, 4);
    EXPECT_EQ(e.second, 4);
  }
  EXPECT_GT(gap_max - gap_min, 2e-4);  // independent walls: the aperture varies
  // A flat facing wall with a rough first one.
  const Particles q = build("half-rough", fracture_case(rough + "\nfacing_roughness = \"flat\""));
  for (std::size_t i = 0; i < q.n_local; ++i)
    if (q.z[i] > kB / 2) { EXPECT_GT(q.z[i], kB) << "the flat facing wall starts at z = b"; }
}

TEST(Fracture, InclinationRotatesTheWalls) {
  const double phi = 30.0;
  CaseConfig c;
  const Particles p = build(
      "inclined", fracture_case(fmt::format("inclination_deg = {}", phi), 6e-3, 4e-3), &c);
  const FractureShape shape(c.bodies[0].fracture, kDx);
  // Exactly the lattice sites whose rotated local coordinates fall in a wall slab:
  // 0 <= u < width, 0 <= v < length, -t <= w < 0 or b <= w < b + t.
  const double t = c.bodies[0].fracture.thickness;
  std::size_t expected = 0;
  for (int k = 0; k < int(std::lround((c.hi.z - c.lo.z) / kDx)); ++k)
    for (int j = 0; j < int(std::lround((c.hi.y - c.lo.y) / kDx)); ++j) {
      const Vec3 l = shape.frame().to_local({1e-4, c.lo.y + (j + 0.5) * kDx, c.lo.z + (k + 0.5) * kDx});
      if (l.y >= 0 && l.y < 6e-3 && ((l.z >= -t && l.z < 0) || (l.z >= kB && l.z < kB + t))) expected += 40;
    }
  EXPECT_EQ(p.n_local, expected);
  double ylo = 1e300, yhi = -1e300;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const Vec3 l = shape.frame().to_local({p.x[i], p.y[i], p.z[i]});
    EXPECT_FALSE(l.z >= 0 && l.z < kB) << "solid in the aperture";
    EXPECT_NE(shape.wall_at_local(l), 0);
    ylo = std::min(ylo, p.y[i]), yhi = std::max(yhi, p.y[i]);
  }
  const double n = double(p.n_local);
  // The vertical extent of the tilted slabs: L cos(phi) + (2 t + b) sin(phi).
  const double a = phi * M_PI / 180;
  EXPECT_NEAR(yhi - ylo, 6e-3 * std::cos(a) + (2 * t + kB) * std::sin(a), 2 * kDx);
  // Count: the two rotated slabs of 4 dx each, within the staircase's rounding.
  EXPECT_NEAR(n, 40.0 * 30.0 * 8.0, 0.03 * 40 * 30 * 8);
  // Vertical and inclined fractures agree on the local frame at phi = 0.
  const FractureFrame f0(FractureSpec{});
  const Vec3 r{1e-3, 2e-3, 3e-3};
  EXPECT_NEAR(f0.to_local(r).y, 2e-3, 1e-15);
  const Vec3 back = shape.frame().to_global(shape.frame().to_local(r));
  EXPECT_NEAR(back.y, r.y, 1e-15);
  EXPECT_NEAR(back.z, r.z, 1e-15);
}

TEST(Fracture, RoughWallsContinueAcrossThePeriodicWidth) {
  // Shifting the fracture by k dx along the periodic x axis shifts its particles by k dx,
  // wrapped: no seam where the height field's period meets the domain boundary.
  const std::string rough = R"(roughness = "self-affine"
zeta = 0.75
delta = 1.0e-3
seed = 11)";
  CaseConfig ca, cb;
  const std::string text = fracture_case(rough, 3e-3);
  const Particles a = build("periodic-a", text, &ca);
  const Particles b =
      build("periodic-b", case_test::replaced(text, "origin = [0.0, 0.0, 0.0]", "origin = [1.4e-3, 0.0, 0.0]"), &cb);
  ASSERT_EQ(a.n_local, b.n_local);
  std::set<std::tuple<long, long, long>> shifted;
  for (const auto& [i, j, k] : sites(a, ca)) shifted.emplace((i + 7) % 40, j, k);
  EXPECT_TRUE(shifted == sites(b, cb));
  // And the wall surface at the last column continues smoothly into the first: the height
  // step across the boundary is no larger than the largest step inside.
  const FractureShape shape(ca.bodies[0].fracture, kDx);
  double inside = 0;
  for (int i = 0; i + 1 < 40; ++i)
    inside = std::max(inside, std::abs(shape.wall1_top((i + 1.5) * kDx, 1e-3) -
                                       shape.wall1_top((i + 0.5) * kDx, 1e-3)));
  EXPECT_LE(std::abs(shape.wall1_top(0.5 * kDx, 1e-3) - shape.wall1_top(39.5 * kDx, 1e-3)),
            inside + 1e-12);
}

// Walls one period long on a periodic y hold every layer of y once, wherever their ends lie:
// on site positions too (the site at the far end and its image at the near one could both
// round out: a hole one layer wide across both walls at the seam). 50 layers of y.
TEST(Fracture, WallsOnePeriodLongHoldEveryLayerWhereverTheirEndsLie) {
  using case_test::replaced;
  const std::string base = replaced(replaced(fracture_case("roughness = \"flat\""), "periodic = [true, false, false]",
                                             "periodic = [true, true, false]"),
                                    "length = 6.0e-3", "length = 1.0e-2");
  std::size_t row = 0;
  for (int k = 0; k <= 40; ++k) {
    const double oy = -3.05e-3 + k * 0.25 * kDx;  // ends on, between and beside the sites
    CaseConfig c;
    const Particles p = build(fmt::format("one-period-{}", k),
                              replaced(base, "origin = [0.0, 0.0, 0.0]", fmt::format("origin = [0.0, {:.17g}, 0.0]", oy)), &c);
    std::map<long, std::size_t> layers;
    for (const auto& [i, j, kk] : sites(p, c)) ++layers[j];
    EXPECT_EQ(layers.size(), 50u) << "origin.y = " << oy;
    if (row == 0) row = layers.begin()->second;
    for (const auto& [j, n] : layers) EXPECT_EQ(n, row) << "layer " << j << ", origin.y = " << oy;
  }
}

TEST(Fracture, CaseFileChecks) {
  using case_test::replaced;
  const std::string ok = fracture_case("roughness = \"flat\"");
  const std::string thin = write_case("geometry_fracture", "thin", replaced(ok, "aperture = 2.0e-3", "aperture = 2.0e-3\nthickness = 4e-4"));
  EXPECT_HAS(error_of(thin), "key 'body.frac.fracture.thickness': expected at least h = 0.000684");
  const std::string narrow = write_case("geometry_fracture", "narrow", replaced(ok, "width = 8.0e-3", "width = 6.0e-3"));
  EXPECT_HAS(error_of(narrow), "periodic along x");
  const std::string fluid = write_case("geometry_fracture", "fluid", replaced(replaced(ok, "kind = \"solid\"", "kind = \"fluid\""), "material = \"rock\"\n[body.fracture]", "[body.fracture]"));
  EXPECT_HAS(error_of(fluid), "a fracture's walls are solid");
  const std::string seedless = write_case("geometry_fracture", "seedless", replaced(ok, "roughness = \"flat\"", "roughness = \"self-affine\"\nzeta = 0.7\ndelta = 1e-4"));
  EXPECT_HAS(error_of(seedless), "key 'body.frac.fracture.seed': required");
  const std::string stray = write_case("geometry_fracture", "stray", replaced(ok, "roughness = \"flat\"", "zeta = 0.7"));
  EXPECT_HAS(error_of(stray), "only used when a wall has roughness = \"self-affine\"");
  const std::string facing = write_case("geometry_fracture", "facing", replaced(ok, "roughness = \"flat\"", "facing_seed = 3"));
  EXPECT_HAS(error_of(facing), "only used with walls = \"independent\"");
  // The resolved set echoes the fracture.
  const CaseConfig c = load_case(write_case("geometry_fracture", "echo", ok));
  const auto j = case_to_json(c);
  EXPECT_EQ(j["body"][0]["fracture"]["aperture"].get<double>(), 2e-3);
  EXPECT_NEAR(j["body"][0]["fracture"]["thickness"].get<double>(), 8e-4, 1e-15);
}

// Chapter 4.10: droplets on inclined surfaces with bars parallel or perpendicular to the
// flow. The surface is tilted about z, so the downhill direction is local x: bars_along =
// "x" runs the bars downhill (parallel to the flow), "z" across it.
TEST(InclinedBars, BarsRunParallelOrPerpendicularToTheDownhillDirection) {
  for (const std::string along : {"x", "z"}) {
    BodySpec b;
    b.name = "bars";
    b.kind = "solid";
    b.shape = "surface";
    b.lo = {0, 0, 0};
    b.hi = {2e-3, 0, 2e-3};
    b.surface.type = "bars";
    b.surface.H = 1e-4;
    b.surface.l = 1e-4;
    b.surface.d = 1.5e-4;
    b.surface.thickness = 2e-4;
    b.surface.bars_along = along;
    b.surface.inclination_deg = 35;
    const SurfaceFrame f(b);
    // Probe half-way up the bars, on a grid of local (x, z): solid = on a bar.
    auto on_bar = [&](double xl, double zl) {
      return inside_body(b, f.to_global({xl, b.surface.base - b.surface.H / 2, zl}), 5e-5);
    };
    int changes_x = 0, changes_z = 0;
    for (int a = 0; a < 40; ++a)
      for (int k = 0; k + 1 < 40; ++k) {
        const double s = (a + 0.5) * 5e-5, t0 = (k + 0.5) * 5e-5, t1 = (k + 1.5) * 5e-5;
        changes_x += on_bar(t0, s) != on_bar(t1, s);  // moving downhill
        changes_z += on_bar(s, t0) != on_bar(s, t1);  // moving across the slope
      }
    // A global point half-way up the bar really is below the tilted top: the frame rotates.
    const Vec3 g = f.to_global({1e-3, -5e-5, 1e-3});
    EXPECT_GT(std::abs(g.y - (-5e-5)), 1e-4) << "the surface is tilted";
    if (along == "x") {
      EXPECT_EQ(changes_x, 0) << "bars along x: no bar edge crossed moving downhill";
      EXPECT_GT(changes_z, 40 * 10);
    } else {
      EXPECT_EQ(changes_z, 0) << "bars along z: no bar edge crossed moving across the slope";
      EXPECT_GT(changes_x, 40 * 10);
    }
  }
}

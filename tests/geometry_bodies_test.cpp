// Bodies on the global lattice: counts, no duplicates, surface shapes, overlaps.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "geometry/bodies.hpp"
#include "geometry/lattice.hpp"
#include "geometry/surfaces.hpp"
#include "io/case_file.hpp"

using namespace pfsph;

namespace {

constexpr double kDx = 5e-5;

CaseConfig domain(Vec3 lo, Vec3 hi) {
  CaseConfig c;
  c.file = "test.toml";
  c.lo = lo;
  c.hi = hi;
  c.dx = kDx;
  c.h = 3.42 * kDx;
  return c;
}

BodySpec box(const std::string& name, Vec3 lo, Vec3 hi, int line = 10) {
  BodySpec b;
  b.name = name;
  b.lo = lo;
  b.hi = hi;
  b.source_line = line;
  return b;
}

BodySpec sphere(const std::string& name, Vec3 c, double r) {
  BodySpec b;
  b.name = name;
  b.shape = "sphere";
  b.center = c;
  b.radius = r;
  return b;
}

BodySpec surface(const std::string& type, Vec3 lo, Vec3 hi) {
  BodySpec b = box("s", lo, hi);
  b.kind = "solid";
  b.shape = "surface";
  b.surface.type = type;
  b.surface.thickness = 5 * kDx;
  return b;
}

// Lattice indices of every particle; fails on a position off the lattice.
std::set<std::tuple<long, long, long>> sites(const CaseConfig& c, const Particles& p) {
  std::set<std::tuple<long, long, long>> s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double f[3] = {(p.x[i] - c.lo.x) / c.dx - 0.5, (p.y[i] - c.lo.y) / c.dx - 0.5,
                   (p.z[i] - c.lo.z) / c.dx - 0.5};
    for (double v : f) EXPECT_NEAR(v, std::round(v), 1e-6);
    s.emplace(std::lround(f[0]), std::lround(f[1]), std::lround(f[2]));
  }
  return s;
}

std::string build_error(const CaseConfig& c) {
  Particles p;
  try {
    build_bodies(c, p);
  } catch (const CaseError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no CaseError";
  return "";
}

}  // namespace

TEST(Lattice, SitesAnchoredAtDomainLo) {
  CaseConfig c = domain({-1e-3, 0, 0}, {1e-3, 1.02e-3, 1.0e-3 + 0.7 * kDx});
  Lattice lat(c);
  EXPECT_EQ(lat.n[0], 40);
  EXPECT_EQ(lat.n[1], 20);  // 20.4 spacings: site 20 would sit at 20.5 dx > hi
  EXPECT_EQ(lat.n[2], 21);  // 20.7 spacings: site 20 at 20.5 dx < hi
  EXPECT_DOUBLE_EQ(lat.site(0, 0, 0).x, -1e-3 + 0.5 * kDx);
}

TEST(Bodies, BoxCountMatchesAnalyticalWithinRounding) {
  CaseConfig c = domain({0, 0, 0}, {2e-3, 2e-3, 2e-3});
  const Vec3 lo{1.13e-4, 2.0e-4, 3.37e-4}, hi{1.143e-3, 7.21e-4, 1.1e-3};
  c.bodies.push_back(box("b", lo, hi));
  Particles p;
  build_bodies(c, p);
  // Per axis the count of sites in [lo, hi) is L/dx rounded one way or the other.
  double lo_count = 1, hi_count = 1;
  for (int a = 0; a < 3; ++a) {
    lo_count *= std::floor((hi[a] - lo[a]) / kDx);
    hi_count *= std::ceil((hi[a] - lo[a]) / kDx);
  }
  EXPECT_GE(double(p.size()), lo_count);
  EXPECT_LE(double(p.size()), hi_count);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_TRUE(p.x[i] >= lo.x && p.x[i] < hi.x && p.y[i] >= lo.y && p.y[i] < hi.y &&
                p.z[i] >= lo.z && p.z[i] < hi.z);
    EXPECT_EQ(p.kind[i], Kind::fluid);
  }
  // An aligned box gives the exact count.
  c.bodies = {box("b", {0, 0, 0}, {20 * kDx, 10 * kDx, 7 * kDx})};
  Particles q;
  build_bodies(c, q);
  EXPECT_EQ(q.size(), 20u * 10u * 7u);
}

// A box one period long on a periodic axis holds every site of that axis once, wherever
// its faces lie: also on site positions, where a site at hi and its image at lo could both
// round out (the wall then had a hole one layer wide at the seam). 40 sites along z.
TEST(Bodies, ABoxOnePeriodLongHoldsEverySiteWhereverItsFacesLie) {
  CaseConfig c = domain({0, 0, 0}, {1e-3, 1e-3, 40 * kDx});
  c.periodic[2] = true;
  for (int k = 0; k <= 40; ++k) {
    const double lo_z = -1.05e-3 + k * 0.25 * kDx;  // on, between and beside the sites
    c.bodies = {box("w", {0, 0, lo_z}, {kDx, kDx, lo_z + 40 * kDx})};
    Particles p;
    build_bodies(c, p);
    EXPECT_EQ(sites(c, p).size(), 40u) << "lo.z = " << lo_z;
    EXPECT_EQ(p.size(), 40u) << "lo.z = " << lo_z;
  }
  // Far longer than the period: the same 40 sites, visited over one period (a box 2 km long
  // was refused for the sites of its bounds).
  c.bodies = {box("w", {0, 0, -1e3}, {kDx, kDx, 1e3})};
  Particles p;
  build_bodies(c, p);
  EXPECT_EQ(p.size(), 40u);
  // So is a cylinder along that axis: 2 km long, the sites of one period's length.
  BodySpec cyl;
  cyl.name = "c";
  cyl.shape = "cylinder";
  cyl.axis = 2;
  cyl.center = {5e-4, 5e-4, 1e-3};
  cyl.radius = 2e-4;
  cyl.length = 40 * kDx;
  c.bodies = {cyl};
  Particles one;
  build_bodies(c, one);
  cyl.length = 2e3;
  c.bodies = {cyl};
  Particles far;
  build_bodies(c, far);
  EXPECT_GT(one.size(), 40u);
  EXPECT_EQ(far.size(), one.size());
}

TEST(Bodies, SphereCountMatchesVolume) {
  CaseConfig c = domain({-1e-3, -1e-3, -1e-3}, {1e-3, 1e-3, 1e-3});
  for (double r : {4e-4, 5e-4, 7.3e-4}) {
    for (Vec3 center : {Vec3{0, 0, 0}, Vec3{1.7e-5, -3.1e-5, 2.2e-5}}) {
      c.bodies = {sphere("d", center, r)};
      Particles p;
      build_bodies(c, p);
      const double expected = 4.0 / 3.0 * M_PI * std::pow(r / kDx, 3);
      // Lattice rounding of a sphere of R = 8..15 dx: well under 2 %.
      EXPECT_NEAR(p.size() / expected, 1.0, 0.02) << "r = " << r;
      for (std::size_t i = 0; i < p.size(); ++i)
        EXPECT_LE(norm(Vec3{p.x[i], p.y[i], p.z[i]} - center), r + 1e-15);
    }
  }
}

// A sphere centred on a lattice site with a radius of a whole number of dx: the sites
// exactly on it belong to it (|r - c| <= R), on every side alike. R = 5 dx holds the 515
// integer points with |n| <= 5 (coordinates' round-off dropped 9 of them, all on + sides).
TEST(Bodies, SphereKeepsTheSitesOnItsSurfaceOnEverySide) {
  CaseConfig c = domain({0, 0, 0}, {1e-3, 1e-3, 1e-3});
  const Vec3 center{4.75e-4, 4.75e-4, 4.75e-4};  // a site: lo + (9 + 1/2) dx
  c.bodies = {sphere("d", center, 5 * kDx)};
  Particles p;
  build_bodies(c, p);
  EXPECT_EQ(p.size(), 515u);
  Vec3 mean{};
  for (std::size_t i = 0; i < p.size(); ++i) mean = mean + (Vec3{p.x[i], p.y[i], p.z[i]} - center);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(mean[a] / double(p.size()), 0.0, 1e-12 * kDx);
}

BodySpec cylinder(const std::string& name, Vec3 c, double r, int axis, double length) {
  BodySpec b = sphere(name, c, r);
  b.shape = "cylinder";
  b.axis = axis;
  b.length = length;
  return b;
}

TEST(Bodies, CylinderCountMatchesVolumeOnEveryAxis) {
  CaseConfig c = domain({-1e-3, -1e-3, -1e-3}, {1e-3, 1e-3, 1e-3});
  for (int axis = 0; axis < 3; ++axis) {
    // The lattice sites are at (k + 1/2) dx: a centre on a site boundary along the axis and
    // a length of 6 dx put both ends between sites, i.e. exactly 6 layers.
    Vec3 center{1.3e-5, -2.1e-5, 0.7e-5};
    center[axis] = 0;
    const double r = 6e-4, length = 6 * kDx;
    c.bodies = {cylinder("disc", center, r, axis, length)};
    Particles p;
    build_bodies(c, p);
    std::set<long> layers;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 d = Vec3{p.x[i], p.y[i], p.z[i]} - center;
      const double along = d[axis];
      EXPECT_LE(dot(d, d) - along * along, r * r * (1 + 1e-12));
      EXPECT_LT(std::abs(along), 0.5 * length);
      layers.insert(std::lround(along / kDx - 0.5));
    }
    EXPECT_EQ(layers.size(), 6u) << "axis " << axis;
    // Lattice rounding of a disc of R = 12 dx: under 2 % of pi R^2 per layer.
    const double expected = M_PI * std::pow(r / kDx, 2) * 6;
    EXPECT_NEAR(p.size() / expected, 1.0, 0.02) << "axis " << axis;
  }
}

// A cylinder one period long along a periodic axis holds every layer of that axis once,
// wherever its ends lie: on site positions too (as for boxes above: the site at the upper
// end and its image at the lower could both round out, a hole one layer wide at the seam).
TEST(Bodies, ACylinderOnePeriodLongHoldsEveryLayerWhereverItsEndsLie) {
  CaseConfig c = domain({0, 0, 0}, {1e-3, 1e-3, 40 * kDx});
  c.periodic[2] = true;
  std::size_t disc = 0;
  for (int k = 0; k <= 40; ++k) {
    const double center_z = -1.05e-3 + k * 0.25 * kDx;  // ends on, between and beside the sites
    c.bodies = {cylinder("c", {5e-4, 5e-4, center_z}, 2e-4, 2, 40 * kDx)};
    Particles p;
    build_bodies(c, p);
    std::map<long, std::size_t> layers;
    for (const auto& [i, j, kk] : sites(c, p)) ++layers[kk];
    EXPECT_EQ(layers.size(), 40u) << "center.z = " << center_z;
    if (disc == 0) disc = layers.begin()->second;
    for (const auto& [kk, n] : layers) EXPECT_EQ(n, disc) << "layer " << kk << ", center.z = " << center_z;
    EXPECT_EQ(p.size(), 40 * disc) << "center.z = " << center_z;
  }
}

TEST(Bodies, VelocityAndMaterial) {
  CaseConfig c = domain({0, 0, 0}, {1e-3, 1e-3, 1e-3});
  BodySpec w = box("w", {0, 0, 0}, {1e-3, 2e-4, 1e-3});
  w.kind = "solid";
  w.material_index = 3;
  BodySpec f = box("f", {0, 3e-4, 0}, {1e-3, 5e-4, 1e-3});
  f.velocity = {0.1, -0.2, 0.3};
  c.bodies = {w, f};
  Particles p;
  build_bodies(c, p);
  ASSERT_EQ(p.size(), 2u * 20 * 4 * 20);
  EXPECT_EQ(p.kind.front(), Kind::solid);
  EXPECT_EQ(p.material.front(), 3);
  EXPECT_DOUBLE_EQ(p.vx.front(), 0.0);
  EXPECT_EQ(p.kind.back(), Kind::fluid);
  EXPECT_EQ(p.material.back(), 0);
  EXPECT_DOUBLE_EQ(p.vy.back(), -0.2);
  EXPECT_DOUBLE_EQ(p.vz.back(), 0.3);
}

TEST(Bodies, EveryShippedCaseLoads) {
  // Every example in cases/ and every validation case parses and passes the case checks, so
  // none of them rots when a key changes; the small Richards example also builds as documented.
  const std::filesystem::path root(PFSPH_SOURCE_DIR);
  int n = 0;
  for (const char* sub : {"cases", "validation/cases"})
    for (const auto& e : std::filesystem::directory_iterator(root / sub)) {
      if (e.path().extension() != ".toml") continue;
      SCOPED_TRACE(e.path().string());
      EXPECT_NO_THROW(load_case(e.path().string()));
      ++n;
    }
  EXPECT_GE(n, 20);
  CaseConfig imb = load_case((root / "cases" / "droplet-imbibition.toml").string());
  Particles p;
  build_bodies(imb, p);
  EXPECT_EQ(p.count(Kind::solid), 30u * 7 * 30);
  EXPECT_NEAR(p.count(Kind::fluid) / (4.0 / 3.0 * M_PI * 125.0), 1.0, 0.06);  // R = 5 dx
  EXPECT_TRUE(imb.materials[0].porous);
}

TEST(Bodies, ShippedCasesHaveNoDuplicatesAndExpectedCounts) {
  const std::filesystem::path dir = std::filesystem::path(PFSPH_SOURCE_DIR) / "cases";
  for (const char* name : {"droplet-flat", "young-laplace", "contact-angle",
                           "rough-droplet-blocks", "bench-block"}) {
    SCOPED_TRACE(name);
    CaseConfig c = load_case((dir / (std::string(name) + ".toml")).string());
    Particles p;
    build_bodies(c, p);
    EXPECT_EQ(sites(c, p).size(), p.size());
  }
  CaseConfig flat = load_case((dir / "droplet-flat.toml").string());
  Particles pf;
  build_bodies(flat, pf);
  EXPECT_EQ(pf.count(Kind::solid), 48u * 5 * 48);
  EXPECT_NEAR(pf.count(Kind::fluid) / (4.0 / 3.0 * M_PI * 1000.0), 1.0, 0.02);
  // One empty lattice layer between the slab top and the droplet's lowest sites.
  double top_solid = -1, low_fluid = 1;
  for (std::size_t i = 0; i < pf.size(); ++i) {
    if (pf.kind[i] == Kind::solid) top_solid = std::max(top_solid, pf.y[i]);
    else low_fluid = std::min(low_fluid, pf.y[i]);
  }
  EXPECT_NEAR(low_fluid - top_solid, 2 * flat.dx, 1e-12);

  // The benchmark sizes documented in the case file.
  const std::string bench = (dir / "bench-block.toml").string();
  Particles pb;
  build_bodies(load_case(bench), pb);
  EXPECT_EQ(pb.count(Kind::fluid), 47u * 47 * 47);
  EXPECT_EQ(pb.count(Kind::solid), 57u * 57 * 57 - 47u * 47 * 47);
  Particles pl;
  build_bodies(load_case(bench, {"body.water.hi=[1.48e-2,1.48e-2,1.48e-2]",
                                 "domain.hi=[1.58e-2,1.58e-2,1.58e-2]"}),
               pl);
  EXPECT_EQ(pl.count(Kind::fluid), 405224u);
  EXPECT_EQ(pl.size(), 592704u);
}

TEST(Surfaces, BarsHeights) {
  BodySpec b = surface("bars", {1e-4, 0, 2e-4}, {2e-3, 1e-3, 2e-3});
  b.surface.base = 5e-4;
  b.surface.H = 2e-4;
  b.surface.l = 1.5e-4;
  b.surface.d = 2e-4;
  SurfaceShape s(b);
  // Pattern from lo.x: bar on [0, 0.15) mm, gap on [0.15, 0.35) mm, repeat.
  EXPECT_DOUBLE_EQ(s.height(1e-4 + 0.1e-4, 0.5e-3), 5e-4);
  EXPECT_DOUBLE_EQ(s.height(1e-4 + 1.6e-4, 0.5e-3), 3e-4);
  EXPECT_DOUBLE_EQ(s.height(1e-4 + 3.4e-4, 0.5e-3), 3e-4);
  EXPECT_DOUBLE_EQ(s.height(1e-4 + 3.6e-4, 0.5e-3), 5e-4);
  EXPECT_DOUBLE_EQ(s.height(1e-4 + 3 * 3.5e-4 + 1e-4, 1.9e-3), 5e-4);  // independent of z
  b.surface.bars_along = "x";  // now the pattern runs along z
  SurfaceShape sx(b);
  EXPECT_DOUBLE_EQ(sx.height(1e-4 + 1.6e-4, 2e-4 + 0.1e-4), 5e-4);
  EXPECT_DOUBLE_EQ(sx.height(1e-4 + 0.1e-4, 2e-4 + 2e-4), 3e-4);
}

TEST(Surfaces, BlocksHeights) {
  BodySpec b = surface("blocks", {0, 0, 0}, {2e-3, 1e-3, 2e-3});
  b.surface.base = 5e-4;
  b.surface.H = 2e-4;
  b.surface.l = 1.5e-4;
  b.surface.d = 2e-4;
  SurfaceShape s(b);
  EXPECT_DOUBLE_EQ(s.height(1e-4, 1e-4), 5e-4);            // on a block
  EXPECT_DOUBLE_EQ(s.height(1e-4, 2e-4), 3e-4);            // gap in z
  EXPECT_DOUBLE_EQ(s.height(2e-4, 1e-4), 3e-4);            // gap in x
  EXPECT_DOUBLE_EQ(s.height(3.5e-4 + 1e-4, 7e-4 + 1e-4), 5e-4);  // next blocks
}

TEST(Surfaces, SinusoidHeights) {
  BodySpec b = surface("sinusoidal", {0, 0, 0}, {2e-3, 1e-3, 2e-3});
  b.surface.base = 1.5e-4;
  b.surface.A = 2e-4;
  b.surface.T = 2.5e-4;
  SurfaceShape s(b);
  EXPECT_NEAR(s.height(0, 3e-4), 1.5e-4 + 1e-4, 1e-15);
  EXPECT_NEAR(s.height(2.5e-4 / 4, 3e-4), 1.5e-4, 1e-15);
  EXPECT_NEAR(s.height(2.5e-4 / 2, 7e-4), 1.5e-4 - 1e-4, 1e-15);
  b.surface.type = "dual-sinusoidal";
  SurfaceShape d(b);
  EXPECT_NEAR(d.height(0, 0), 1.5e-4 + 2e-4, 1e-15);
  EXPECT_NEAR(d.height(2.5e-4 / 2, 0), 1.5e-4, 1e-15);
  EXPECT_NEAR(d.height(2.5e-4 / 2, 2.5e-4 / 2), 1.5e-4 - 2e-4, 1e-15);
}

TEST(Surfaces, BuiltSitesFollowTheHeightField) {
  CaseConfig c = domain({0, 0, 0}, {1.4e-3, 1e-3, 1.4e-3});
  for (const char* type : {"bars", "blocks", "sinusoidal", "dual-sinusoidal"}) {
    SCOPED_TRACE(type);
    BodySpec b = surface(type, c.lo, c.hi);
    b.surface.base = 6e-4;
    b.surface.H = 2e-4, b.surface.l = 1.5e-4, b.surface.d = 2e-4;
    b.surface.A = 2e-4, b.surface.T = 2.5e-4;
    c.bodies = {b};
    Particles p;
    build_bodies(c, p);
    SurfaceShape s(c.bodies[0]);
    const double bottom = surface_lowest(b.surface) - b.surface.thickness;
    // Every site is below S and above the bottom; the highest site of each column is
    // within one spacing of S (no missing top layer).
    std::map<std::pair<double, double>, double> top;  // (x, z) of a column -> highest y
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double S = s.height(p.x[i], p.z[i]);
      EXPECT_LT(p.y[i], S);
      EXPECT_GE(p.y[i], bottom);
      auto [it, fresh] = top.try_emplace({p.x[i], p.z[i]}, p.y[i]);
      it->second = std::max(it->second, p.y[i]);
    }
    EXPECT_EQ(top.size(), 28u * 28u);
    for (const auto& [xz, y] : top) EXPECT_GE(y + kDx, s.height(xz.first, xz.second) - 1e-12);
  }
}

TEST(Surfaces, InclinedFlatSlab) {
  CaseConfig c = domain({0, 0, 0}, {3e-3, 3e-3, 1e-3});
  BodySpec b = surface("flat", {2e-4, 0, 0}, {2.2e-3, 3e-3, 1e-3});
  b.surface.base = 2e-3;
  b.surface.inclination_deg = 30;
  c.bodies = {b};
  Particles p;
  build_bodies(c, p);
  const SurfaceFrame f(c.bodies[0]);
  const double thick = b.surface.thickness;
  // Every site lies in the rotated slab (so well within dx/2 sqrt(3) of it).
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 l = f.to_local({p.x[i], p.y[i], p.z[i]});
    EXPECT_GE(l.y, b.surface.base - thick);
    EXPECT_LT(l.y, b.surface.base);
    EXPECT_GE(l.x, b.lo.x);
    EXPECT_LT(l.x, b.hi.x);
  }
  // No gaps: every point at mid-depth has a site within dx/2 sqrt(3) (half a cell diagonal).
  const double reach = kDx / 2 * std::sqrt(3.0) + 1e-12;
  for (double u = 3e-4; u < 2.1e-3; u += 0.37 * kDx) {
    const Vec3 q = f.to_global({u, b.surface.base - thick / 2, 0.5e-3 + 0.2 * kDx});
    double best = 1;
    for (std::size_t i = 0; i < p.size(); ++i)
      best = std::min(best, norm(Vec3{p.x[i], p.y[i], p.z[i]} - q));
    EXPECT_LE(best, reach) << "u = " << u;
  }
  const double volume = (b.hi.x - b.lo.x) * thick * (b.hi.z - b.lo.z);
  EXPECT_NEAR(p.size() * std::pow(kDx, 3) / volume, 1.0, 0.05);
}

TEST(Bodies, OverlapIsAnErrorNamingBothBodies) {
  CaseConfig c = domain({0, 0, 0}, {1e-3, 1e-3, 1e-3});
  c.bodies = {box("water", {0, 0, 0}, {5e-4, 5e-4, 5e-4}, 20),
              box("walls", {0, 0, 0}, {1e-3, 1e-3, 1e-3}, 31)};
  c.bodies[1].kind = "solid";
  std::string msg = build_error(c);
  EXPECT_NE(msg.find("test.toml:31: body 'walls' overlaps body 'water' (line 20)"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("overlap = \"skip\""), std::string::npos) << msg;
  // A droplet placed into a wall: moving it is the likely fix, "skip" would cut it.
  CaseConfig d = domain({0, 0, 0}, {1e-3, 1e-3, 1e-3});
  d.bodies = {box("wall", {0, 0, 0}, {1e-3, 3e-4, 1e-3}, 20), sphere("drop", {5e-4, 4e-4, 5e-4}, 2e-4)};
  d.bodies[0].kind = "solid";
  const std::string drop = build_error(d);
  EXPECT_NE(drop.find("body 'drop' overlaps body 'wall'"), std::string::npos) << drop;
  EXPECT_NE(drop.find("move its center (or shrink its radius) clear of it, or set overlap = \"skip\""),
            std::string::npos)
      << drop;

  c.bodies[1].overlap = "skip";
  Particles p;
  build_bodies(c, p);
  EXPECT_EQ(p.size(), 20u * 20 * 20);
  EXPECT_EQ(p.count(Kind::fluid), 10u * 10 * 10);
}

TEST(Bodies, EmptyBodyIsAnError) {
  CaseConfig c = domain({0, 0, 0}, {1e-3, 1e-3, 1e-3});
  c.bodies = {sphere("speck", {2 * kDx, 2 * kDx, 2 * kDx}, 0.3 * kDx)};  // between sites
  c.bodies[0].source_line = 7;
  std::string msg = build_error(c);
  EXPECT_NE(msg.find("test.toml:7: body 'speck' contains no free lattice site"),
            std::string::npos)
      << msg;
}

TEST(Bodies, PeriodicAxesWrapShapes) {
  CaseConfig c = domain({0, 0, 0}, {1e-3, 1e-3, 1e-3});
  c.periodic[0] = true;
  c.bodies = {sphere("d", {5e-4, 5e-4, 5e-4}, 3e-4)};
  Particles centred;
  build_bodies(c, centred);
  c.bodies = {sphere("d", {0, 5e-4, 5e-4}, 3e-4)};  // across the x boundary
  Particles wrapped;
  build_bodies(c, wrapped);
  EXPECT_EQ(wrapped.size(), centred.size());
  EXPECT_EQ(sites(c, wrapped).size(), wrapped.size());
  for (std::size_t i = 0; i < wrapped.size(); ++i) {
    EXPECT_GE(wrapped.x[i], 0.0);
    EXPECT_LT(wrapped.x[i], 1e-3);
  }
}

// A rank of several builds only its slab (BodyFilter): the kept particles are those of a
// whole build, with the same ids, fields and order; visit_bodies sees every particle a build
// makes, in its order, and stores none.
TEST(Bodies, FilteredBuildKeepsTheWholeBuildsParticles) {
  const std::filesystem::path dir = std::filesystem::path(PFSPH_SOURCE_DIR) / "cases";
  for (const char* name : {"droplet-imbibition", "fracture-rough-small", "rough-droplet-blocks"}) {
    SCOPED_TRACE(name);
    const CaseConfig c = load_case((dir / (std::string(name) + ".toml")).string());
    Particles whole;
    build_bodies(c, whole);
    std::vector<std::pair<Kind, Vec3>> seen;
    visit_bodies(c, [&seen](Kind k, std::uint16_t, const Vec3& r) { seen.push_back({k, r}); });
    ASSERT_EQ(seen.size(), whole.n_local);
    for (std::size_t i = 0; i < seen.size(); ++i) {
      ASSERT_EQ(seen[i].first, whole.kind[i]);
      ASSERT_EQ(seen[i].second.x, whole.x[i]);
      ASSERT_EQ(seen[i].second.z, whole.z[i]);
    }
    const double mid = 0.5 * (c.lo.y + c.hi.y);
    for (const bool upper : {false, true}) {
      const BodyFilter keep{[&](Kind, std::uint16_t, const Vec3& r) { return (r.y >= mid) == upper; }, 0, false};
      Particles part;
      build_bodies(c, part, nullptr, &keep);
      std::size_t k = 0;
      for (std::size_t i = 0; i < whole.n_local; ++i) {
        if ((whole.y[i] >= mid) != upper) continue;
        ASSERT_LT(k, part.n_local);
        ASSERT_EQ(part.id[k], whole.id[i]);
        ASSERT_EQ(part.x[k], whole.x[i]);
        ASSERT_EQ(part.y[k], whole.y[i]);
        ASSERT_EQ(part.material[k], whole.material[i]);
        ASSERT_EQ(std::isnan(part.psi[k]), std::isnan(whole.psi[i]));
        if (!std::isnan(whole.psi[i])) {
          ASSERT_EQ(part.psi[k], whole.psi[i]);
        }
        ASSERT_EQ(part.theta[k], whole.theta[i]);
        ++k;
      }
      EXPECT_EQ(k, part.n_local);
      EXPECT_GT(k, 0u);
      EXPECT_LT(k, whole.n_local);
    }
  }
}

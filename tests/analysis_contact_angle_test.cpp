// Contact-angle measurement (dissertation §4.3.2, Eq. 4.16/4.18; §4.5) on synthetic caps.
#include "analysis/contact_angle.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

using namespace pfsph;

namespace {

constexpr double kDx = 5e-5;
constexpr double kR = 0.8e-3;
constexpr double kPi = std::numbers::pi;

// Lattice sites (spacing dx, layers at y = (j + 1/2) dx above the surface y = 0) inside a sphere
// of radius R centred at (0, y_c, 0), y_c = -R cos(theta). Optional lattice shift in x and z (in
// units of dx) and uniform jitter of +-jitter*dx per component.
std::vector<Vec3> spherical_cap(double theta_deg, double jitter = 0, double shift = 0,
                                unsigned seed = 12345) {
  const double yc = -kR * std::cos(theta_deg * kPi / 180.0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> pts;
  const int n = static_cast<int>(kR / kDx) + 2;
  for (int i = -n; i <= n; ++i)
    for (int j = 0; j <= 2 * n + 2; ++j)
      for (int k = -n; k <= n; ++k) {
        const Vec3 p{(i + shift) * kDx, (j + 0.5) * kDx, (k + shift) * kDx};
        const Vec3 r = p - Vec3{0, yc, 0};
        if (dot(r, r) >= kR * kR) continue;
        Vec3 q = p;
        if (jitter > 0) q = q + Vec3{u(rng), u(rng), u(rng)} * (jitter * kDx);
        pts.push_back(q);
      }
  return pts;
}

ContactAngleOptions options() {
  ContactAngleOptions o;
  o.surface_y = 0;
  o.dx = kDx;
  o.h = 1.3 * kDx;
  return o;
}

void print(const char* what, double theta, const ContactAngle& a) {
  std::printf("%-28s theta %6.1f: x %7.2f z %7.2f mean %7.2f (err %+5.2f) eps %4.2f  R %.4f mm"
              "  base %.4f mm  H %.4f mm  n %zu/%zu\n",
              what, theta, a.theta_x_deg, a.theta_z_deg, a.theta_mean_deg,
              a.theta_mean_deg - theta, a.epsilon_deg, 1e3 * a.fit_x.R, 1e3 * a.base_radius_x,
              1e3 * a.height, a.n_surface_x, a.n_surface_z);
}

}  // namespace

TEST(FitCircle, ExactOnCircle) {
  std::vector<std::array<double, 2>> pts;
  const double cx = 1.7e-3, cy = -0.4e-3, R = 0.63e-3;
  for (int i = 0; i < 40; ++i) {
    const double a = 0.3 + 2.5 * i / 39.0;  // an arc, not the full circle
    pts.push_back({cx + R * std::cos(a), cy + R * std::sin(a)});
  }
  const CircleFit f = fit_circle(pts);
  EXPECT_NEAR(f.cx, cx, 1e-12);
  EXPECT_NEAR(f.cy, cy, 1e-12);
  EXPECT_NEAR(f.R, R, 1e-12);
  EXPECT_LT(f.rms, 1e-12);
  EXPECT_EQ(f.n, pts.size());

  // Three points determine the circle.
  const std::vector<std::array<double, 2>> three = {{1, 0}, {0, 1}, {-1, 0}};
  const CircleFit g = fit_circle(three);
  EXPECT_NEAR(g.cx, 0, 1e-12);
  EXPECT_NEAR(g.cy, 0, 1e-12);
  EXPECT_NEAR(g.R, 1, 1e-12);
}

TEST(FitCircle, GeometricRefinementBeatsAlgebraicOnNoisyArc) {
  // Noisy short arc: Kasa alone is biased towards small radii; Gauss-Newton recovers it.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<std::array<double, 2>> pts;
  for (int i = 0; i < 2000; ++i) {
    const double a = 1.2 + 0.8 * i / 1999.0;
    pts.push_back({3 + 2 * std::cos(a) + noise(rng), -1 + 2 * std::sin(a) + noise(rng)});
  }
  const CircleFit f = fit_circle(pts);
  EXPECT_NEAR(f.R, 2.0, 0.02);
  EXPECT_NEAR(f.cx, 3.0, 0.02);
  EXPECT_NEAR(f.cy, -1.0, 0.02);
  EXPECT_NEAR(f.rms, 0.01, 0.001);  // radial component of isotropic noise
}

TEST(FitCircle, DegenerateInputThrows) {
  EXPECT_THROW(fit_circle({}), std::invalid_argument);
  EXPECT_THROW(fit_circle({{0, 0}, {1, 1}}), std::invalid_argument);
  EXPECT_THROW(fit_circle({{0, 0}, {1, 1}, {2, 2}, {3, 3}}), std::invalid_argument);
  EXPECT_THROW(fit_circle({{1e-3, 2e-3}, {1e-3, 2e-3}, {1e-3, 2e-3}}), std::invalid_argument);
  EXPECT_THROW(fit_circle({{0, 0}, {0, 0}, {1, 0}}), std::invalid_argument);
  EXPECT_THROW(fit_circle({{0, 5}, {0, 6}, {0, 7}}), std::invalid_argument);
}

class SyntheticCap : public ::testing::TestWithParam<double> {};

TEST_P(SyntheticCap, LatticeCap) {
  const double theta = GetParam();
  const ContactAngle a = measure_contact_angle(spherical_cap(theta), options());
  print("lattice", theta, a);
  EXPECT_NEAR(a.theta_x_deg, theta, 3.0);
  EXPECT_NEAR(a.theta_z_deg, theta, 3.0);
  EXPECT_NEAR(a.theta_mean_deg, theta, 3.0);
  EXPECT_NEAR(a.theta_mean_deg, 0.5 * (a.theta_x_deg + a.theta_z_deg), 1e-12);
  EXPECT_NEAR(a.epsilon_deg, std::abs(a.theta_x_deg - a.theta_z_deg), 1e-12);
  EXPECT_LT(a.epsilon_deg, 1.0);  // lattice symmetric in x and z
  const double t = theta * kPi / 180.0;
  const double yc = -kR * std::cos(t);
  EXPECT_NEAR(a.fit_x.R, kR, 1.0 * kDx);
  EXPECT_NEAR(a.fit_x.cy, yc, 1.0 * kDx);
  EXPECT_NEAR(a.fit_x.cx, 0.0, 0.5 * kDx);
  EXPECT_NEAR(a.fit_z.cx, 0.0, 0.5 * kDx);  // fit_z uses (z, y)
  EXPECT_NEAR(a.base_radius_x, kR * std::sin(t), 1.5 * kDx);
  EXPECT_NEAR(a.base_radius_z, kR * std::sin(t), 1.5 * kDx);
  EXPECT_NEAR(a.height, yc + kR, 1.0 * kDx);
  EXPECT_GE(a.n_surface_x, 20u);
  EXPECT_GE(a.n_surface_z, 20u);
}

TEST_P(SyntheticCap, JitteredShiftedCap) {
  const double theta = GetParam();
  for (unsigned seed : {1u, 2u, 3u}) {
    const ContactAngle a =
        measure_contact_angle(spherical_cap(theta, 0.1, 0.37, seed), options());
    print("jitter 10%, shifted lattice", theta, a);
    EXPECT_NEAR(a.theta_x_deg, theta, 3.0);
    EXPECT_NEAR(a.theta_z_deg, theta, 3.0);
    EXPECT_NEAR(a.theta_mean_deg, theta, 3.0);
  }
}

TEST_P(SyntheticCap, StrayParticlesIgnored) {
  const double theta = GetParam();
  auto pts = spherical_cap(theta, 0.1);
  // Splashed particles far from the droplet (and a small blob) must not move the centroid.
  pts.push_back({3e-3, 0.2e-3, 0});
  pts.push_back({-2e-3, 1e-3, 1e-3});
  for (int i = 0; i < 20; ++i) pts.push_back({2.5e-3 + (i % 3) * kDx, kDx * (1 + i / 3), 0});
  const ContactAngle a = measure_contact_angle(pts, options());
  EXPECT_NEAR(a.theta_mean_deg, theta, 3.0);
}

TEST_P(SyntheticCap, WenzelFluidBelowNominalSurface) {
  // §4.5: fluid filling grooves below the nominal surface (top of the blocks at y = 0) is part
  // of the droplet but the angle is measured relative to the nominal surface.
  const double theta = GetParam();
  auto pts = spherical_cap(theta, 0.1);
  const double t = theta * kPi / 180.0;
  const double base = kR * std::sin(t);
  const int n = static_cast<int>(base / kDx);
  for (int i = -n; i <= n; ++i)
    for (int k = -n; k <= n; ++k) {
      const double x = i * kDx, z = k * kDx;
      if (x * x + z * z > base * base) continue;
      if (((i + 1000) / 4) % 2 != 0) continue;  // grooves 4 dx wide, 4 dx apart, along z
      for (int j = 1; j <= 4; ++j) pts.push_back({x, -(j - 0.5) * kDx, z});
    }
  const ContactAngle a = measure_contact_angle(pts, options());
  print("Wenzel grooves", theta, a);
  EXPECT_NEAR(a.theta_mean_deg, theta, 3.0);
}

TEST_P(SyntheticCap, UpAxisZ) {
  const double theta = GetParam();
  auto pts = spherical_cap(theta, 0.1);
  const double surface = 1.0e-3;  // surface at z = 1 mm, y horizontal
  for (auto& p : pts) p = Vec3{p.x, p.z, p.y + surface};
  ContactAngleOptions o = options();
  o.up_axis = "z";
  o.surface_y = surface;
  const ContactAngle a = measure_contact_angle(pts, o);
  EXPECT_NEAR(a.theta_x_deg, theta, 3.0);
  EXPECT_NEAR(a.theta_z_deg, theta, 3.0);
  EXPECT_NEAR(a.height, -kR * std::cos(theta * kPi / 180.0) + kR, 1.5 * kDx);
}

TEST_P(SyntheticCap, RawFitWithoutOutlineOffset) {
  // outline_offset = 0: Eq. 4.16 on the raw circle through the particle centres.
  const double theta = GetParam();
  ContactAngleOptions o = options();
  o.outline_offset = 0;
  const ContactAngle a = measure_contact_angle(spherical_cap(theta, 0.1, 0.37), o);
  print("raw fit (offset 0)", theta, a);
  const double l = a.fit_x.cy - o.surface_y;
  EXPECT_NEAR(a.theta_x_deg, 90.0 + std::asin(l / a.fit_x.R) * 180.0 / kPi, 1e-9);
  EXPECT_NEAR(a.base_radius_x, std::sqrt(a.fit_x.R * a.fit_x.R - l * l), 1e-12);
  EXPECT_NEAR(a.theta_mean_deg, theta, 4.0);
}

INSTANTIATE_TEST_SUITE_P(Angles, SyntheticCap, ::testing::Values(60.0, 90.0, 122.7, 150.0));

TEST(ContactAngle, TooFewSurfaceParticlesThrows) {
  std::vector<Vec3> tiny = {{0, 0.5 * kDx, 0}, {kDx, 0.5 * kDx, 0}, {0, 1.5 * kDx, 0}};
  try {
    measure_contact_angle(tiny, options());
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("only"), std::string::npos) << msg;
    EXPECT_NE(msg.find("outline particles in the xy-plane slice"), std::string::npos) << msg;
  }
  EXPECT_THROW(measure_contact_angle({}, options()), std::runtime_error);
}

TEST(ContactAngle, BadOptionsThrow) {
  const auto pts = spherical_cap(90);
  ContactAngleOptions o = options();
  o.dx = 0;
  EXPECT_THROW(measure_contact_angle(pts, o), std::invalid_argument);
  o = options();
  o.up_axis = "w";
  EXPECT_THROW(measure_contact_angle(pts, o), std::invalid_argument);
  o = options();
  o.slice_half_width = -1;
  EXPECT_THROW(measure_contact_angle(pts, o), std::invalid_argument);
}

// A cap that straddles a periodic face: with the domain given, the same angle as the cap away
// from the face (without it, the cluster search keeps one half and the angle is wrong).
TEST(ContactAngle, PeriodicStraddlingCap) {
  const auto cap = spherical_cap(90);
  const ContactAngle ref = measure_contact_angle(cap, options());
  constexpr double L = 4e-3;  // x in [-2, 2) mm, a multiple of dx
  std::vector<Vec3> wrapped = cap;
  for (Vec3& p : wrapped) {
    p.x += 0.5 * L;
    p.x -= L * std::floor((p.x + 0.5 * L) / L);
  }
  ContactAngleOptions o = options();
  o.periodic.L[0] = L;
  o.periodic.lo[0] = -0.5 * L;
  const ContactAngle a = measure_contact_angle(wrapped, o);
  EXPECT_NEAR(a.theta_x_deg, ref.theta_x_deg, 1e-6);
  EXPECT_NEAR(a.theta_z_deg, ref.theta_z_deg, 1e-6);
  EXPECT_NEAR(a.base_radius_x, ref.base_radius_x, 1e-10);
  EXPECT_EQ(a.n_surface_x, ref.n_surface_x);
  // (the same straddling cap without the domain: not the same droplet)
  EXPECT_GT(std::abs(measure_contact_angle(wrapped, options()).theta_x_deg - ref.theta_x_deg), 5.0);
  // The up axis is never unwrapped: a periodic y changes nothing.
  o.periodic.L[1] = 10 * kR;
  EXPECT_NEAR(measure_contact_angle(wrapped, o).theta_x_deg, ref.theta_x_deg, 1e-6);
}

// A lattice cap centred on a cell face (its centroid on a bin edge when the column bins were
// anchored at the centroid): the angle does not depend on the particles' order, with the bins
// on the lattice and with the default anchor.
TEST(ContactAngle, PermutedLatticeCapSameAngle) {
  for (double theta : {60.0, 120.0, 150.0}) {
    const auto cap = spherical_cap(theta, 0, 0.5);  // sites at (i + 1/2) dx: x = z = 0 a face
    for (bool on_lattice : {true, false}) {
      ContactAngleOptions o = options();
      if (on_lattice) o.lattice_site = {0.5 * kDx, 0.5 * kDx, 0.5 * kDx};
      const ContactAngle ref = measure_contact_angle(cap, o);
      // (the fit's iterations converge to ~1e-8 deg; a column in another bin moves it ~0.1 deg)
      EXPECT_LT(ref.epsilon_deg, 1e-6) << theta;  // exactly axisymmetric in x and z
      for (unsigned seed : {1u, 2u, 3u, 4u}) {
        auto perm = cap;
        std::mt19937 rng(seed);
        std::shuffle(perm.begin(), perm.end(), rng);
        const ContactAngle a = measure_contact_angle(perm, o);
        EXPECT_NEAR(a.theta_x_deg, ref.theta_x_deg, 1e-6) << theta << " seed " << seed;
        EXPECT_NEAR(a.theta_z_deg, ref.theta_z_deg, 1e-6) << theta << " seed " << seed;
        EXPECT_EQ(a.n_surface_x, ref.n_surface_x);
      }
    }
  }
}

// A failed fit says why in plain words: no function or option names, and not the surface height
// (the caller names the surface it measured against, once).
TEST(ContactAngle, FailedFitMessageIsPlain) {
  ContactAngleOptions o = options();
  o.surface_y = 1.0;  // far above the cap
  try {
    measure_contact_angle(spherical_cap(90), o);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("only 0 outline particles"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("measure_contact_angle"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("surface_y"), std::string::npos) << msg;
  }
  try {
    measure_contact_angle({}, o);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "no fluid particles");
  }
}

// The droplet's extent (for the messages and checks of a given surface): the largest cluster's
// lowest and highest particle, its centroid and half extents; no fluid: n = 0.
TEST(ContactAngle, DropletExtent) {
  const auto cap = spherical_cap(90);
  const ContactAngle a = measure_contact_angle(cap, options());
  const ContactAngleDroplet d = contact_angle_droplet(cap, options());
  double lo = 1e300, hi = -1e300, xmax = 0;
  for (const Vec3& p : cap) {
    lo = std::min(lo, p.y);
    hi = std::max(hi, p.y);
    xmax = std::max(xmax, std::abs(p.x));  // (the cap's centroid lies at x = 0)
  }
  EXPECT_EQ(d.n, cap.size());
  EXPECT_DOUBLE_EQ(d.lowest, lo);
  EXPECT_DOUBLE_EQ(d.top, hi);
  EXPECT_DOUBLE_EQ(a.lowest, lo);
  EXPECT_NEAR(d.centroid.x, 0, 1e-12);
  EXPECT_NEAR(d.half_extent.x, xmax, 1e-12);
  EXPECT_GT(d.half_extent.x, kR - 2 * kDx);
  // (a stray particle far away is not the droplet)
  auto more = cap;
  more.push_back({0, 10 * kR, 0});
  EXPECT_DOUBLE_EQ(contact_angle_droplet(more, options()).top, hi);
  EXPECT_EQ(contact_angle_droplet({}, options()).n, 0u);
}

namespace {

// Lattice sites (spacing dx, at (i + 1/2) dx on every axis, y = (j + 1/2) dx above the surface
// y = 0) inside a sphere of radius R centred at (cx, -R cos theta, cz): a cap of angle theta.
std::vector<Vec3> cap_at(double cx, double cz, double R, double theta_deg, double dx) {
  const double yc = -R * std::cos(theta_deg * kPi / 180.0);
  std::vector<Vec3> pts;
  const int n = static_cast<int>(R / dx) + 2;
  const int ic = static_cast<int>(std::floor(cx / dx)), kc = static_cast<int>(std::floor(cz / dx));
  for (int i = ic - n; i <= ic + n; ++i)
    for (int j = 0; j <= 2 * n; ++j)
      for (int k = kc - n; k <= kc + n; ++k) {
        const Vec3 p{(i + 0.5) * dx, (j + 0.5) * dx, (k + 0.5) * dx};
        const Vec3 r = p - Vec3{cx, yc, cz};
        if (dot(r, r) < R * R) pts.push_back(p);
      }
  return pts;
}

// Points into the periodic box [lo, lo + L) on the axes with L > 0.
void wrap_into(std::vector<Vec3>& pts, const PeriodicLengths& per) {
  for (Vec3& p : pts)
    for (int a = 0; a < 3; ++a)
      if (per.L[a] > 0) p[a] -= per.L[a] * std::floor((p[a] - per.lo[a]) / per.L[a]);
}

}  // namespace

// The review's case: x and z periodic, 4 mm in x; droplet A, a 90 deg cap of R = 1.05 mm centred
// on the x face, and droplet B, a 60 deg cap of R = 1.3 mm elsewhere in z, together cover the
// whole x period. The fluid as a whole leaves no gap along x, so unwrapping it moved nothing and
// the non-periodic clusters cut A in two: B was measured (58 deg). A is the largest droplet
// (minimum-image clusters) and is measured whole, as alone.
TEST(ContactAngle, PeriodicDropletBesideFluidCoveringThePeriod) {
  constexpr double dx = 1e-4;
  PeriodicLengths per;
  per.L[0] = 4e-3, per.lo[0] = -2e-3;
  per.L[2] = 8e-3, per.lo[2] = -4e-3;
  auto a = cap_at(2e-3, 0, 1.05e-3, 90, dx);  // (centred on the face x = +-2 mm)
  auto b = cap_at(0, 2.6e-3, 1.3e-3, 60, dx);
  wrap_into(a, per);
  ASSERT_GT(a.size(), b.size());
  auto both = a;
  both.insert(both.end(), b.begin(), b.end());
  ContactAngleOptions o;
  o.dx = dx;
  o.periodic = per;
  const ContactAngle alone = measure_contact_angle(a, o);
  const ContactAngle m = measure_contact_angle(both, o);
  EXPECT_NEAR(alone.theta_mean_deg, 90, 3);
  EXPECT_NEAR(m.theta_x_deg, alone.theta_x_deg, 1e-6);
  EXPECT_NEAR(m.theta_z_deg, alone.theta_z_deg, 1e-6);
  EXPECT_EQ(m.n_surface_x, alone.n_surface_x);
  EXPECT_FALSE(m.fills_x || m.fills_z);
  const ContactAngleDroplet d = contact_angle_droplet(both, o);
  EXPECT_EQ(d.n, a.size());
  EXPECT_NEAR(std::abs(d.centroid.x), 2e-3, 1e-9);  // (on the face, inside the domain)
}

// A 60 deg ridge along a periodic z fills the period: the zy-plane has no outline (it fitted
// 6.25 deg, a radius larger than the domain, and a mean of 31.6 deg without a word). Its angle is
// NaN, the mean is the xy-plane's alone, epsilon NaN; along x the same with the axes swapped; a
// film filling both axes has no contact angle.
TEST(ContactAngle, RidgeAlongPeriodicAxisHasNoAngleInThatPlane) {
  constexpr double dx = 1e-4, R = 1e-3, L = 3.2e-3;
  for (int along : {2, 0}) {
    PeriodicLengths per;
    per.L[0] = per.L[2] = L;
    per.lo[0] = per.lo[2] = -0.5 * L;
    std::vector<Vec3> ridge;
    for (int i = 0; i < 32; ++i)
      for (int j = 0; j < 10; ++j)
        for (int k = 0; k < 32; ++k) {
          const Vec3 p{-0.5 * L + (i + 0.5) * dx, (j + 0.5) * dx, -0.5 * L + (k + 0.5) * dx};
          const double s = along == 2 ? p.x : p.z;  // across the ridge
          if (s * s + (p.y + 0.5 * R) * (p.y + 0.5 * R) < R * R) ridge.push_back(p);  // 60 deg
        }
    ContactAngleOptions o;
    o.dx = dx;
    o.periodic = per;
    const ContactAngle a = measure_contact_angle(ridge, o);
    const double across = along == 2 ? a.theta_x_deg : a.theta_z_deg;
    const double lost = along == 2 ? a.theta_z_deg : a.theta_x_deg;
    EXPECT_EQ(a.fills_z, along == 2);
    EXPECT_EQ(a.fills_x, along == 0);
    EXPECT_NEAR(across, 60, 4) << along;  // (56.9: a coarse ridge, R = 10 dx)
    EXPECT_TRUE(std::isnan(lost)) << lost;
    EXPECT_EQ(a.theta_mean_deg, across);
    EXPECT_TRUE(std::isnan(a.epsilon_deg));
    EXPECT_TRUE(std::isnan(along == 2 ? a.base_radius_z : a.base_radius_x));
    EXPECT_TRUE(std::isnan(along == 2 ? a.footprint_radius_z : a.footprint_radius_x));
    EXPECT_GT(along == 2 ? a.footprint_radius_x : a.footprint_radius_z, 0);
    EXPECT_EQ(along == 2 ? a.n_surface_z : a.n_surface_x, 0u);
    EXPECT_NEAR(along == 2 ? a.base_radius_x : a.base_radius_z, R * std::sin(kPi / 3), 2 * dx);
  }
  PeriodicLengths per;
  per.L[0] = per.L[2] = L;
  per.lo[0] = per.lo[2] = -0.5 * L;
  std::vector<Vec3> film;
  for (int i = 0; i < 32; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 32; ++k) film.push_back({-0.5 * L + (i + 0.5) * dx, (j + 0.5) * dx, -0.5 * L + (k + 0.5) * dx});
  ContactAngleOptions o;
  o.dx = dx;
  o.periodic = per;
  try {
    measure_contact_angle(film, o);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("fills the periodic domain along both x and z"), std::string::npos) << e.what();
  }
}

// ---- the fit's reliability: the measured footprint beside the fitted base --------------------

namespace {
// Lattice sites (spacing dx, layers at (j + 1/2) dx above y = 0, x = z = 0 a site) inside the
// sphere of radius R centred at (0, yc, 0), below y = top (a flat top: a pancake).
std::vector<Vec3> lattice_ball(double R, double yc, double dx, double top = 1e9) {
  std::vector<Vec3> pts;
  const int n = static_cast<int>(R / dx) + 2;
  for (int i = -n; i <= n; ++i)
    for (int j = 0; j <= 2 * n + 2; ++j)
      for (int k = -n; k <= n; ++k) {
        const Vec3 p{i * dx, (j + 0.5) * dx, k * dx};
        const Vec3 r = p - Vec3{0, yc, 0};
        if (dot(r, r) < R * R && p.y < top) pts.push_back(p);
      }
  return pts;
}
}  // namespace

TEST(ContactAngleReliability, WellResolvedCapsGiveNoWarning) {
  for (double theta : {60.0, 90.0, 122.7, 150.0}) {
    const ContactAngle a = measure_contact_angle(spherical_cap(theta), options());
    // The footprint: the bottom layer's half extent plus dx/2, near the fitted base.
    EXPECT_NEAR(a.footprint_radius_x, a.base_radius_x, 2 * kDx) << theta;
    EXPECT_NEAR(a.footprint_radius_z, a.base_radius_z, 2 * kDx) << theta;
    EXPECT_GT(a.n_footprint, 0u);
    EXPECT_GE(a.layers, 5.0);
    EXPECT_EQ(fit_reliability_warning(a, options()), "") << theta;
  }
  // The footprint of the bottom layer alone: a 90 deg cap's sites at x = i dx, i up to 15
  // (x^2 + (dx/2)^2 < R^2, R = 16 dx), plus dx/2.
  const ContactAngle h = measure_contact_angle(lattice_ball(kR, 0, kDx), options());
  EXPECT_NEAR(h.footprint_radius_x, 15.5 * kDx, 1e-12);
  EXPECT_NEAR(h.footprint_radius_z, 15.5 * kDx, 1e-12);
}

TEST(ContactAngleReliability, ThinCapWhereBaseAndFootprintDisagreeIsWarned) {
  // A puddle 3 layers high and 10 dx in radius (dx = 0.1 mm): the circle through its flat top
  // and steep edge meets the surface ~2.6 mm out, its footprint is 1 mm.
  const double dx = 1e-4;
  ContactAngleOptions o;
  o.dx = dx;
  const ContactAngle a = measure_contact_angle(lattice_ball(10.05 * dx, 0, dx, 3 * dx), o);
  EXPECT_NEAR(a.footprint_radius_x, 10.5 * dx, 1e-12);
  EXPECT_GT(a.base_radius_x, 2 * a.footprint_radius_x);
  EXPECT_NEAR(a.layers, 3.0, 1e-9);
  const std::string w = fit_reliability_warning(a, o);
  for (const char* part : {"the circle fit is unreliable", "in the xy-plane the fitted circle's base radius",
                           "and the fluid's footprint radius 0.00105 m differ by", "more than max(2 dx, 20 %)",
                           "in the zy-plane", "the droplet is only 3 layers (dx) high (fewer than 5)",
                           "use a finer dx or a larger droplet"})
    EXPECT_NE(w.find(part), std::string::npos) << part << "\n" << w;
  // A spherical cap 4 layers high (R = 20 dx, its centre 16.4 dx below the surface): warned of
  // its height even where its base and footprint agree.
  const ContactAngle c = measure_contact_angle(lattice_ball(20 * dx, -16.4 * dx, dx), o);
  EXPECT_NEAR(c.layers, 4.0, 1e-9);
  EXPECT_NE(fit_reliability_warning(c, o).find("only 4 layers"), std::string::npos) << fit_reliability_warning(c, o);
}

TEST(ContactAngleReliability, CoarseDropletFewOutlineParticlesIsWarned) {
  // R = 3.5 dx: a handful of outline particles per plane.
  const double dx = 1e-4;
  ContactAngleOptions o;
  o.dx = dx;
  const ContactAngle a = measure_contact_angle(lattice_ball(3.5 * dx, 0, dx), o);
  ASSERT_LT(a.n_surface_x, kReliableOutline);
  const std::string w = fit_reliability_warning(a, o);
  EXPECT_NE(w.find("the xy-plane fit has only " + std::to_string(a.n_surface_x) + " outline particles (fewer than 12)"),
            std::string::npos)
      << w;
  EXPECT_NE(w.find("the zy-plane fit has only"), std::string::npos) << w;
}

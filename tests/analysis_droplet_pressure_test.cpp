// Droplet pressure (dissertation §4.3.1, Eq. 4.14-4.15; spec §3): the virial sum pinned to a
// value computed here from the spec's formulas, the volume-equivalent radius from the core's
// density, the droplet on a periodic domain, and the effective sample size of a window.
#include "analysis/droplet_pressure.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/vec3.hpp"

using namespace pfsph;

namespace {

constexpr double kPi = std::numbers::pi;

// Spec §2, written out here (not the engine's kernels): Wendland C2 with support h, its
// derivative, and the M4 force spline scaled to W~(0) = 1 with support H.
double wendland(double r, double h) {
  const double q = r / h;
  return q < 1 ? 21.0 / (2 * kPi * h * h * h) * std::pow(1 - q, 4) * (1 + 4 * q) : 0.0;
}
double wendland_dr(double r, double h) {
  const double q = r / h;
  return q < 1 ? 21.0 / (2 * kPi * h * h * h) * (-20 * q * std::pow(1 - q, 3)) / h : 0.0;
}
double m4(double r, double H) {
  const double q = 2 * r / H;
  if (q < 1) return 1 - 1.5 * q * q + 0.75 * q * q * q;
  if (q < 2) return 0.25 * std::pow(2 - q, 3);
  return 0.0;
}

CaseConfig small_case(double dx, double h) {
  CaseConfig c;
  c.lo = {-20 * dx, -20 * dx, -20 * dx};
  c.hi = {20 * dx, 20 * dx, 20 * dx};
  c.dx = dx;
  c.h = h;
  c.rho0 = 1000;
  c.c = 2.5;
  c.gamma = 7;
  c.s_ff = 1e-5;
  SolidMaterial m;
  m.name = "wall";
  m.s_sf = 0.7e-5;
  c.materials.push_back(m);
  return c;
}

// Lattice sites (i + 1/2) dx on every axis inside a sphere of radius R centred at c, with y
// measured from y0 and only sites at y >= y0 (a cap on the plane y = y0; y0 = -inf: a ball).
std::vector<Vec3> lattice_ball(Vec3 c, double R, double dx, double y0 = -1e300) {
  std::vector<Vec3> pts;
  const int n = int(R / dx) + 2;
  const int ic = int(std::floor(c.x / dx)), jc = int(std::floor(c.y / dx)), kc = int(std::floor(c.z / dx));
  for (int i = ic - n; i <= ic + n; ++i)
    for (int j = jc - n; j <= jc + n; ++j)
      for (int k = kc - n; k <= kc + n; ++k) {
        const Vec3 p{(i + 0.5) * dx, (j + 0.5) * dx, (k + 0.5) * dx};
        if (p.y >= y0 && dot(p - c, p - c) < R * R) pts.push_back(p);
      }
  return pts;
}

}  // namespace

// Eq. 4.15 on 27 jittered fluid particles and 3 solid ones below them, against the sum taken
// here from the spec: P_T = 1/(2 d V_r) sum_{i in core} sum_j r_ij . f_ij, d = 3,
// V_r = 4/3 pi r_v^3, f_ij = m_i m_j (-(P_i/rho_i^2 + P_j/rho_j^2) dW/dr) e_ij + s_ij (8 W~(r, h/2)
// - W~(r, h)) e_ij over all partners j within h (fluid s_ff, solid s_sf), rho by summation over
// all particles including i itself, P from the Tait EOS.
TEST(DropletPressure, Eq415VirialMatchesTheSpecFormulaOnAFewParticles) {
  constexpr double dx = 1e-4, h = 2.5 * dx;
  const CaseConfig cfg = small_case(dx, h);
  const double m = cfg.rho0 * dx * dx * dx, P0 = cfg.c * cfg.c * cfg.rho0 / cfg.gamma;
  std::vector<Vec3> pos;
  std::vector<bool> fluid;
  int k = 0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int l = -1; l <= 1; ++l, ++k) {  // (a deterministic jitter of up to 0.15 dx)
        pos.push_back(Vec3{i + 0.15 * std::sin(1.3 * k), j + 0.15 * std::sin(2.1 * k + 1), l + 0.15 * std::cos(0.7 * k)} * dx);
        fluid.push_back(true);
      }
  for (double x : {-0.6, 0.4, 1.3}) {
    pos.push_back(Vec3{x, -2.2, 0.2 * x} * dx);
    fluid.push_back(false);
  }
  Particles p;
  for (std::size_t i = 0; i < pos.size(); ++i) p.add(fluid[i] ? Kind::fluid : Kind::solid, pos[i].x, pos[i].y, pos[i].z);

  // The spec's numbers.
  const std::size_t n = pos.size();
  std::vector<double> rho(n, 0), P(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) rho[i] += m * wendland(norm(pos[i] - pos[j]), h);
    P[i] = P0 * (std::pow(rho[i] / cfg.rho0, cfg.gamma) - 1);
  }
  Vec3 c;
  std::size_t nf = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (fluid[i]) c = c + pos[i], ++nf;
  c = (1.0 / double(nf)) * c;
  double r2 = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (fluid[i]) r2 += dot(pos[i] - c, pos[i] - c);
  const double R_g = std::sqrt(5.0 / 3.0 * r2 / double(nf));
  const double r_v = 0.99 * R_g;  // (at most R_eq; it takes most of the 27)
  double sum = 0, sum_abs = 0, peos = 0, rho_core = 0;
  std::size_t n_core = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!fluid[i] || norm(pos[i] - c) > r_v) continue;
    ++n_core;
    peos += P[i];
    rho_core += rho[i];
    for (std::size_t j = 0; j < n; ++j) {
      const double r = norm(pos[i] - pos[j]);
      if (j == i || r >= h) continue;
      const double s = fluid[j] ? cfg.s_ff : cfg.materials[0].s_sf;
      const double f = -m * m * (P[i] / (rho[i] * rho[i]) + P[j] / (rho[j] * rho[j])) * wendland_dr(r, h) +
                       s * (8 * m4(r, 0.5 * h) - m4(r, h));
      sum += r * f;
      sum_abs += std::abs(r * f);
    }
  }
  ASSERT_GT(n_core, 10u);
  ASSERT_LT(n_core, nf);
  const double Vr = 4.0 / 3.0 * kPi * r_v * r_v * r_v;
  const double P_T = sum / (2 * 3 * Vr);  // = sum / (8 pi r_v^3)

  DropletPressureOptions o;
  o.core_radius = r_v;
  const DropletPressure d = measure_droplet_pressure(p, cfg, o);
  EXPECT_EQ(d.n_fluid, nf);
  EXPECT_EQ(d.n_core, n_core);
  EXPECT_NEAR(d.R_gyration, R_g, 1e-12 * R_g);
  EXPECT_NEAR(d.r_v, r_v, 0);
  // (the engine's pair terms are in float: ~1e-7 of each term)
  EXPECT_NEAR(d.P_virial, P_T, 1e-5 * sum_abs / (2 * 3 * Vr)) << "sum " << sum << " of |terms| " << sum_abs;
  EXPECT_NEAR(d.P_eos_mean, peos / double(n_core), 1e-5 * P0);
  EXPECT_NEAR(d.rho_mean_core, rho_core / double(n_core), 1e-5 * cfg.rho0);
  EXPECT_NEAR(d.sigma_estimate, 0.5 * R_g * P_T, 1e-5 * 0.5 * R_g * sum_abs / (2 * 3 * Vr));
  // (the pairwise force off: the pressure term alone)
  CaseConfig no_pf = cfg;
  no_pf.pairwise_force = false;
  double sum_p = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!fluid[i] || norm(pos[i] - c) > r_v) continue;
    for (std::size_t j = 0; j < n; ++j) {
      const double r = norm(pos[i] - pos[j]);
      if (j != i && r < h) sum_p += r * -m * m * (P[i] / (rho[i] * rho[i]) + P[j] / (rho[j] * rho[j])) * wendland_dr(r, h);
    }
  }
  EXPECT_NEAR(measure_droplet_pressure(p, no_pf, o).P_virial, sum_p / (8 * kPi * r_v * r_v * r_v),
              1e-5 * std::abs(sum_p) / (8 * kPi * r_v * r_v * r_v));
}

// R_volume = (3 N m / (4 pi rho_c))^(1/3) with rho_c the mean density within R_g/2 of the centre
// (the core's, as sliding's volume): the whole droplet's mean density, low in the skin where the
// summation falls short, put R_volume ~1 % high. With the default r_v = R_eq/2 = R_g/2, rho_c is
// rho_mean_core; on a lattice ball at rest R_volume is the ball's N dx^3 radius to 0.5 %.
TEST(DropletPressure, VolumeRadiusFromTheCoreDensity) {
  constexpr double dx = 1e-4;
  const CaseConfig cfg = small_case(dx, 3.42 * dx);
  const auto ball = lattice_ball({0, 0, 0}, 8 * dx, dx);
  Particles p;
  for (const Vec3& r : ball) p.add(Kind::fluid, r.x, r.y, r.z);
  const DropletPressure d = measure_droplet_pressure(p, cfg);
  const double m = cfg.rho0 * dx * dx * dx, N = double(ball.size());
  EXPECT_NEAR(d.R_volume, std::cbrt(3 * N * m / (4 * kPi * d.rho_mean_core)), 1e-12 * d.R_volume);
  const double R_cells = std::cbrt(3 * N / (4 * kPi)) * dx;
  EXPECT_NEAR(d.R_volume / R_cells, 1.0, 5e-3) << d.R_volume << " vs " << R_cells;
  // (a --core-radius does not change R_volume: its core is R_g/2's)
  DropletPressureOptions o;
  o.core_radius = 0.9 * d.R_eq;
  EXPECT_DOUBLE_EQ(measure_droplet_pressure(p, cfg, o).R_volume, d.R_volume);
}

// The review's case: x and z periodic, 4 mm in x; droplet A, a 90 deg cap of R = 1.05 mm centred
// on the x face, and droplet B, a 60 deg cap of R = 1.3 mm elsewhere in z, together cover the
// whole x period: unwrapping all the fluid moved nothing, so A was cut in two and B measured
// (1428 particles, 2388 left out). A is the droplet, whole, as when alone.
TEST(DropletPressure, PeriodicDropletBesideFluidCoveringThePeriod) {
  constexpr double dx = 1e-4;
  CaseConfig cfg = small_case(dx, 3.42 * dx);
  cfg.lo = {-2e-3, -1e-3, -4e-3};
  cfg.hi = {2e-3, 2e-3, 4e-3};
  cfg.periodic[0] = cfg.periodic[2] = true;
  auto a = lattice_ball({2e-3, 0, 0}, 1.05e-3, dx, 0.0);                           // 90 deg
  const auto b = lattice_ball({0, -1.3e-3 * 0.5, 2.6e-3}, 1.3e-3, dx, 0.0);  // 60 deg
  for (Vec3& r : a) r.x -= 4e-3 * std::floor((r.x + 2e-3) / 4e-3);
  ASSERT_GT(a.size(), b.size());
  Particles pa, both;
  for (const Vec3& r : a) pa.add(Kind::fluid, r.x, r.y, r.z), both.add(Kind::fluid, r.x, r.y, r.z);
  for (const Vec3& r : b) both.add(Kind::fluid, r.x, r.y, r.z);
  const DropletPressure alone = measure_droplet_pressure(pa, cfg);
  const DropletPressure d = measure_droplet_pressure(both, cfg);
  EXPECT_EQ(d.n_fluid, a.size());
  EXPECT_EQ(d.n_left_out, b.size());
  EXPECT_NEAR(std::abs(d.centre[0]), 2e-3, 1e-9);  // (on the face)
  EXPECT_NEAR(d.R_eq, alone.R_eq, 1e-12 * alone.R_eq);
  EXPECT_EQ(d.n_core, alone.n_core);
  EXPECT_NEAR(d.P_virial, alone.P_virial, 1e-9 * std::abs(alone.P_virial));
}

// Fewer than 10 particles in the largest cluster (spray): NoDropletError, which a series skips.
TEST(DropletPressure, NoDropletOfTenParticles) {
  constexpr double dx = 1e-4;
  const CaseConfig cfg = small_case(dx, 3.42 * dx);
  Particles p;
  for (int k = 0; k < 12; ++k) p.add(Kind::fluid, (k % 4) * 4 * dx, (k / 4) * 4 * dx, 0);  // 4 dx apart
  EXPECT_THROW(measure_droplet_pressure(p, cfg), NoDropletError);
  Particles q;
  for (int k = 0; k < 5; ++k) q.add(Kind::fluid, k * dx, 0, 0);
  EXPECT_THROW(measure_droplet_pressure(q, cfg), NoDropletError);
}

// n_eff = n (1 - r1)/(1 + r1) from the lag-1 autocorrelation, clamped to [1, n].
// A virial sphere that holds no particle (r_v below the spacing, the centre between sites):
// EmptyVirialSphereError, whose message the CLI completes with the snapshot and the options.
TEST(DropletPressure, EmptyVirialSphere) {
  constexpr double dx = 1e-4;
  const CaseConfig cfg = small_case(dx, 3.42 * dx);
  Particles p;
  for (const Vec3& r : lattice_ball({0, 0, 0}, 4 * dx, dx))
    if (r.x * r.x + r.y * r.y + r.z * r.z > 0.01 * dx * dx) p.add(Kind::fluid, r.x, r.y, r.z);  // (the centre left out)
  DropletPressureOptions o;
  o.core_radius = 0.3 * dx;
  try {
    measure_droplet_pressure(p, cfg, o);
    FAIL() << "no EmptyVirialSphereError";
  } catch (const EmptyVirialSphereError& e) {
    EXPECT_NE(std::string(e.what()).find("no particle inside the virial sphere: its radius r_v = 3e-05 m is 0.3 dx"),
              std::string::npos)
        << e.what();
  }
}

TEST(DropletPressure, EffectiveSampleSize) {
  // 0, 1, 2, 3: deviations -1.5 -0.5 0.5 1.5, c0 = 5, c1 = 0.75 - 0.25 + 0.75 = 1.25, r1 = 1/4
  EXPECT_NEAR(effective_sample_size({0, 1, 2, 3}), 4 * 0.75 / 1.25, 1e-12);
  EXPECT_DOUBLE_EQ(effective_sample_size({1, -1, 1, -1, 1, -1}), 6.0);  // anticorrelated: n
  EXPECT_DOUBLE_EQ(effective_sample_size({2, 2, 2, 2}), 4.0);           // constant: n
  EXPECT_DOUBLE_EQ(effective_sample_size({1, 5}), 2.0);
  // A breathing droplet sampled 7.5 times per period: strongly correlated, n_eff well below n.
  std::vector<double> x;
  for (int k = 0; k < 16; ++k) x.push_back(200 + 5 * std::sin(2 * kPi * k / 7.5));
  const double ne = effective_sample_size(x);
  EXPECT_GE(ne, 1.0);
  EXPECT_LT(ne, 6.0);
  std::vector<double> up;
  for (int k = 0; k < 100; ++k) up.push_back(k);
  EXPECT_LT(effective_sample_size(up), 5.0);  // (a trend: r1 near 1)
}

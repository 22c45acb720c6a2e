// Sliding-droplet measurement (dissertation §4.10, Eq. 4.28–4.30) on a rigid blob translating
// at a known velocity.
#include "analysis/sliding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

using namespace pfsph;

namespace {

constexpr double kDx = 1e-4;
constexpr double kPi = std::numbers::pi;

// A 10 x 8 x 6 lattice block (480 particles) displaced by `shift`.
std::vector<Vec3> blob(Vec3 shift) {
  std::vector<Vec3> p;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 8; ++j)
      for (int k = 0; k < 6; ++k) p.push_back(Vec3{i * kDx, j * kDx, k * kDx} + shift);
  return p;
}

SlidingOptions options(double alpha_deg) {
  SlidingOptions o;
  o.direction = {std::cos(alpha_deg * kPi / 180), -std::sin(alpha_deg * kPi / 180), 0};
  o.alpha_deg = alpha_deg;
  o.particle_volume = kDx * kDx * kDx;
  return o;
}

}  // namespace

// Constant velocity 0.02 m/s downhill on a 30-degree slope: centroid and particle velocities
// agree, no drift, Ca = mu v / sigma, Bo = rho g (N dx^3)^(2/3) / sigma.
TEST(Sliding, RigidBlobAtKnownVelocity) {
  const SlidingOptions o = options(30);
  const double v = 0.02;
  const Vec3 u = v * o.direction;
  std::vector<SlidingSample> samples;
  for (int i = 0; i < 6; ++i) {
    const double t = 1e-3 * i;
    const auto pos = blob(t * u);
    const std::vector<Vec3> vel(pos.size(), u);
    const std::vector<double> rho(pos.size(), 1000.0);
    samples.push_back(sliding_sample(t, pos, &vel, &rho, 1000.0 * kDx * kDx * kDx));
  }
  const SlidingResult r = analyze_sliding(samples, o);
  EXPECT_EQ(r.n_window, 6u);
  EXPECT_EQ(r.n_particles, 480u);
  EXPECT_NEAR(r.v, v, 1e-12);
  EXPECT_NEAR(r.v_centroid_fit, v, 1e-10);
  for (const auto& p : r.series) {
    EXPECT_NEAR(p.v_centroid, v, 1e-10);
    EXPECT_NEAR(p.v_particles, v, 1e-12);
    EXPECT_NEAR(p.v_cross, 0, 1e-12);
  }
  EXPECT_NEAR(r.drift, 0, 1e-9);
  const double V = 480 * kDx * kDx * kDx;
  EXPECT_NEAR(r.volume, V, 1e-20);
  EXPECT_NEAR(r.volume_measured, V, 1e-20);
  EXPECT_NEAR(r.Ca, 1.296e-3 * v / 0.07314, 1e-15);
  const double Bo = 1000 * 9.81 * std::pow(V, 2.0 / 3.0) / 0.07314;
  EXPECT_NEAR(r.Bo, Bo, 1e-12 * Bo);
  EXPECT_NEAR(r.Bo_measured, Bo, 1e-12 * Bo);
  EXPECT_NEAR(r.Bo_sin_alpha, 0.5 * Bo, 1e-12 * Bo);
}

// The summation density falls short at a droplet's free surface: V from the interior's density
// (particles within R_g/2 of the centroid), N m0/rho_core, not sum m0/rho_i, which the skin's
// low densities raise.
TEST(Sliding, MeasuredVolumeFromTheCoreDensity) {
  const auto pos = blob({});
  std::vector<double> rho;
  Vec3 c;
  for (const auto& p : pos) c = c + p;
  c = (1.0 / double(pos.size())) * c;
  for (const auto& p : pos) {
    // (R_g = 5.2 dx for this block: the core within 2.6 dx; beyond 3 dx the deficient skin)
    rho.push_back(norm(p - c) > 3 * kDx ? 700.0 : 1010.0);
  }
  const double m0 = 1000.0 * kDx * kDx * kDx;
  const SlidingSample s = sliding_sample(0, pos, nullptr, &rho, m0);
  EXPECT_NEAR(s.volume_measured, 480 * m0 / 1010.0, 1e-9 * s.volume_measured);
}

// Uniform acceleration a: v = a t, so the drift over the window is a; the window mean of v
// over t in [2, 4] ms is 3 a ms. Without particle velocities the differenced centroid is used.
TEST(Sliding, DriftAndWindowFromCentroidsOnly) {
  SlidingOptions o = options(90);
  o.direction = {0, -1, 0};
  o.t_from = 2e-3;
  o.t_to = 4e-3;
  const double a = 5.0;
  std::vector<SlidingSample> samples;
  for (int i = 0; i <= 6; ++i) {
    const double t = 1e-3 * i;
    samples.push_back(sliding_sample(t, blob({0, -0.5 * a * t * t, 0})));
  }
  const SlidingResult r = analyze_sliding(samples, o);
  EXPECT_EQ(r.n_window, 3u);
  EXPECT_NEAR(r.v, a * 3e-3, 1e-9);  // central differences are exact for a parabola
  EXPECT_NEAR(r.drift, a, 1e-6);
  EXPECT_NEAR(r.drift_rel, a * 2e-3 / (a * 3e-3), 1e-6);
  EXPECT_TRUE(std::isnan(r.volume_measured));
  EXPECT_NEAR(r.sin_alpha, 1.0, 1e-15);
}

TEST(Sliding, DownhillFromGravity) {
  Vec3 e;
  double alpha = 0;
  const double a = 20 * kPi / 180;
  // Surface rotated by 20 degrees (its normal tilts towards +x), gravity -y.
  ASSERT_TRUE(downhill_from_gravity({0, -9.81, 0}, {std::sin(a), std::cos(a), 0}, e, alpha));
  EXPECT_NEAR(alpha, 20, 1e-9);
  EXPECT_NEAR(e.x, std::cos(a), 1e-12);
  EXPECT_NEAR(e.y, -std::sin(a), 1e-12);
  // Flat surface, gravity tilted by 35 degrees towards -z.
  const double b = 35 * kPi / 180;
  ASSERT_TRUE(downhill_from_gravity({0, -9.81 * std::cos(b), -9.81 * std::sin(b)}, {0, 1, 0}, e, alpha));
  EXPECT_NEAR(alpha, 35, 1e-9);
  EXPECT_NEAR(e.z, -1, 1e-12);
  EXPECT_FALSE(downhill_from_gravity({0, -9.81, 0}, {0, 1, 0}, e, alpha));  // horizontal
}

TEST(Sliding, RejectsBadInput) {
  EXPECT_THROW(sliding_sample(0, {}), std::invalid_argument);  // empty snapshot / no fluid
  const auto pos = blob({});
  std::vector<Vec3> short_vel(3);
  EXPECT_THROW(sliding_sample(0, pos, &short_vel), std::invalid_argument);
  std::vector<SlidingSample> one = {sliding_sample(0, pos)};
  EXPECT_THROW(analyze_sliding(one, options(10)), std::runtime_error);
  std::vector<SlidingSample> two = {sliding_sample(0, pos), sliding_sample(1, pos)};
  SlidingOptions o = options(10);
  o.direction = {0, 0, 0};
  EXPECT_THROW(analyze_sliding(two, o), std::invalid_argument);
  o = options(10);
  o.sigma = 0;
  EXPECT_THROW(analyze_sliding(two, o), std::invalid_argument);
  std::vector<SlidingSample> back = {sliding_sample(1, pos), sliding_sample(0, pos)};
  EXPECT_THROW(analyze_sliding(back, options(10)), std::runtime_error);
}

// Too few snapshots in the window: the message gives the window's given ends only (an open end
// is the run's: never "[-inf, inf]").
TEST(Sliding, WindowMessageHasNoInfinities) {
  const auto pos = blob({});
  const std::vector<SlidingSample> one = {sliding_sample(0, pos)};
  auto message = [&](double from, double to) {
    SlidingOptions o = options(10);
    o.t_from = from;
    o.t_to = to;
    try {
      analyze_sliding(one, o);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(-INFINITY, INFINITY), "sliding droplet: 1 snapshot with fluid; need at least two");
  EXPECT_EQ(message(0.5, INFINITY), "sliding droplet: 0 snapshots with fluid in the time window from t = 0.5 s on; "
                                    "need at least two");
  EXPECT_EQ(message(-INFINITY, 2), "sliding droplet: 1 snapshot with fluid in the time window up to t = 2 s; "
                                   "need at least two");
  EXPECT_EQ(message(0, 2), "sliding droplet: 1 snapshot with fluid in the time window [0, 2] s; need at least two");
}

// A droplet that has crossed a periodic face: unwrapped next to the last centroid it is one
// body whose centroid moves on past the face (it jumped back by the period before).
TEST(Sliding, PeriodicDropletIsFollowedAcrossTheFace) {
  PeriodicLengths p;
  p.L[0] = 1.0;  // x periodic over [0, 1)
  std::vector<SlidingSample> samples;
  Vec3 reference;
  for (int k = 0; k < 6; ++k) {
    const double cx = 0.8 + 0.1 * k;  // true centre: 0.8, 0.9, 1.0, 1.1, ...
    std::vector<Vec3> pos;
    for (int i = -3; i <= 3; ++i) {
      double x = cx + 0.02 * i;
      x -= std::floor(x);  // as the run writes it: wrapped into [0, 1)
      pos.push_back({x, 0.1, 0.2});
    }
    if (k == 0) reference = periodic_centre(pos, p);
    unwrap_near(pos, reference, p);
    samples.push_back(sliding_sample(0.1 * k, pos));
    reference = samples.back().centroid;
    EXPECT_NEAR(samples.back().centroid.x, cx, 1e-12) << "snapshot " << k;
  }
  SlidingOptions o;
  o.particle_volume = 1e-9;
  const SlidingResult r = analyze_sliding(samples, o);
  EXPECT_NEAR(r.v_centroid_fit, 1.0, 1e-9);  // 0.1 m per 0.1 s
  // The first reference: the circular mean of a droplet split by the face.
  const Vec3 c = periodic_centre({{0.97, 0, 0}, {0.01, 0, 0}}, p);
  EXPECT_NEAR(c.x, 0.99, 1e-12);
}

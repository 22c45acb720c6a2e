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

namespace {

// Snapshots every 0.5 ms from t = 0 to t_end of the blob moving downhill (along +x) with the
// velocity v(t) (its position the integral, by the trapezoid rule on a fine grid).
template <class V>
std::vector<SlidingSample> moving_blob(V v, double t_end, double every = 0.5e-3) {
  std::vector<SlidingSample> samples;
  double x = 0;
  const int sub = 200;
  for (int k = 0; every * k <= t_end + 1e-12; ++k) {
    const double tk = every * k;
    for (int i = 0; k > 0 && i < sub; ++i) {
      const double a = tk - every + i * every / sub, b = a + every / sub;
      x += 0.5 * (b - a) * (v(a) + v(b));
    }
    const auto pos = blob({x, 0, 0});
    const std::vector<Vec3> vel(pos.size(), Vec3{v(tk), 0, 0});
    samples.push_back(sliding_sample(tk, pos, &vel));
  }
  return samples;
}

SlidingOptions downhill_x(double g_along) {
  SlidingOptions o;
  o.direction = {1, 0, 0};
  o.alpha_deg = 30;
  o.particle_volume = kDx * kDx * kDx;
  o.g_along = g_along;
  return o;
}

}  // namespace

// A droplet relaxing towards its terminal velocity with tau = 45 ms under g sin(alpha) = 4.905
// m/s^2 (the walkthrough's droplet-sliding run at 30 deg: at 7-10 ms dv/dt ~ 0.85 g sin(alpha)).
// Every window is "accelerating": the last 3 ms, its later half (where drift_rel falls to 0.15,
// below the old bound of 0.3, and the old test said steady), the last 2 ms. The window gives tau.
TEST(Sliding, AcceleratingDropletIsNotSteadyInAnyWindow) {
  const double ga = 4.905, tau = 45e-3;
  const auto v = [&](double t) { return ga * tau * (1 - std::exp(-t / tau)); };
  const auto samples = moving_blob(v, 10e-3);
  for (double from : {7e-3, 8.5e-3, 8e-3}) {
    SlidingOptions o = downhill_x(ga);
    o.t_from = from;
    const SlidingResult r = analyze_sliding(samples, o);
    EXPECT_EQ(r.state, SlidingState::accelerating) << "--from " << from;
    EXPECT_NEAR(r.accel_rel, std::exp(-(0.5 * (from + 10e-3)) / tau), 0.02) << "--from " << from;
    EXPECT_NEAR(r.tau, tau, 0.05 * tau) << "--from " << from;
    if (from == 8.5e-3) {
      EXPECT_LT(std::abs(r.drift_rel), 0.3);  // (what the old test judged alone)
    }
  }
  // Near its terminal velocity (t ~ 3 tau on: |dv/dt| < 0.05 g sin(alpha)) it is steady.
  SlidingOptions o = downhill_x(ga);
  o.t_from = 140e-3;
  const SlidingResult late = analyze_sliding(moving_blob(v, 150e-3), o);
  EXPECT_EQ(late.state, SlidingState::steady);
  EXPECT_NEAR(late.v, ga * tau, 0.05 * ga * tau);
  // Without a drive along e (g_along = 0) the change across the window alone: the same window is
  // not steady (v changes by 60 % across 5-10 ms), a constant velocity is.
  o = downhill_x(0);
  o.t_from = 5e-3;
  EXPECT_EQ(analyze_sliding(samples, o).state, SlidingState::accelerating);
  o.t_from = 0;
  const SlidingResult c = analyze_sliding(moving_blob([](double) { return 0.02; }, 5e-3), o);
  EXPECT_EQ(c.state, SlidingState::steady);
  EXPECT_NEAR(c.v_end, 0.02, 1e-12);
}

// A droplet that slides, then slows and comes to rest (a fall onto the incline, landing, pinning):
// its velocity rises and falls, so the drift over the window is small (-0.09 in the walkthrough),
// yet at the window's end it is at rest: pinned, not sliding at the mean.
TEST(Sliding, DropletThatComesToRestIsPinned) {
  const auto v = [](double t) { return t < 8e-3 ? 0.03 * t / 8e-3 : std::max(0.0, 0.03 - 0.03 * (t - 8e-3) / 6e-3); };
  SlidingOptions o = downhill_x(3.36);
  const SlidingResult r = analyze_sliding(moving_blob(v, 20e-3), o);
  EXPECT_EQ(r.state, SlidingState::pinned);
  EXPECT_FALSE(r.moves_little);
  EXPECT_NEAR(r.v_end, 0, 1e-12);
  EXPECT_EQ(r.n_end, 11u);  // ceil(41 / 4)
  EXPECT_GT(r.v, 0.005);
  // Slowing down but not at rest (0.03 to 0.015 m/s): decelerating.
  const auto w = [](double t) { return 0.03 - 1.5 * t; };
  EXPECT_EQ(analyze_sliding(moving_blob(w, 10e-3), o).state, SlidingState::decelerating);
  // Rising, then falling back to 0.02 (not at rest): the later half's slope shows it.
  const auto u = [](double t) { return t < 5e-3 ? 0.02 + 2 * t : 0.03 - 2 * (t - 5e-3); };
  const SlidingResult ru = analyze_sliding(moving_blob(u, 10e-3), o);
  EXPECT_LT(std::abs(ru.drift), 0.1 * 3.36);
  EXPECT_EQ(ru.state, SlidingState::decelerating);
}

// Snapshots with the droplet in the air (no fluid particle within contact_reach of a solid: a
// fall before it lands) are left out of the window; gap NaN (no solids known) is no such check.
TEST(Sliding, SnapshotsInTheAirAreLeftOutOfTheWindow) {
  auto samples = moving_blob([](double t) { return t < 2e-3 ? 9.81 * t : 0.04; }, 5e-3);
  for (auto& s : samples) s.gap = s.time < 2.25e-3 ? INFINITY : 0.5 * kDx;
  SlidingOptions o = downhill_x(4.905);
  o.contact_reach = 3.42 * kDx;
  const SlidingResult r = analyze_sliding(samples, o);
  EXPECT_EQ(r.airborne_times.size(), 5u);  // 0 .. 2 ms
  EXPECT_EQ(r.n_window, 6u);               // 2.5 .. 5 ms
  EXPECT_NEAR(r.t0, 2.5e-3, 1e-15);
  EXPECT_NEAR(r.v, 0.04, 1e-12);
  EXPECT_EQ(r.state, SlidingState::steady);
  EXPECT_TRUE(r.series[0].airborne);
  EXPECT_FALSE(r.series.back().airborne);
  o.contact_reach = 0;  // (no check)
  EXPECT_EQ(analyze_sliding(samples, o).n_window, 11u);
  // A window in the air but for one snapshot: refused, saying so.
  o.contact_reach = 3.42 * kDx;
  o.t_to = 2.75e-3;
  try {
    analyze_sliding(samples, o);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("it is in the air"), std::string::npos) << e.what();
  }
}

// The distance of the fluid to the solids: the nearest pair within the reach, +inf beyond it;
// on a periodic axis the minimum image.
TEST(Sliding, SolidProximity) {
  std::vector<Vec3> floor;
  for (int i = 0; i < 20; ++i)
    for (int k = 0; k < 20; ++k) floor.push_back({(i + 0.5) * kDx, -0.5 * kDx, (k + 0.5) * kDx});
  const SolidProximity s(floor, 3.42 * kDx);
  EXPECT_NEAR(s.nearest({{5.5 * kDx, 2.5 * kDx, 5.5 * kDx}, {5.5 * kDx, 1.5 * kDx, 7.5 * kDx}}), 2 * kDx, 1e-15);
  EXPECT_EQ(s.nearest({{5.5 * kDx, 4.0 * kDx, 5.5 * kDx}}), INFINITY);  // 4.5 dx > 3.42 dx
  EXPECT_EQ(s.nearest({}), INFINITY);
  PeriodicLengths p;
  p.L[0] = 20 * kDx;  // x periodic over [0, 20 dx): a point at x = -1 dx (an unwrapped droplet) is near x = 19.5 dx
  const SolidProximity sp(std::vector<Vec3>{{19.5 * kDx, 0, 0}}, 3.42 * kDx, p);
  EXPECT_NEAR(sp.nearest({{-1.0 * kDx, 0, 0}}), 0.5 * kDx, 1e-15);
  EXPECT_NEAR(sp.nearest({{0.5 * kDx, 0, 0}}), 1.0 * kDx, 1e-15);
  EXPECT_NEAR(SolidProximity(std::vector<Vec3>{{0.2 * kDx, 0, 0}}, 3.42 * kDx, p).nearest({{19.9 * kDx, 0, 0}}),
              0.3 * kDx, 1e-15);
  EXPECT_THROW(SolidProximity(floor, 0), std::invalid_argument);
}

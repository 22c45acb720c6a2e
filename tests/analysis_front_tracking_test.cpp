// Fracture front tracking (dissertation §5.3.1, Eq. 5.22–5.27; §5.3.3 fingertips) on synthetic
// fluid sets whose fronts move at known speeds.
#include "analysis/front_tracking.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/clusters.hpp"

using namespace pfsph;

namespace {

// Flow along -y from the inlet at y = origin; width along x in [0, n_sections) with unit-wide
// sections; a column of particles at the centre of each section from the inlet down to its
// front z_k (spacing 0.05).
constexpr double kOrigin = 10.0;

std::vector<Vec3> columns(const std::vector<double>& fronts) {
  std::vector<Vec3> pts;
  for (std::size_t k = 0; k < fronts.size(); ++k) {
    if (fronts[k] < 0) continue;  // dry section
    for (double s = fronts[k]; s >= 0; s -= 0.05) pts.push_back({k + 0.5, kOrigin - s, 0.0});
  }
  return pts;
}

FrontOptions options(int n) {
  FrontOptions o;
  o.flow = {1, -1};
  o.width_axis = 0;
  o.sections = n;
  o.width_lo = 0;
  o.width_hi = n;
  o.origin = kOrigin;
  return o;
}

}  // namespace

TEST(FrontTracking, ParsesAxes) {
  const AxisDirection a = parse_axis_direction("-y");
  EXPECT_EQ(a.axis, 1);
  EXPECT_EQ(a.sign, -1);
  EXPECT_EQ(parse_axis_direction("z").sign, 1);
  EXPECT_EQ(parse_axis_direction("+x").axis, 0);
  EXPECT_EQ(parse_axis("z"), 2);
  EXPECT_THROW(parse_axis_direction("w"), std::invalid_argument);
  EXPECT_THROW(parse_axis_direction("--y"), std::invalid_argument);
  EXPECT_THROW(parse_axis("-x"), std::invalid_argument);
}

// Four sections with fronts at v_k t, v = 1, 2, 3, 4 m/s: v_sec exact, v_mean = 2.5 (Eq. 5.25),
// s = sqrt(1.25) (population standard deviation over the sections).
TEST(FrontTracking, SectionVelocitiesMeanAndSpread) {
  const std::vector<double> v = {1, 2, 3, 4};
  FrontTracker tr(options(4));
  for (int i = 1; i <= 6; ++i) {
    const double t = 0.5 * i;
    std::vector<double> z;
    for (double vk : v) z.push_back(vk * t);
    tr.add(t, columns(z));
  }
  const FrontResult r = tr.finish();
  ASSERT_EQ(r.sections.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(r.sections[k].v_sec, v[k], 1e-9) << "section " << k;
    EXPECT_NEAR(r.sections[k].v_chord, v[k], 1e-9);
    EXPECT_DOUBLE_EQ(r.sections[k].lo, k);
    EXPECT_EQ(r.sections[k].n_wet, 6u);
  }
  EXPECT_NEAR(r.v_mean, 2.5, 1e-9);
  EXPECT_NEAR(r.s, std::sqrt(1.25), 1e-9);
  EXPECT_NEAR(r.s_rel, std::sqrt(1.25) / 2.5, 1e-9);
  EXPECT_EQ(r.n_window, 6u);
  EXPECT_NEAR(r.samples.back().front_max, 12.0, 1e-9);
}

// A flat front (all sections equal) has s = 0; a dry section counts as v_sec = 0 (front at the
// inlet), which is what makes fingering fronts have a large s.
TEST(FrontTracking, FlatFrontAndDrySection) {
  FrontTracker flat(options(5));
  FrontTracker fingers(options(5));
  for (int i = 0; i < 5; ++i) {
    const double t = 0.1 * i;
    flat.add(t, columns(std::vector<double>(5, 0.7 * t)));
    fingers.add(t, columns({0.7 * t, -1, 0.7 * t, -1, 0.7 * t}));
  }
  const FrontResult a = flat.finish();
  EXPECT_NEAR(a.v_mean, 0.7, 1e-9);
  EXPECT_NEAR(a.s, 0.0, 1e-9);
  const FrontResult b = fingers.finish();
  EXPECT_EQ(b.sections[1].n_wet, 0u);
  EXPECT_DOUBLE_EQ(b.sections[1].v_sec, 0.0);
  EXPECT_TRUE(std::isnan(b.samples[2].front[1]));
  EXPECT_NEAR(b.v_mean, 0.7 * 3 / 5, 1e-9);
  EXPECT_NEAR(b.s, 0.7 * std::sqrt(6.0) / 5, 1e-9);  // values {v,0,v,0,v}: sd = v sqrt(6)/5
}

// The fit window: a front at rest until t = 1, then moving at 2 m/s; fitting [1, 2] gives 2.
TEST(FrontTracking, TimeWindowSelectsTheFit) {
  FrontOptions o = options(1);
  o.t_from = 1.0;
  FrontTracker tr(o);
  for (int i = 0; i <= 8; ++i) {
    const double t = 0.25 * i;
    tr.add(t, columns({t <= 1 ? 0.5 : 0.5 + 2 * (t - 1)}));
  }
  const FrontResult r = tr.finish();
  EXPECT_EQ(r.n_window, 5u);
  EXPECT_DOUBLE_EQ(r.t0, 1.0);
  EXPECT_NEAR(r.v_mean, 2.0, 1e-9);
  // Without the window the rest phase pulls the slope down.
  FrontTracker all(options(1));
  for (int i = 0; i <= 8; ++i) {
    const double t = 0.25 * i;
    all.add(t, columns({t <= 1 ? 0.5 : 0.5 + 2 * (t - 1)}));
  }
  EXPECT_LT(all.finish().v_mean, 1.5);
}

// A fit window by the front's position (front_from, front_to of the way to the plane): the
// front at rest at 0.05 of the way until t = 1, then at 2 m/s to the plane 4 m away and past it.
// From 0.1 to 0.9 of the way: the moving frames from z = 0.7 m (t = 1.25, the first at 0.4 m or
// more) to the last before one past 3.6 m (t = 2.5, z = 3.2 m), and their slope alone; the rest
// and the frames past 0.9 are left out.
TEST(FrontTracking, FrontWindowSelectsTheFit) {
  auto front_at = [](double t) { return t <= 1 ? 0.2 : 0.2 + 2 * (t - 1); };
  FrontOptions o = options(1);
  o.plane = kOrigin - 4.0;
  o.front_from = 0.1;
  o.front_to = 0.9;
  FrontTracker tr(o);
  for (int i = 0; i <= 12; ++i) tr.add(0.25 * i, columns({front_at(0.25 * i)}));
  const FrontResult r = tr.finish();
  EXPECT_DOUBLE_EQ(r.t0, 1.25);
  EXPECT_DOUBLE_EQ(r.t1, 2.5);
  EXPECT_EQ(r.n_window, 6u);
  EXPECT_NEAR(r.v_mean, 2.0, 1e-9);
  EXPECT_NEAR(r.front_t0 / 4.0, 0.175, 1e-9);  // (z = 0.7: the first frame at 0.1 or more)
  // (a time window narrows it further: both apply)
  o.t_to = 2.0;
  FrontTracker both(o);
  for (int i = 0; i <= 12; ++i) both.add(0.25 * i, columns({front_at(0.25 * i)}));
  EXPECT_DOUBLE_EQ(both.finish().t1, 2.0);
  // Fewer than two frames between the fractions: refused, naming the front's share per frame.
  o.t_to = FrontOptions::inf;
  o.front_from = 0.99;
  o.front_to = 1.0;
  FrontTracker none(o);
  for (int i = 0; i <= 12; ++i) none.add(0.25 * i, columns({front_at(0.25 * i)}));
  try {
    none.finish();
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("between 0.99 and 1 of the way to the plane"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("3 s: 1.05"), std::string::npos) << e.what();
  }
  // Bad options: outside [0, 1], an empty range, no plane.
  FrontOptions bad = options(1);
  bad.plane = kOrigin - 4.0;
  bad.front_from = 1.5;
  EXPECT_THROW(FrontTracker{bad}, std::invalid_argument);
  bad.front_from = 0.5;
  bad.front_to = 0.5;
  EXPECT_THROW(FrontTracker{bad}, std::invalid_argument);
  bad.front_to = 0.9;
  bad.plane = FrontOptions::nan;
  EXPECT_THROW(FrontTracker{bad}, std::invalid_argument);
}

// Fingertips with a window by the front: found in every frame, kept for the window's only. The
// column in section 1 reaches 0.25, 0.375, ... 0.875 of the way to the plane (4 m) at t = 0,
// 0.1, ... 0.5; a detached slug behind it (s = 0.3 .. 0.8 m in section 2) is a tip in each.
TEST(FrontTracking, FrontWindowKeepsTheWindowsTips) {
  FrontOptions o = options(2);
  o.link = 0.075;
  o.dx = 0.05;
  o.plane = kOrigin - 4.0;
  auto run = [](const FrontOptions& opt) {
    FrontTracker tr(opt);
    for (int i = 0; i < 6; ++i) {
      std::vector<Vec3> pts = columns({1.0 + 0.5 * i, -1});
      for (int j = 0; j <= 10; ++j)
        for (int w = 0; w < 2; ++w) pts.push_back({1.4 + 0.05 * w, kOrigin - (0.3 + 0.05 * j), 0});
      tr.add(0.1 * i, pts);
    }
    return tr.finish();
  };
  EXPECT_EQ(run(o).tips.size(), 6u);
  o.front_from = 0.3;
  o.front_to = 0.7;
  const FrontResult r = run(o);
  EXPECT_EQ(r.n_window, 3u);
  EXPECT_NEAR(r.t0, 0.1, 1e-12);
  EXPECT_NEAR(r.t1, 0.3, 1e-12);
  ASSERT_EQ(r.tips.size(), 3u);
  for (const Fingertip& t : r.tips) EXPECT_TRUE(t.time >= r.t0 && t.time <= r.t1) << t.time;
}

// Arrival at a plane, linearly interpolated between snapshots: z = t^2 at t = 0, 1, 2, 3 reaches
// z = 2 at 1 + (2 - 1)/(4 - 1) = 4/3 s; z = t/2 never does; per section and overall.
TEST(FrontTracking, ArrivalTimeInterpolation) {
  FrontOptions o = options(2);
  o.plane = kOrigin - 2.0;  // the plane's coordinate along y
  FrontTracker tr(o);
  for (int i = 0; i <= 3; ++i) {
    const double t = i;
    tr.add(t, columns({t * t, 0.5 * t}));
  }
  const FrontResult r = tr.finish();
  EXPECT_DOUBLE_EQ(r.plane_distance, 2.0);
  EXPECT_NEAR(r.sections[0].arrival, 4.0 / 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(r.sections[1].arrival)) << "z = t/2 reaches only 1.5 by t = 3";
  EXPECT_NEAR(r.arrival, 4.0 / 3.0, 1e-12);
  EXPECT_FALSE(r.arrived_at_first);

  FrontOptions far = options(1);
  far.plane = kOrigin - 100.0;
  FrontTracker tf(far);
  tf.add(0, columns({1}));
  tf.add(1, columns({2}));
  EXPECT_TRUE(std::isnan(tf.finish().arrival));
}

// A plane at the inlet up to rounding (0.1 + 0.2 against 0.3) lies 0 m from it, and is refused
// with "0 m" in the message, not 5.55e-17 m (nor taken as downstream).
TEST(FrontTracking, PlaneAtTheInletUpToRoundingIsAtIt) {
  FrontOptions o = options(1);
  o.dx = 0.05;
  o.origin = 0.1 + 0.2;
  o.plane = 0.3;
  FrontTracker tr(o);
  tr.add(0, {{0.5, 0.2, 0.0}});
  tr.add(1, {{0.5, 0.1, 0.0}});
  try {
    tr.finish();
    FAIL() << "a plane at the inlet was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the arrival plane lies 0 m from the inlet"), std::string::npos) << e.what();
  }
}

// Fracture numbers: the dissertation's smooth fracture (b = 2 mm, d = 10 cm, water):
// Q = 5.06e-4 m^3/s gives q = 2.53 m/s (Eq. 5.26) and K_s = b^2/12 rho g / mu = 2.52 m/s
// (Eq. 5.23), the stability threshold of §5.3.1 (Eq. 5.22); v* = v_mean / b (Eq. 5.27).
TEST(FrontTracking, FractureNumbers) {
  FrontOptions o = options(20);
  o.width_lo = 0;
  o.width_hi = 0.1;
  o.aperture = 2e-3;
  o.Q = 5.06e-4;
  FrontTracker tr(o);
  std::vector<Vec3> a, b;
  for (int k = 0; k < 20; ++k) {
    a.push_back({0.0025 + 0.005 * k, kOrigin - 0.01, 0});
    b.push_back({0.0025 + 0.005 * k, kOrigin - 0.035, 0});
  }
  tr.add(0.0, a);
  tr.add(0.01, b);
  const FrontResult r = tr.finish();
  EXPECT_NEAR(r.v_mean, 2.5, 1e-9);
  EXPECT_NEAR(r.q, 2.53, 1e-9);
  EXPECT_NEAR(r.K_s, 2.0e-3 * 2.0e-3 / 12 * 1000 * 9.81 / 1.296e-3, 1e-12);
  EXPECT_NEAR(r.K_s, 2.52, 0.01);
  EXPECT_NEAR(r.v_norm, 1250.0, 1e-6);
  EXPECT_NEAR(r.q_over_Ks_cos_phi, 2.53 / r.K_s, 1e-12);
}

// min_cluster: a lone particle far ahead of a section's column moves the front unless clusters
// smaller than min_cluster are ignored.
TEST(FrontTracking, MinClusterIgnoresSpray) {
  FrontOptions o = options(1);
  o.link = 0.075;
  FrontOptions filtered = o;
  filtered.min_cluster = 3;
  FrontTracker raw(o), clean(filtered);
  for (int i = 0; i < 3; ++i) {
    std::vector<Vec3> pts = columns({1.0 + i});
    pts.push_back({0.5, kOrigin - 8.0, 0});  // stray particle
    raw.add(i, pts);
    clean.add(i, pts);
  }
  EXPECT_NEAR(raw.finish().samples[0].front[0], 8.0, 1e-12);
  const FrontResult c = clean.finish();
  EXPECT_NEAR(c.samples[0].front[0], 1.0, 1e-12);
  EXPECT_NEAR(c.v_mean, 1.0, 1e-9);
}

// Fingertips: a detached slug (lattice 0.05, s from 2.0 to 2.5, two particles wide) moving at
// 0.3 m/s is one tip per snapshot with L_tip = 0.5 + dx; the column joined to the inlet is not.
TEST(FrontTracking, FingertipLengthAndVelocity) {
  FrontOptions o = options(2);
  o.link = 0.075;
  o.dx = 0.05;
  o.aperture = 2e-3;
  FrontTracker tr(o);
  for (int i = 0; i < 3; ++i) {
    const double t = 0.1 * i;
    std::vector<Vec3> pts = columns({1.0, -1});
    std::vector<Vec3> vel(pts.size(), Vec3{0, -0.05, 0});
    for (int j = 0; j <= 10; ++j)
      for (int w = 0; w < 2; ++w) {
        pts.push_back({1.4 + 0.05 * w, kOrigin - (2.0 + 0.03 * i + 0.05 * j), 0});
        vel.push_back({0, -0.3, 0});
      }
    tr.add(t, pts, &vel);
  }
  const FrontResult r = tr.finish();
  ASSERT_EQ(r.tips.size(), 3u);
  for (const Fingertip& t : r.tips) {
    EXPECT_EQ(t.n, 22u);
    EXPECT_NEAR(t.length, 0.55, 1e-9);
    EXPECT_NEAR(t.width, 0.1, 1e-9);
    EXPECT_NEAR(t.velocity, 0.3, 1e-12);
    EXPECT_NEAR(t.v_hat, 0.3 / r.K_s, 1e-12);
  }
  EXPECT_NEAR(r.tips[1].trail, 2.03, 1e-9);
  EXPECT_NEAR(r.tip_mean_length, 0.55, 1e-9);
}

// want_tips = false (--no-tips): no fingertips also when a link is set for min_cluster, which
// still filters the front (before, a link > 0 alone turned the tips on).
TEST(FrontTracking, NoTipsWithMinCluster) {
  FrontOptions o = options(2);
  o.link = 0.075;
  o.dx = 0.05;
  o.min_cluster = 3;
  o.want_tips = false;
  FrontTracker tr(o);
  for (int i = 0; i < 3; ++i) {
    std::vector<Vec3> pts = columns({1.0, -1});
    for (int j = 0; j <= 10; ++j) pts.push_back({1.4, kOrigin - (2.0 + 0.03 * i + 0.05 * j), 0});  // a slug
    pts.push_back({0.5, kOrigin - 5.0, 0});  // spray, far ahead
    tr.add(0.1 * i, pts);
  }
  const FrontResult r = tr.finish();
  EXPECT_TRUE(r.tips.empty()) << r.tips.size() << " tips";
  EXPECT_NEAR(r.samples[0].front[0], 1.0, 1e-9);  // the spray left out
  o.want_tips = true;
  FrontTracker with(o);
  for (int i = 0; i < 3; ++i) {
    std::vector<Vec3> pts = columns({1.0, -1});
    for (int j = 0; j <= 10; ++j) pts.push_back({1.4, kOrigin - (2.0 + 0.03 * i + 0.05 * j), 0});
    with.add(0.1 * i, pts);
  }
  EXPECT_EQ(with.finish().tips.size(), 3u);
}

// Periodic width (x in [0, 2), period 2): a detached slug two particles wide straddling the
// face x = 0 / 2 is one fingertip, of width 0.1 + dx and centred on the face (within the
// period), and min_cluster does not drop its halves from the front; a column joined to the
// inlet across the face is no tip either.
TEST(FrontTracking, PeriodicWidthKeepsAStraddlingSlugWhole) {
  FrontOptions o = options(2);
  o.link = 0.075;
  o.dx = 0.05;
  o.min_cluster = 15;
  o.tip_min_particles = 15;
  o.periodic.L[0] = 2;
  FrontTracker tr(o);
  for (int i = 0; i < 3; ++i) {
    const double t = 0.1 * i;
    std::vector<Vec3> pts, vel;
    for (double s = 0; s <= 1.0 + 1e-9; s += 0.05)  // joined to the inlet, across the face
      for (double x : {0.025, 1.975}) {
        pts.push_back({x, kOrigin - s, 0});
        vel.push_back({0, -0.05, 0});
      }
    for (int j = 0; j <= 10; ++j)  // the slug: 11 particles at each side of the face
      for (double x : {0.025, 1.975}) {
        pts.push_back({x, kOrigin - (2.0 + 0.03 * i + 0.05 * j), 0});
        vel.push_back({0, -0.3, 0});
      }
    tr.add(t, pts, &vel);
  }
  const FrontResult r = tr.finish();
  ASSERT_EQ(r.tips.size(), 3u);
  for (const Fingertip& t : r.tips) {
    EXPECT_EQ(t.n, 22u);
    EXPECT_NEAR(t.width, 0.1, 1e-9);
    EXPECT_TRUE(std::abs(t.centre_width) < 1e-9 || std::abs(t.centre_width - 2) < 1e-9) << t.centre_width;
    EXPECT_NEAR(t.velocity, 0.3, 1e-6);
    EXPECT_NEAR(t.length, 0.55, 1e-9);
  }
  // The slug leads both sections; min_cluster kept its halves (11 particles each).
  EXPECT_NEAR(r.samples[0].front[0], 2.5, 1e-9);
  EXPECT_NEAR(r.samples[0].front[1], 2.5, 1e-9);
  EXPECT_NEAR(r.v_mean, 0.3, 1e-9);
}

// A detached film filling the periodic width is one tip with the period as its width and no
// centre.
TEST(FrontTracking, PeriodicWidthFilmAllRound) {
  FrontOptions o = options(2);
  o.link = 0.075;
  o.dx = 0.05;
  o.periodic.L[0] = 2;
  FrontTracker tr(o);
  for (int i = 0; i < 2; ++i) {
    std::vector<Vec3> pts;
    for (int k = 0; k < 40; ++k)
      for (int j = 0; j < 3; ++j) pts.push_back({0.025 + 0.05 * k, kOrigin - (1.0 + 0.1 * i + 0.05 * j), 0});
    tr.add(i, pts);
  }
  const FrontResult r = tr.finish();
  ASSERT_EQ(r.tips.size(), 2u);
  EXPECT_EQ(r.tips[0].n, 120u);
  EXPECT_NEAR(r.tips[0].width, 2.0, 1e-12);
  EXPECT_TRUE(std::isnan(r.tips[0].centre_width));
}

// An inclined fracture (phi = 30 deg about x, Doc case-format [body.fracture]): the flow
// coordinate is v = y cos phi - z sin phi, the flow runs towards -v. A front moving at 4 m/s
// along the plane gives v_sec = 4 (along -y it would be cos phi of that); a detached slug's
// length and velocity are along the plane too.
TEST(FrontTracking, InclinedFlowDirection) {
  const double phi = 30 * M_PI / 180;
  const Vec3 e_v{0, std::cos(phi), -std::sin(phi)}, down = -1.0 * e_v;
  FrontOptions o = options(2);
  o.flow_vector = e_v;
  o.origin = 0;  // v of the inlet
  o.link = 0.075;
  o.dx = 0.05;
  FrontTracker tr(o);
  const Vec3 inlet = 0.0 * e_v;
  for (int i = 0; i < 3; ++i) {
    const double t = 0.1 * i;
    std::vector<Vec3> pts, vel;
    for (int k = 0; k < 2; ++k)
      for (double s = (k + 1.0) * 2 * t; s >= 0; s -= 0.05) {
        pts.push_back(Vec3{k + 0.5, 0, 0} + inlet + s * down);
        vel.push_back(0.0 * down);
      }
    for (int j = 0; j <= 10; ++j) {  // slug, s from 2 to 2.5 along the plane, at 0.3 m/s
      pts.push_back(Vec3{0.2, 0, 0} + (2.0 + 0.05 * j) * down);
      vel.push_back(0.3 * down);
    }
    tr.add(t, pts, &vel);
  }
  const FrontResult r = tr.finish();
  EXPECT_NEAR(r.sections[1].v_sec, 4.0, 1e-6);
  ASSERT_EQ(r.tips.size(), 3u);
  EXPECT_NEAR(r.tips[0].length, 0.55, 1e-9);
  EXPECT_NEAR(r.tips[0].velocity, 0.3, 1e-6);
  // The width axis must lie in the plane (perpendicular to the flow direction).
  o.flow_vector = Vec3{0.5, 1, 0};
  EXPECT_THROW(FrontTracker{o}, std::invalid_argument);
}

TEST(FrontTracking, RejectsBadInput) {
  FrontOptions o = options(4);
  o.width_axis = 1;  // same as the flow axis
  EXPECT_THROW(FrontTracker{o}, std::invalid_argument);
  o = options(4);
  o.sections = 0;
  EXPECT_THROW(FrontTracker{o}, std::invalid_argument);
  o = options(4);
  o.width_hi = o.width_lo;
  EXPECT_THROW(FrontTracker{o}, std::invalid_argument);
  o = options(4);
  o.origin = FrontOptions::nan;
  EXPECT_THROW(FrontTracker{o}, std::invalid_argument);
  o = options(4);
  o.min_cluster = 5;  // without a linking distance
  EXPECT_THROW(FrontTracker{o}, std::invalid_argument);

  // No fluid in any snapshot (empty snapshots, or fluid outside the width range).
  FrontTracker empty(options(4));
  empty.add(0, {});
  empty.add(1, {Vec3{-5, 9, 0}});
  EXPECT_THROW(empty.finish(), std::runtime_error);
  // Times must increase; two frames in the window are needed.
  FrontTracker tr(options(4));
  tr.add(1, columns({1, 1, 1, 1}));
  EXPECT_THROW(tr.add(1, columns({1, 1, 1, 1})), std::invalid_argument);
  EXPECT_THROW(tr.finish(), std::runtime_error);
  std::vector<Vec3> v(1);
  EXPECT_THROW(tr.add(2, columns({1, 1, 1, 1}), &v), std::invalid_argument);
}

TEST(Clusters, LabelsChainsAndGaps) {
  const std::vector<Vec3> pts = {{0, 0, 0}, {1, 0, 0}, {5, 0, 0}, {2, 0, 0}, {5, 1, 0}};
  const Clusters c = find_clusters(pts, 1.01);
  ASSERT_EQ(c.count(), 2u);
  EXPECT_EQ(c.label[0], c.label[1]);
  EXPECT_EQ(c.label[0], c.label[3]);
  EXPECT_EQ(c.label[2], c.label[4]);
  EXPECT_NE(c.label[0], c.label[2]);
  EXPECT_EQ(c.size[c.label[0]], 3u);
  EXPECT_THROW(find_clusters(pts, 0), std::invalid_argument);
}

// Minimum-image linking on a periodic axis: two points at either face are one cluster (and
// two without the period); a ring filling the period is one; a period of one or two cells.
TEST(Clusters, LinksAcrossPeriodicFaces) {
  PeriodicLengths p;
  p.L[0] = 1;
  const std::vector<Vec3> pair = {{0.02, 0, 0}, {0.98, 0, 0}, {0.5, 0, 0}};
  EXPECT_EQ(find_clusters(pair, 0.05).count(), 3u);
  const Clusters c = find_clusters(pair, 0.05, p);
  ASSERT_EQ(c.count(), 2u);
  EXPECT_EQ(c.label[0], c.label[1]);
  // Points outside [lo, lo + L) are taken modulo the period.
  EXPECT_EQ(find_clusters({{-0.01, 0, 0}, {1.03, 0, 0}}, 0.05, p).count(), 1u);
  std::vector<Vec3> ring;
  for (int k = 0; k < 25; ++k) ring.push_back({0.04 * k + 0.01, 0.3, 0});
  EXPECT_EQ(find_clusters(ring, 0.05, p).count(), 1u);
  for (double link : {0.4, 0.7}) {  // two cells, one cell of the period
    const Clusters q = find_clusters({{0.05, 0, 0}, {0.8, 0, 0}, {0.4, 5, 0}}, link, p);
    EXPECT_EQ(q.count(), 2u) << link;
    EXPECT_EQ(q.label[0], q.label[1]) << link;
  }
  p.L[1] = -1;
  EXPECT_THROW(find_clusters(pair, 0.05, p), std::invalid_argument);
}

// A section already at or past the plane in the first frame "arrives" at that frame's time:
// flagged per section, as the whole fracture's arrival is. A dry section's fronts at the window
// ends are NaN (as the per-frame fronts), not 0.
TEST(FrontTracking, SectionArrivalAtFirstFrameFlaggedAndDryFrontsNaN) {
  FrontOptions o = options(3);
  o.plane = kOrigin - 2.0;  // 2 from the inlet
  FrontTracker tr(o);
  for (int i = 0; i <= 3; ++i) {
    const double t = i;
    tr.add(t, columns({2.5 + t, t, -1}));  // section 1 past the plane at t = 0; section 3 dry
  }
  const FrontResult r = tr.finish();
  EXPECT_TRUE(r.sections[0].arrived_at_first);
  EXPECT_DOUBLE_EQ(r.sections[0].arrival, 0.0);
  EXPECT_FALSE(r.sections[1].arrived_at_first);
  EXPECT_NEAR(r.sections[1].arrival, 2.0, 1e-12);
  EXPECT_FALSE(r.sections[2].arrived_at_first);
  EXPECT_TRUE(std::isnan(r.sections[2].arrival));
  EXPECT_TRUE(r.arrived_at_first);
  EXPECT_NEAR(r.sections[0].front_first, 2.5, 1e-12);
  EXPECT_NEAR(r.sections[1].front_last, 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(r.sections[2].front_first));
  EXPECT_TRUE(std::isnan(r.sections[2].front_last));
  EXPECT_DOUBLE_EQ(r.sections[2].v_sec, 0.0);  // (the fit still takes a dry section's front at the inlet)
}

// A flow direction along a periodic axis: fluid leaving through the periodic face comes back in
// upstream, and its distance from the inlet was taken from where it reappeared. A frame with
// fluid at that face is refused, naming the axis and domain.periodic; clear of it, the positions
// are the unwrapped ones and the result is the closed axis's.
TEST(FrontTracking, FlowAlongPeriodicAxisRefusedAtTheFace) {
  FrontOptions closed = options(2);
  closed.dx = 0.05;
  FrontOptions o = closed;
  o.periodic.L[1] = 20;
  o.periodic.lo[1] = -8;  // faces at y = -8 and 12: the inlet at y = 10
  FrontTracker a(closed), b(o);
  for (int i = 0; i <= 3; ++i) {
    a.add(i, columns({2.0 * i, 1.0 * i}));
    b.add(i, columns({2.0 * i, 1.0 * i}));  // (down to y = 4: clear of the face)
  }
  EXPECT_DOUBLE_EQ(b.finish().v_mean, a.finish().v_mean);

  FrontTracker c(o);
  c.add(0, columns({1, 1}));
  try {
    c.add(1, columns({17.98, 1}));  // y = -7.98: 0.02 from the face y = -8
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("the flow direction runs along y, which is periodic (case key domain.periodic)"), std::string::npos) << m;
    EXPECT_NE(m.find("periodic face y = -8 m"), std::string::npos) << m;
  }
  // (an inclined flow direction with a component along the periodic axis too)
  FrontOptions inc = o;
  inc.flow_vector = {0, 1, 1};
  FrontTracker d(inc);
  EXPECT_THROW(d.add(0, {{0.5, 11.99, 0}}), std::invalid_argument);
  // (across the periodic axis: no check)
  FrontOptions across = options(2);
  across.periodic.L[0] = 2;
  FrontTracker e(across);
  EXPECT_NO_THROW(e.add(0, {{0.0, kOrigin, 0}}));
  // (nothing to tell the face by: refused at once)
  FrontOptions bare = o;
  bare.dx = 0;
  EXPECT_THROW(FrontTracker{bare}, std::invalid_argument);
}

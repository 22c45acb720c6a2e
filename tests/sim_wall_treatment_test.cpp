// The no-penetration correction (spec §3, Chapter 5.2) and its velocity rules
// (physics.wall_velocity): the evaluator on its own, and one fluid particle pushed into a wall.
#include <gtest/gtest.h>

#include <cmath>

#include "physics/density.hpp"
#include "physics/wall_treatment.hpp"
#include "sim/simulation.hpp"
#include "sim_test_util.hpp"

using namespace pfsph;

namespace {
WallTreatment rule(WallVelocity r) {
  WallTreatment w;
  w.velocity_rule = r;
  return w;
}
}  // namespace

TEST(WallVelocityRule, InvertTurnsEveryComponent) {
  const double n[3] = {0, 1, 0};
  double into[3] = {0.5, -1.0, 0.25}, away[3] = {0.5, 1.0, 0.25};
  rule(WallVelocity::invert).new_velocity(into, n);
  rule(WallVelocity::invert).new_velocity(away, n);
  EXPECT_DOUBLE_EQ(into[0], -0.5); EXPECT_DOUBLE_EQ(into[1], 1.0); EXPECT_DOUBLE_EQ(into[2], -0.25);
  EXPECT_DOUBLE_EQ(away[0], -0.5); EXPECT_DOUBLE_EQ(away[1], -1.0); EXPECT_DOUBLE_EQ(away[2], -0.25);
}

TEST(WallVelocityRule, ApproachingTurnsOnlyAParticleMovingIntoTheWall) {
  const double n[3] = {0, 1, 0};
  double into[3] = {0.5, -1.0, 0.25}, away[3] = {0.5, 1.0, 0.25};
  rule(WallVelocity::approaching).new_velocity(into, n);
  rule(WallVelocity::approaching).new_velocity(away, n);
  EXPECT_DOUBLE_EQ(into[0], -0.5); EXPECT_DOUBLE_EQ(into[1], 1.0); EXPECT_DOUBLE_EQ(into[2], -0.25);
  EXPECT_DOUBLE_EQ(away[0], 0.5); EXPECT_DOUBLE_EQ(away[1], 1.0); EXPECT_DOUBLE_EQ(away[2], 0.25);
}

TEST(WallVelocityRule, ReflectTurnsTheNormalPartOnly) {
  // An oblique normal: v.n = -1 for v = (0, -sqrt2, 0), n = (1, 1, 0)/sqrt2.
  const double s = std::sqrt(0.5);
  const double n[3] = {s, s, 0};
  double v[3] = {0.0, -std::sqrt(2.0), 0.3};
  rule(WallVelocity::reflect).new_velocity(v, n);
  EXPECT_NEAR(v[0], std::sqrt(2.0), 1e-15);  // v - 2 (v.n) n = (0,-sqrt2) + 2 (s, s) = (sqrt2, 0)
  EXPECT_NEAR(v[1], 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(v[2], 0.3);
  // Speed kept, and a particle already leaving is left alone.
  double away[3] = {0.2, 0.4, -0.1};
  rule(WallVelocity::reflect).new_velocity(away, n);
  EXPECT_DOUBLE_EQ(away[0], 0.2); EXPECT_DOUBLE_EQ(away[1], 0.4); EXPECT_DOUBLE_EQ(away[2], -0.1);
  // No normal (an isolated particle): nothing to turn.
  const double none[3] = {0, 0, 0};
  double w[3] = {1, -1, 0};
  rule(WallVelocity::reflect).new_velocity(w, none);
  rule(WallVelocity::approaching).new_velocity(w, none);
  EXPECT_DOUBLE_EQ(w[0], 1); EXPECT_DOUBLE_EQ(w[1], -1);
}

namespace {
// A solid floor (y < 0) under a fluid layer, periodic in x and z; one fluid particle of the
// lowest layer is moved a quarter spacing into the floor with velocity v0, and one step with a
// tiny fixed dt is taken, so that only the correction changes its velocity.
struct Penetration {
  double y_before, y_after;
  double v[3];
  std::uint64_t corrections;
};

// The water: a box of the given lattice cells (x and z from 0 to 8, y from 0), on the floor.
CaseConfig floor_case(double water_layers, WallPenetration rule, double x0 = 0, double x1 = 8,
                      double z0 = 0, double z1 = 8) {
  const double dx = 1e-4;
  CaseConfig c = test::water_case(dx);
  c.gamma = 7;
  c.s_ff = 0;
  c.pairwise_force = false;
  c.dt_fixed = 1e-9;
  c.wall_penetration = rule;
  c.periodic[0] = c.periodic[2] = true;
  const double W = 8 * dx;
  c.lo = {0, -5 * dx, 0};
  c.hi = {W, 8 * dx, W};
  c.bodies = {test::box_body("floor", "solid", {0, -5 * dx, 0}, {W, 0, W}),
              test::box_body("water", "fluid", {x0 * dx, 0, z0 * dx}, {x1 * dx, water_layers * dx, z1 * dx})};
  return c;
}

Penetration push_into_floor(WallVelocity r, const double v0[3],
                            WallPenetration rule = WallPenetration::proximity_ratio) {
  const double dx = 1e-4;
  CaseConfig c = floor_case(6, rule);
  c.wall_velocity = r;
  Simulation built(c);
  Particles p = built.particles();
  p.drop_ghosts();
  // The fluid particle at the centre of the lowest layer (y = dx/2).
  std::size_t k = p.n_local;
  for (std::size_t i = 0; i < p.n_local; ++i)
    if (p.kind[i] == Kind::fluid && std::abs(p.y[i] - 0.5 * dx) < 1e-9 &&
        std::abs(p.x[i] - 4.5 * dx) < 1e-9 && std::abs(p.z[i] - 4.5 * dx) < 1e-9)
      k = i;
  EXPECT_LT(k, p.n_local);
  const std::uint64_t id = p.id[k];
  // Into the floor: a quarter spacing below its surface, just above the top solid layer's
  // centres (y = -dx/2), so it sits on no solid particle.
  p.y[k] = -0.25 * dx;
  p.vx[k] = v0[0]; p.vy[k] = v0[1]; p.vz[k] = v0[2];
  Penetration out{};
  out.y_before = p.y[k];
  Simulation sim(c, p, 0.0, c.dt_fixed.value(), 0);
  sim.step();
  const Particles& q = sim.particles();
  for (std::size_t i = 0; i < q.n_local; ++i)
    if (q.id[i] == id) {
      out.y_after = q.y[i];
      out.v[0] = q.vx[i]; out.v[1] = q.vy[i]; out.v[2] = q.vz[i];
    }
  out.corrections = sim.wall_corrections();
  return out;
}
}  // namespace

TEST(WallTreatmentStep, APenetratedParticleIsPushedOutUnderEveryRule) {
  const double into[3] = {0.5, -1.0, 0.0};
  for (WallVelocity r : {WallVelocity::invert, WallVelocity::approaching, WallVelocity::reflect}) {
    const Penetration m = push_into_floor(r, into);
    EXPECT_GE(m.corrections, 1u) << wall_velocity_name(r);
    // Pushed back along the normal (+y): d = dx (1 - phi/0.5), about dx/5 here (phi ~ 0.4).
    EXPECT_GT(m.y_after - m.y_before, 0.1e-4) << wall_velocity_name(r);
    EXPECT_NEAR(m.v[1], 1.0, 0.02) << wall_velocity_name(r);  // no longer moving into the wall
    // The tangential part: turned by invert and approaching, kept by reflect.
    EXPECT_NEAR(m.v[0], r == WallVelocity::reflect ? 0.5 : -0.5, 0.02) << wall_velocity_name(r);
  }
}

TEST(WallTreatmentStep, OnlyInvertSendsALeavingParticleBackIn) {
  const double away[3] = {0.5, 1.0, 0.0};
  const Penetration inv = push_into_floor(WallVelocity::invert, away);
  EXPECT_NEAR(inv.v[1], -1.0, 0.02);
  EXPECT_NEAR(inv.v[0], -0.5, 0.02);
  for (WallVelocity r : {WallVelocity::approaching, WallVelocity::reflect}) {
    const Penetration m = push_into_floor(r, away);
    EXPECT_GE(m.corrections, 1u) << wall_velocity_name(r);  // still pushed out
    EXPECT_GT(m.y_after - m.y_before, 0.1e-4) << wall_velocity_name(r);
    EXPECT_NEAR(m.v[1], 1.0, 0.02) << wall_velocity_name(r);
    EXPECT_NEAR(m.v[0], 0.5, 0.02) << wall_velocity_name(r);
  }
}

// Water resting on the floor, one spacing above its top layer, nowhere inside it: a lone
// particle, and a one-particle line along x, have phi < 0.5 (their own side of the kernel is
// mostly empty), so the spec's criterion corrects them; "solid_density" does not. A whole
// film is corrected by neither, and a penetrated particle by both.
TEST(WallPenetrationRule, WaterOnTheWallIsNotPenetrationUnderSolidDensity) {
  struct Shape { const char* what; double x0, x1, z0, z1; std::size_t n; };
  for (const Shape& w : {Shape{"lone particle", 4, 5, 4, 5, 1}, Shape{"line", 0, 8, 4, 5, 8}}) {
    Simulation a(floor_case(1, WallPenetration::proximity_ratio, w.x0, w.x1, w.z0, w.z1));
    a.step();
    EXPECT_EQ(a.wall_corrections(), w.n) << w.what;
    Simulation b(floor_case(1, WallPenetration::solid_density, w.x0, w.x1, w.z0, w.z1));
    b.step();
    EXPECT_EQ(b.wall_corrections(), 0u) << w.what;
    // The ratio written out is the one the correction used: above 0.5 here.
    const Particles& p = b.particles();
    for (std::size_t i = 0; i < p.n_local; ++i)
      if (p.kind[i] == Kind::fluid) {
        EXPECT_GT(p.proximity_ratio[i], 0.5f) << w.what;
      }
  }
  for (WallPenetration rule : {WallPenetration::proximity_ratio, WallPenetration::solid_density}) {
    Simulation film(floor_case(1, rule));
    film.step();
    EXPECT_EQ(film.wall_corrections(), 0u);
  }
  const double into[3] = {0.5, -1.0, 0.0};
  const Penetration m = push_into_floor(WallVelocity::invert, into, WallPenetration::solid_density);
  EXPECT_GE(m.corrections, 1u);
  EXPECT_GT(m.y_after - m.y_before, 0.1e-4);
  EXPECT_NEAR(m.v[1], 1.0, 0.02);
}

// Where fluid fills its side the two ratios agree, so the push-back distance is the spec's.
TEST(WallPenetrationRule, SolidDensityAgreesWithTheSpecInAFullNeighbourhood) {
  const double dx = 1e-4;
  DensitySummation spec{WendlandC2::make(3.42 * dx), 1e-9, 0.0};
  DensitySummation sd{WendlandC2::make(3.42 * dx), 1e-9, dx * dx * dx};
  const double n = 1.0 / (dx * dx * dx), w0 = spec.W.W0();
  // Full neighbourhood, 30 % wall: both give 0.3.
  const double full[2] = {n - w0, 0.3 * n - w0};
  EXPECT_NEAR(spec.finish(full, true).proximity_ratio, 0.3f, 1e-5);
  EXPECT_NEAR(sd.finish(full, true).proximity_ratio, 0.3f, 1e-5);
  // A film: 60 % of a full neighbourhood, of it 0.25 fluid and 0.35 wall.
  const double film[2] = {0.6 * n - w0, 0.25 * n - w0};
  EXPECT_NEAR(spec.finish(film, true).proximity_ratio, 0.25 / 0.6, 1e-5);
  EXPECT_NEAR(sd.finish(film, true).proximity_ratio, 0.65, 1e-5);
}

// Time-dependent values in a run (sim/time_dependent.cpp): the s_sf a step uses is the
// schedule's value at the time of its force pass; a switch of s_sf changes the motion from
// that step on and not before; a scheduled gravity is what the fluid falls with; and a run
// with a ramp continues bit-identically from a checkpoint.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "io/checkpoint.hpp"
#include "physics/eos.hpp"
#include "sim/simulation.hpp"
#include "sim_test_util.hpp"

using namespace pfsph;

namespace {
// A droplet resting on a slab (Chapter 4 parameters), fixed dt so that step times are exact.
CaseConfig droplet_case() {
  CaseConfig c;
  c.file = "<test>";
  c.dx = 5e-5;
  c.h = 3.42 * c.dx;
  c.c = 4.5;
  c.gamma = 3;
  c.s_ff = 3.5e-6;
  c.g = {0, -9.81, 0};
  c.dt_fixed = 2.0e-6;
  SolidMaterial wall;
  wall.name = "wall";
  c.materials.push_back(wall);
  c.periodic[0] = c.periodic[2] = true;
  c.lo = {0, -2.5e-4, 0};
  c.hi = {8e-4, 8e-4, 8e-4};
  BodySpec slab;
  slab.name = "slab"; slab.kind = "solid"; slab.shape = "box"; slab.material = "wall";
  slab.lo = {0, -2.5e-4, 0}; slab.hi = {8e-4, 0, 8e-4};
  BodySpec drop;
  drop.name = "drop"; drop.kind = "fluid"; drop.shape = "sphere";
  drop.center = {4e-4, 2.3e-4, 4e-4}; drop.radius = 2.0e-4;
  c.bodies = {slab, drop};
  return c;
}

double fluid_ay_sum(const Simulation& s) {
  const Particles& p = s.particles();
  double sum = 0;
  for (std::size_t i = 0; i < p.n_local; ++i)
    if (p.kind[i] == Kind::fluid) sum += p.ay[i];
  return sum;
}
}  // namespace

TEST(TimeDependentRun, RampValueAtEachStep) {
  CaseConfig c = droplet_case();
  c.materials[0].s_sf_schedule = {{0.0, 0.0}, {1.0e-5, 0.0}, {3.0e-5, 2.0e-6}};
  Simulation sim(c);
  EXPECT_EQ(sim.config().materials[0].s_sf, 0.0);
  for (int k = 1; k <= 20; ++k) {
    sim.step();
    const double t = sim.time();  // the force pass of this step ran at t
    EXPECT_EQ(sim.config().materials[0].s_sf, piecewise_linear(c.materials[0].s_sf_schedule, t)) << k;
  }
  // step 10 ends at t = 2e-5: half-way up the ramp; step 20 at 4e-5: past its end.
  EXPECT_EQ(sim.config().materials[0].s_sf, 2.0e-6);
}

TEST(TimeDependentRun, SwitchActsFromItsStepOn) {
  // Three runs from the same start: s_sf = 0 throughout; s_sf jumping from 0 to S between
  // t = 5 dt and 5.5 dt; s_sf ramping from 0 at 5 dt to S at 7 dt (S/2 at 6 dt). Steps 1-5
  // are identical in all three; step 6 (force pass at 6 dt) sees the same positions and
  // densities, and the pairwise force is linear in s_sf, so the extra acceleration of the
  // ramp run is half that of the jump run, particle by particle.
  CaseConfig c0 = droplet_case();
  c0.skin = 0.5;  // no neighbour rebuild (which refreshes the strengths anyway) near step 6
  const double dt = *c0.dt_fixed, S = 2.0e-6;
  CaseConfig jump = c0, ramp = c0;
  jump.materials[0].s_sf_schedule = {{5.0 * dt, 0.0}, {5.5 * dt, S}};
  ramp.materials[0].s_sf_schedule = {{5.0 * dt, 0.0}, {7.0 * dt, S}};
  Simulation zero(c0), a(jump), b(ramp);
  for (int k = 1; k <= 5; ++k) {
    zero.step(); a.step(); b.step();
    ASSERT_EQ(fluid_ay_sum(zero), fluid_ay_sum(a)) << k;
    ASSERT_EQ(fluid_ay_sum(zero), fluid_ay_sum(b)) << k;
  }
  const std::uint64_t rebuilds = a.rebuilds();
  zero.step(); a.step(); b.step();
  ASSERT_EQ(a.rebuilds(), rebuilds);  // the new strengths came from the schedule refresh
  EXPECT_EQ(a.config().materials[0].s_sf, S);
  EXPECT_NEAR(b.config().materials[0].s_sf, 0.5 * S, 1e-12 * S);
  const Particles &p0 = zero.particles(), &pa = a.particles(), &pb = b.particles();
  ASSERT_EQ(p0.n_local, pa.n_local);
  double max_extra = 0, max_misfit = 0;
  for (std::size_t i = 0; i < p0.n_local; ++i) {
    ASSERT_EQ(p0.id[i], pa.id[i]);
    ASSERT_EQ(p0.y[i], pa.y[i]);  // the drift used a(5 dt), the same in all three
    if (p0.kind[i] != Kind::fluid) continue;
    const double da[3] = {pa.ax[i] - p0.ax[i], pa.ay[i] - p0.ay[i], pa.az[i] - p0.az[i]};
    const double db[3] = {pb.ax[i] - p0.ax[i], pb.ay[i] - p0.ay[i], pb.az[i] - p0.az[i]};
    for (int c = 0; c < 3; ++c) {
      max_extra = std::max(max_extra, std::abs(da[c]));
      max_misfit = std::max(max_misfit, std::abs(db[c] - 0.5 * da[c]));
    }
  }
  EXPECT_GT(max_extra, 1.0);  // m/s^2: the solid's pairwise force is felt near the slab
  EXPECT_LT(max_misfit, 1e-3 * max_extra);
}

TEST(TimeDependentRun, ScheduledGravityIsWhatTheFluidFeels) {
  CaseConfig c = droplet_case();
  c.bodies[1].center = {4e-4, 5e-4, 4e-4};  // away from the slab
  c.bodies[1].radius = 1e-4;
  c.pairwise_force = false;
  c.mu = 0;
  for (int a = 0; a < 3; ++a) c.g_schedule[a] = {{0.0, 0.0}, {1.0e-4, a == 0 ? 1.0 : 0.0}};
  c.g = {0, 0, 0};
  Simulation sim(c);
  for (int k = 0; k < 10; ++k) sim.step();
  // g_x(t) = 1e4 t: the momentum of the fluid along x is M * integral of g_x (pressure
  // forces cancel pairwise), from the velocity-Verlet sum of g_x at the step ends.
  const Diagnostics d = sim.diagnostics();
  double expected = 0;
  for (int k = 0; k < 10; ++k) expected += 0.5 * (k + (k + 1)) * (*c.dt_fixed) * 1e4 * (*c.dt_fixed);
  EXPECT_NEAR(d.momentum[0] / d.total_mass, expected, 1e-6 * expected);
  EXPECT_DOUBLE_EQ(sim.config().g.x, 1e4 * sim.time());
}

TEST(TimeDependentRun, RestartWithARampIsBitIdentical) {
  CaseConfig c = droplet_case();
  c.dt_fixed.reset();  // adaptive dt: the schedule is evaluated at times the run chose
  c.materials[0].s_sf_schedule = {{0.0, 0.0}, {1.0e-4, 2.0e-6}};
  const int n1 = 23, n2 = 29;
  Simulation whole(c);
  for (int k = 0; k < n1 + n2; ++k) whole.step();
  Simulation first(c);
  for (int k = 0; k < n1; ++k) first.step();
  const auto next = test::restart_through_checkpoint(c, first, "pfsph_time_dependent_restart");
  Simulation& second = *next;
  EXPECT_EQ(second.config().materials[0].s_sf, first.config().materials[0].s_sf);
  EXPECT_GT(second.config().materials[0].s_sf, 0.0);
  for (int k = 0; k < n2; ++k) second.step();
  EXPECT_EQ(second.time(), whole.time());
  EXPECT_EQ(second.config().materials[0].s_sf, whole.config().materials[0].s_sf);
  test::expect_same_particles(whole.particles(), second.particles());
}

TEST(TimeDependentRun, ViscosityScheduleActsFromItsStepOn) {
  // As SwitchActsFromItsStepOn for mu: up to step 5 the runs are identical; the step-6 force
  // pass sees the same positions, densities and extrapolated velocities, and the Morris term
  // is linear in mu, so a ramp half-way to mu2 adds half the jump's acceleration.
  CaseConfig c0 = droplet_case();
  c0.skin = 0.5;
  c0.bodies[1].velocity = {0.05, -0.02, 0.01};  // (some shear for the viscous term)
  const double dt = *c0.dt_fixed, mu1 = c0.mu, mu2 = 20 * c0.mu;
  CaseConfig jump = c0, ramp = c0;
  jump.mu_schedule = {{5.0 * dt, mu1}, {5.5 * dt, mu2}};
  ramp.mu_schedule = {{5.0 * dt, mu1}, {7.0 * dt, mu2}};
  Simulation zero(c0), a(jump), b(ramp);
  for (int k = 1; k <= 5; ++k) {
    zero.step(); a.step(); b.step();
    ASSERT_EQ(fluid_ay_sum(zero), fluid_ay_sum(a)) << k;
    ASSERT_EQ(fluid_ay_sum(zero), fluid_ay_sum(b)) << k;
  }
  zero.step(); a.step(); b.step();
  EXPECT_EQ(a.config().mu, mu2);
  EXPECT_EQ(a.momentum_equation().mu, mu2);
  EXPECT_NEAR(b.momentum_equation().mu, 0.5 * (mu1 + mu2), 1e-12 * mu2);
  const Particles &p0 = zero.particles(), &pa = a.particles(), &pb = b.particles();
  double max_extra = 0, max_misfit = 0;
  for (std::size_t i = 0; i < p0.n_local; ++i) {
    ASSERT_EQ(p0.id[i], pa.id[i]);
    if (p0.kind[i] != Kind::fluid) continue;
    const double da[3] = {pa.ax[i] - p0.ax[i], pa.ay[i] - p0.ay[i], pa.az[i] - p0.az[i]};
    const double db[3] = {pb.ax[i] - p0.ax[i], pb.ay[i] - p0.ay[i], pb.az[i] - p0.az[i]};
    for (int k = 0; k < 3; ++k) {
      max_extra = std::max(max_extra, std::abs(da[k]));
      max_misfit = std::max(max_misfit, std::abs(db[k] - 0.5 * da[k]));
    }
  }
  EXPECT_GT(max_extra, 0.1);  // m/s^2
  EXPECT_LT(max_misfit, 1e-3 * max_extra);
}

TEST(TimeDependentRun, TimeStepAndSoundSpeedSchedules) {
  {  // A fixed dt that varies: each step takes the schedule's value at its start time.
    CaseConfig c = droplet_case();
    c.dt_schedule = {{0.0, 1.0e-6}, {1.0e-5, 2.0e-6}};
    c.dt_fixed = 1.0e-6;
    Simulation sim(c);
    for (int k = 0; k < 12; ++k) {
      const double t0 = sim.time();
      sim.step();
      EXPECT_NEAR(sim.time() - t0, piecewise_linear(c.dt_schedule, t0), 1e-18) << k;
    }
  }
  {  // c(t) doubled: the acoustic limit 0.25 (h/3)/c of the steps after it halves.
    CaseConfig c = droplet_case();
    c.dt_fixed.reset();
    c.c_schedule = {{2.0e-5, 4.5}, {3.0e-5, 9.0}};
    Simulation sim(c);
    const double acoustic1 = 0.25 * (c.h / 3) / 4.5;
    EXPECT_LE(sim.dt(), acoustic1 * (1 + 1e-12));
    while (sim.time() < 3.0e-5) sim.step();
    sim.step();
    EXPECT_EQ(sim.config().c, 9.0);
    EXPECT_LE(sim.dt(), 0.5 * acoustic1 * (1 + 1e-12));
    EXPECT_GT(sim.dt(), 0.25 * acoustic1);
  }
}

// A scheduled c changes every pressure: the solids away from the fluid too (their density
// never changes, so the density pass leaves them; they kept the first EOS's pressure in the
// snapshots, and a restart, which made them anew, wrote others).
TEST(TimeDependentRun, SoundSpeedScheduleReachesEverySolidsPressure) {
  CaseConfig c = droplet_case();
  c.c_schedule = {{0.0, 4.5}, {1.0e-5, 9.0}};
  Simulation s(c);
  for (int k = 0; k < 10; ++k) s.step();
  const TaitEOS eos = TaitEOS::make(c.rho0, 9.0, c.gamma, c.pressure_floor);
  const Particles& p = s.particles();
  std::size_t solids = 0;
  for (std::size_t i = 0; i < p.n_local; ++i)
    if (p.kind[i] == Kind::solid) {
      ++solids;
      ASSERT_DOUBLE_EQ(p.p[i], eos.pressure(p.rho[i])) << "solid id " << p.id[i];
    }
  EXPECT_GT(solids, 1000u);
}

TEST(TimeDependentRun, RestartWithEngineSchedulesIsBitIdentical) {
  CaseConfig c = droplet_case();
  c.dt_fixed.reset();
  c.c_schedule = {{0.0, 4.5}, {1.0e-4, 5.0}};
  c.mu_schedule = {{0.0, 5e-3}, {1.0e-4, 1.296e-3}};
  c.wall_omega_schedule = {{0.0, 0.5}, {1.0e-4, 1.0}};
  const int n1 = 17, n2 = 23;
  Simulation whole(c);
  for (int k = 0; k < n1 + n2; ++k) whole.step();
  Simulation first(c);
  for (int k = 0; k < n1; ++k) first.step();
  const auto next = test::restart_through_checkpoint(c, first, "pfsph_engine_schedules_restart");
  Simulation& second = *next;
  EXPECT_EQ(second.config().mu, first.config().mu);
  EXPECT_EQ(second.momentum_equation().mu, first.momentum_equation().mu);
  EXPECT_NE(second.config().mu, c.mu);  // (the restart took the value at its time, not t = 0)
  for (int k = 0; k < n2; ++k) second.step();
  EXPECT_EQ(second.time(), whole.time());
  EXPECT_EQ(second.dt(), whole.dt());
  test::expect_same_particles(whole.particles(), second.particles());
}

// [[matrix_source]] terms of the Richards stage (io/case_config.hpp MatrixSourceSpec,
// sim/richards_coupling.cpp): the exact integral of a piecewise-linear rate, the count of the
// free porous particles a box holds (held ones left out), the water given in a coupled run
// every step and sub-cycled (rate times the time the updates covered, the balance kept), and
// a Richards state of version 5 (before the sources) restoring with the sources at 0, and a
// sub-cycled coupled run whose extraction meets its floor restarting bit-identically.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "sim/simulation.hpp"
#include "sim_test_util.hpp"

using namespace pfsph;

namespace {
const int kThreads = (omp_set_num_threads(1), 1);

SolidMaterial sand() {
  SolidMaterial m;
  m.name = "sand";
  m.porous = true;
  m.theta_s = 0.35;
  m.theta_r = 0.05;
  m.K_s[0] = m.K_s[1] = m.K_s[2] = 1e-4;
  m.S_s = 1e-6;
  m.vg_alpha = 3.0;
  m.vg_n = 2.0;
  return m;
}

// 4 x 4 x 12 porous particles (dx = 5 mm, periodic in x and y): 8 free layers over 4 held
// ones; the source takes the top two layers, 32 particles.
CaseConfig rain_case(double rate) {
  CaseConfig c;
  c.file = "<test>";
  c.dx = 5e-3;
  c.h = 3.42 * c.dx;
  c.rho0 = 1000;
  c.c = 1;
  c.navier_stokes = false;
  c.g = {0, 0, -9.81};
  c.materials.push_back(sand());
  c.lo = {0, 0, -0.02};
  c.hi = {0.02, 0.02, 0.04};
  c.periodic[0] = c.periodic[1] = true;
  c.t_end = 1e9;
  BodySpec col;
  col.name = "column"; col.kind = "solid"; col.shape = "box"; col.material = "sand";
  col.lo = {0, 0, 0}; col.hi = {0.02, 0.02, 0.04};
  col.water.psi = -0.6;
  BodySpec bottom = col;
  bottom.name = "bottom";
  bottom.lo = {0, 0, -0.02}; bottom.hi = {0.02, 0.02, 0};
  bottom.water.fixed_head = true;
  bottom.water.held_group = 0;
  c.bodies = {col, bottom};
  MatrixSourceSpec s;
  s.name = "rain";
  s.lo = {0, 0, 0.03};
  s.hi = {0.02, 0.02, 0.04};
  s.rate = rate;
  c.matrix_sources.push_back(s);
  return c;
}
}  // namespace

TEST(MatrixSource, VolumeIsTheExactIntegralOfTheRate) {
  MatrixSourceSpec s;
  s.rate = 2.5e-9;
  EXPECT_EQ(s.volume(3.0, 7.0), 2.5e-9 * 4.0);
  EXPECT_EQ(s.volume(7.0, 3.0), 0.0);
  s.rate_schedule = {{10.0, 0.0}, {20.0, 4.0}, {30.0, -2.0}};
  s.rate = 0.0;
  // the area under the polyline: before 10 s constant 0, a triangle to 20 s, then the line
  // to -2 at 30 s (crossing 0 at 26.67 s), constant -2 after
  EXPECT_NEAR(s.volume(0.0, 20.0), 20.0, 1e-12);
  EXPECT_NEAR(s.volume(15.0, 25.0), 0.5 * (2 + 4) * 5 + 0.5 * (4 + 1) * 5, 1e-12);
  EXPECT_NEAR(s.volume(20.0, 40.0), 0.5 * (4 - 2) * 10 - 2.0 * 10, 1e-12);
  // pieces add up to the whole, wherever they are cut
  double sum = 0;
  for (double t = 0; t < 40.0; t += 0.7) sum += s.volume(t, std::min(t + 0.7, 40.0));
  EXPECT_NEAR(sum, s.volume(0.0, 40.0), 1e-12);
}

TEST(MatrixSource, CountsTheFreePorousParticlesInItsBoxOnly) {
  CaseConfig c = rain_case(1e-9);
  c.matrix_sources[0].lo = {0, 0, -0.02};  // the held bottom too: its particles take none
  Simulation sim(c);
  EXPECT_EQ(sim.matrix_source_particles().at(0), 4.0 * 4.0 * 8.0);
  Simulation top(rain_case(1e-9));
  EXPECT_EQ(top.matrix_source_particles().at(0), 32.0);
}

TEST(MatrixSource, GivesRateTimesTimeWithTheBalanceKept) {
  const double rate = 2e-10;
  Simulation sim(rain_case(rate));
  for (int k = 0; k < 200; ++k) {
    sim.step();
    const WaterBalance b = sim.water_balance();
    ASSERT_LT(std::abs(b.drift()), 1e-12) << k;
    ASSERT_NEAR(b.source_in, rate * sim.time(), 1e-13 * rate * sim.time()) << k;
  }
}

TEST(MatrixSource, CoupledAndSubCycledRunsGiveTheTimeTheUpdatesCovered) {
  // The Navier-Stokes part on (no fluid: the steps are the acoustic limit's), the stage every
  // step and every third step: the water given is rate times the time the updates covered,
  // the pending steps not yet.
  for (const std::uint64_t every : {std::uint64_t(1), std::uint64_t(3)}) {
    CaseConfig c = rain_case(3e-9);
    c.navier_stokes = true;
    c.c = 1.0;
    c.richards_every = every;
    Simulation sim(c);
    for (int k = 0; k < 50; ++k) sim.step();
    const WaterBalance b = sim.water_balance();
    const double covered = sim.time() - sim.richards_pending();
    EXPECT_LT(std::abs(b.drift()), 1e-12) << every;
    EXPECT_NEAR(b.source_in, 3e-9 * covered, 1e-12 * 3e-9 * covered) << every;
    if (every == 3) {
      EXPECT_GT(sim.richards_pending(), 0.0);  // (50 = 3 x 16 + 2)
    }
  }
}

// (the layout alone: a version-5 checkpoint comes from a case without sources, since a
// restart cannot add one; here the same case reads it, so its balance does not close)
TEST(MatrixSource, AVersion5StateRestoresWithTheSourcesAtZero) {
  const CaseConfig c = rain_case(2e-10);
  Simulation sim(c);
  for (int k = 0; k < 20; ++k) sim.step();
  const std::string v6 = sim.richards_state();
  std::uint32_t version = 0;
  std::memcpy(&version, v6.data(), sizeof version);
  ASSERT_EQ(version, 6u);
  // version 5 ends before the sources' part: their number (4 bytes), 3 sums and, for the one
  // rank, its given and limited water (8 bytes each, one source)
  std::string v5 = v6.substr(0, v6.size() - (4 + 3 * 8 + 2 * 8));
  version = 5;
  std::memcpy(v5.data(), &version, sizeof version);
  auto whole = test::restart_through_checkpoint(c, sim, "pfsph_matrix_source_v6_test");
  Simulation old(c, sim.particles(), sim.time(), sim.dt(), sim.step_count(), sim.engine_state());
  old.restore_richards_state(v5);
  const WaterBalance a = whole->water_balance(), b = old.water_balance();
  EXPECT_EQ(a.source_in, sim.water_balance().source_in);  // (v6: kept)
  EXPECT_GT(a.source_in, 0.0);
  EXPECT_EQ(b.source_in, 0.0);  // (v5: from the restart on)
  EXPECT_EQ(b.source_requested_by_source.at(0), 0.0);
  EXPECT_EQ(b.boundary_in, a.boundary_in);
  EXPECT_EQ(b.initial, a.initial);
  old.step();
  EXPECT_GT(old.water_balance().source_in, 0.0);
}

TEST(MatrixSource, ASubCycledCoupledRunRestartsBitIdentically) {
  // every third step, checkpointed mid-cycle (step 25 = 3 x 8 + 1): the source's water, the
  // heads and the balance of 60 steps in one go, to the bit
  CaseConfig c = rain_case(-1e-6);  // (an extraction the floor limits within the 0.085 s)
  c.navier_stokes = true;
  c.c = 1.0;
  c.richards_every = 3;
  c.matrix_sources[0].psi_min = -0.65;
  Simulation whole(c);
  for (int k = 0; k < 60; ++k) whole.step();
  Simulation first(c);
  for (int k = 0; k < 25; ++k) first.step();
  auto second = test::restart_through_checkpoint(c, first, "pfsph_matrix_source_restart_test");
  for (int k = 0; k < 35; ++k) second->step();
  ASSERT_EQ(whole.particles().n_local, second->particles().n_local);
  for (std::size_t i = 0; i < whole.particles().n_local; ++i) {
    ASSERT_EQ(whole.particles().theta[i], second->particles().theta[i]) << i;
    ASSERT_EQ(whole.particles().psi[i], second->particles().psi[i]) << i;
  }
  const WaterBalance a = whole.water_balance(), b = second->water_balance();
  EXPECT_EQ(a.source_in, b.source_in);
  EXPECT_EQ(a.source_requested_by_source, b.source_requested_by_source);
  EXPECT_EQ(whole.matrix_source_limited(), second->matrix_source_limited());
  EXPECT_GT(whole.matrix_source_limited().at(0), 0.0);
  EXPECT_GT(a.source_in, a.source_requested_by_source.at(0));  // (less taken than asked: < 0 both)
  EXPECT_LT(std::abs(a.drift()), 1e-12);
}

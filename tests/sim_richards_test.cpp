// The Richards stage in the step (spec §4, sim/richards_coupling.*): water balance to
// round-off, thread-count independence, hydrostatic equilibrium kept, the derived time-step
// bound (monotone at 1, unstable beyond the von Neumann limit 2), fluid–porous exchange,
// bit-identical restart through the checkpoint file.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "geometry/bodies.hpp"
#include "io/checkpoint.hpp"
#include "physics/richards.hpp"
#include "sim/simulation.hpp"
#include "sim_test_util.hpp"

using namespace pfsph;

namespace {
// One thread unless a test asks for more: these systems are small, and on a shared machine
// waiting OpenMP threads cost more than they save.
const int kThreads = (omp_set_num_threads(1), 1);

SolidMaterial column_material() {
  SolidMaterial m;
  m.name = "sand";
  m.porous = true;
  m.theta_s = 0.25;
  m.theta_r = 0.0;
  m.K_s[0] = m.K_s[1] = m.K_s[2] = 1e-4;
  m.S_s = 7.5e-5;
  m.vg_alpha = 1.0;
  m.vg_n = 2.0;
  return m;
}

// A small Richards-only column: 6 x 6 x 16 free particles over 4 held layers (dx = 5 cm).
CaseConfig column_case(bool held = true, bool periodic = false) {
  CaseConfig c;
  c.file = "<test>";
  c.dx = 0.05;
  c.h = 3.42 * c.dx;
  c.rho0 = 1000;
  c.c = 1;
  c.navier_stokes = false;
  c.g = {0, 0, -9.81};
  c.materials.push_back(column_material());
  c.lo = {0, 0, -0.2};
  c.hi = {0.3, 0.3, 0.8};
  c.periodic[0] = c.periodic[1] = periodic;
  c.t_end = 1e9;
  BodySpec col;
  col.name = "column"; col.kind = "solid"; col.shape = "box"; col.material = "sand";
  col.lo = {0, 0, 0}; col.hi = {0.3, 0.3, 0.8};
  col.water.psi = -2.0;
  BodySpec bottom = col;
  bottom.name = "bottom";
  bottom.lo = {0, 0, -0.2}; bottom.hi = {0.3, 0.3, 0};
  bottom.water.psi = -0.5;
  bottom.water.fixed_head = held;
  c.bodies = {col, bottom};
  return c;
}

// A fluid block resting on a dry porous slab (5e-4 m spacing), periodic in x and z, NS on.
CaseConfig slab_with_water_case() {
  CaseConfig c;
  c.file = "<test>";
  c.dx = 5e-4;
  c.h = 3.42 * c.dx;
  c.rho0 = 1000;
  c.c = 2.0;
  c.gamma = 7;
  c.g = {0, -9.81, 0};
  SolidMaterial m = column_material();
  m.K_s[0] = m.K_s[1] = m.K_s[2] = 1e-3;
  m.S_s = 3e-6;
  c.materials.push_back(m);
  c.periodic[0] = c.periodic[2] = true;
  c.lo = {0, -2.5e-3, 0};
  c.hi = {4e-3, 4e-3, 4e-3};
  c.t_end = 1;
  BodySpec slab;
  slab.name = "slab"; slab.kind = "solid"; slab.shape = "box"; slab.material = "sand";
  slab.lo = {0, -2.5e-3, 0}; slab.hi = {4e-3, 0, 4e-3};
  slab.water.psi = -3.0;
  BodySpec water;
  water.name = "water"; water.kind = "fluid"; water.shape = "box";
  water.lo = {0, 0, 0}; water.hi = {4e-3, 2e-3, 4e-3};
  c.bodies = {slab, water};
  return c;
}

double drift_after(Simulation& s, int steps) {
  double worst = 0;
  for (int k = 0; k < steps; ++k) {
    s.step();
    worst = std::max(worst, std::abs(s.water_balance().drift()));
  }
  return worst;
}

// 60 steps in one go against 25, a checkpoint and 35 more: the same particles, water and
// positions to the bit.
void expect_restart_bit_identical(const CaseConfig& c, const char* dir) {
  Simulation whole(c);
  for (int k = 0; k < 60; ++k) whole.step();
  Simulation first(c);
  for (int k = 0; k < 25; ++k) first.step();
  const auto next = test::restart_through_checkpoint(c, first, dir);
  Simulation& second = *next;
  // (the largest Theta_f so far, which the end-of-run exfiltration warning reads)
  EXPECT_EQ(first.max_fluid_theta(), second.max_fluid_theta());
  for (int k = 0; k < 35; ++k) second.step();
  ASSERT_EQ(whole.particles().n_local, second.particles().n_local);
  for (std::size_t i = 0; i < whole.particles().n_local; ++i) {
    ASSERT_EQ(whole.particles().theta[i], second.particles().theta[i]) << i;
    ASSERT_EQ(whole.particles().psi[i], second.particles().psi[i]) << i;
    ASSERT_EQ(whole.particles().head_fixed[i], second.particles().head_fixed[i]) << i;
    ASSERT_EQ(whole.particles().x[i], second.particles().x[i]) << i;
  }
  EXPECT_EQ(whole.time(), second.time());
  EXPECT_EQ(whole.water_balance().boundary_in, second.water_balance().boundary_in);
  EXPECT_EQ(whole.water_balance().drift(), second.water_balance().drift());
  EXPECT_EQ(whole.max_fluid_theta(), second.max_fluid_theta());
}
}  // namespace

TEST(Richards, WaterBalanceHoldsToRoundOff) {
  for (bool held : {true, false}) {
    Simulation s(column_case(held));
    const double drift = drift_after(s, 300);
    EXPECT_LT(drift, 1e-12) << "held=" << held;
    const WaterBalance b = s.water_balance();
    if (held) EXPECT_GT(b.boundary_in, 1e-4);  // the held bottom feeds the dry column
    else EXPECT_EQ(b.boundary_in, 0.0);
    // Water moved: the first free layer got wetter.
    double psi_low = -1e9;
    for (std::size_t i = 0; i < s.particles().n_local; ++i)
      if (std::abs(s.particles().z[i] - 0.025) < 1e-9) psi_low = std::max(psi_low, s.particles().psi[i]);
    EXPECT_GT(psi_low, -1.9) << "held=" << held;
  }
}

TEST(Richards, SameResultOnOneAndTwoThreads) {
  const int saved = kThreads;
  omp_set_num_threads(1);
  Simulation a(column_case(true, true));
  for (int k = 0; k < 50; ++k) a.step();
  omp_set_num_threads(2);
  Simulation b(column_case(true, true));
  for (int k = 0; k < 50; ++k) b.step();
  omp_set_num_threads(saved);
  ASSERT_EQ(a.particles().n_local, b.particles().n_local);
  for (std::size_t i = 0; i < a.particles().n_local; ++i) {
    ASSERT_EQ(a.particles().theta[i], b.particles().theta[i]) << i;
    ASSERT_EQ(a.particles().psi[i], b.particles().psi[i]) << i;
  }
  EXPECT_EQ(a.time(), b.time());
}

TEST(Richards, HydrostaticColumnStaysAtRest) {
  // psi = -0.5 - z: H = psi + z = -0.5 everywhere, held at the bottom: nothing moves.
  CaseConfig c = column_case();
  for (auto& b : c.bodies) {
    b.water.psi = -0.5;
    b.water.psi_gradient = {0, 0, -1};
  }
  Simulation s(c);
  for (int k = 0; k < 100; ++k) s.step();
  double worst = 0;
  for (std::size_t i = 0; i < s.particles().n_local; ++i) {
    const double expect = -0.5 - s.particles().z[i];
    worst = std::max(worst, std::abs(s.particles().psi[i] - expect));
  }
  EXPECT_LT(worst, 1e-9);
}

namespace {
// Largest overshoot beyond [psi_min, psi_max] of the initial and held heads after `steps`.
double overshoot(double safety, int steps, std::optional<double> dt_fixed = std::nullopt) {
  CaseConfig c = column_case(true);
  c.g = {0, 0, 0};  // pure diffusion: heads must stay within the initial and held ones
  c.richards_dt_safety = safety;
  c.dt_fixed = dt_fixed;
  Simulation s(c);
  double worst = 0;
  for (int k = 0; k < steps; ++k) {
    s.step();
    for (std::size_t i = 0; i < s.particles().n_local; ++i) {
      const double p = s.particles().psi[i];
      if (!std::isfinite(p)) return 1e300;
      worst = std::max({worst, p - (-0.5), -2.0 - p});
    }
  }
  return worst;
}
}  // namespace

TEST(Richards, TimeStepBoundKeepsTheUpdateMonotone) {
  // Without gravity the heads obey a maximum principle: at the bound (safety 1) every update
  // is a convex combination of old heads; at 3x it (beyond the 2x stability limit) the
  // checkerboard mode grows.
  const double ok = overshoot(1.0, 400);
  EXPECT_LT(ok, 1e-6);
  const double bad = overshoot(3.0, 400);  // beyond the von Neumann limit (2x the bound)
  EXPECT_GT(bad, 0.2);
  std::printf("overshoot beyond [-2, -0.5] m after 400 steps: %.3g m at safety 1, %.3g m at 3\n", ok, bad);
}

// A fixed time.dt far beyond the bound: each step's update is split into pieces within it
// (Simulation::apply_richards), so the heads keep the maximum principle (undivided, they
// grew to 1e11 m in 20 steps).
TEST(Richards, AFixedStepBeyondTheBoundIsSplit) {
  Simulation probe(column_case(true));
  const double bound = probe.dt();
  const double ok = overshoot(0.5, 20, 50 * bound);
  EXPECT_LT(ok, 1e-6);
  std::printf("fixed dt = 50 x the bound (%.3g s): overshoot %.3g m after 20 steps\n", bound, ok);
}

TEST(Richards, FluidImbibesIntoDryMatrixWithTheBalanceKept) {
  const CaseConfig c = slab_with_water_case();
  Simulation s(c);
  const WaterBalance b0 = s.water_balance();
  const double drift = drift_after(s, 200);
  const WaterBalance b1 = s.water_balance();
  EXPECT_LT(drift, 1e-12);
  std::printf("fluid-porous: water drift %.3g over 200 steps; %.4g m^3 moved into the matrix\n",
              drift, b1.matrix - b0.matrix);
  EXPECT_LT(b1.fluid, b0.fluid);    // free water left the fluid particles...
  EXPECT_GT(b1.matrix, b0.matrix);  // ...into the matrix
  const double v0 = c.dx * c.dx * c.dx;
  const std::size_t n_fluid = s.particles().count(Kind::fluid);
  EXPECT_LT(n_fluid, std::size_t(8 * 4 * 8));  // desaturated particles were removed (Fig. 6.1)
  EXPECT_GE(b1.remainder, 0.0);                // the carried pool: under one particle's worth
  EXPECT_LT(b1.remainder, v0);
  for (std::size_t i = 0; i < s.particles().n_local; ++i)
    if (s.particles().kind[i] == Kind::fluid) {
      EXPECT_EQ(s.particles().psi[i], 0.0);
      EXPECT_GE(s.particles().theta[i], 0.99 - 1e-12);  // refilled or gone
    }
  std::printf("fluid-porous: %zu of 256 fluid particles left, remainder %.3g V0\n", n_fluid, b1.remainder / v0);
}

TEST(Richards, StaticPairListAgreesWithTheSearch) {
  // Porous–porous pairs from the static list against every pair through the search, with
  // periodic images (ghost partners by their source) and fluid–porous pairs alongside: the
  // same storage to round-off after 100 steps, and the balance kept by both. Variant 2 is
  // periodic along gravity (z) too: an image partner lies 1 m above or below its source, so
  // the list keeps each entry's elevation shift (H = psi + e of the image), which horizontal
  // periodic axes do not need.
  for (int variant : {0, 1, 2}) {
    const bool periodic = variant > 0;
    CaseConfig c = column_case(true, periodic);
    c.periodic[2] = variant == 2;
    c.navier_stokes = false;
    Simulation a(c), b(c);
    b.allow_static_richards_pairs(false);
    const double da = drift_after(a, 100), db = drift_after(b, 100);
    EXPECT_TRUE(a.static_richards_pairs_in_use());
    EXPECT_FALSE(b.static_richards_pairs_in_use());
    EXPECT_LT(da, 1e-12);
    EXPECT_LT(db, 1e-12);
    double worst = 0, moved = 0, top = 0;
    for (std::size_t i = 0; i < a.particles().n_local; ++i) {
      ASSERT_EQ(a.particles().id[i], b.particles().id[i]);
      worst = std::max(worst, std::abs(a.particles().theta[i] - b.particles().theta[i]));
      moved = std::max(moved, std::abs(a.particles().psi[i] + 2.0));
      if (a.particles().z[i] > 0.7) top = std::max(top, std::abs(a.particles().psi[i] + 2.0));
    }
    EXPECT_GT(moved, 1e-3) << "variant " << variant;  // the column took up water
    // (periodic along z: the top too, through the boundary from the held bottom)
    if (variant == 2) {
      EXPECT_GT(top, 1e-3);
    }
    EXPECT_LT(worst, 1e-10) << "variant " << variant;
    // The memory estimate counts the list: 8 bytes a pair at least (partner and dW/dr / r).
    EXPECT_GT(double(a.memory_bytes()) - double(b.memory_bytes()), 8.0 * double(a.static_richards_pair_count()))
        << "variant " << variant;
  }
}

TEST(Richards, StaticPairListWithFluidAgreesWithTheSearch) {
  const CaseConfig c = slab_with_water_case();
  Simulation a(c), b(c);
  b.allow_static_richards_pairs(false);
  // Few steps: the fluid's motion amplifies round-off differences.
  for (int k = 0; k < 20; ++k) { a.step(); b.step(); }
  EXPECT_TRUE(a.static_richards_pairs_in_use());
  double worst = 0, moved = 0;
  const WaterBalance wa = a.water_balance(), wb = b.water_balance();
  EXPECT_LT(std::abs(wa.drift()), 1e-12);
  ASSERT_EQ(a.particles().n_local, b.particles().n_local);
  for (std::size_t i = 0; i < a.particles().n_local; ++i) {
    if (a.particles().kind[i] != Kind::solid) continue;
    worst = std::max(worst, std::abs(a.particles().theta[i] - b.particles().theta[i]));
    moved = std::max(moved, std::abs(a.particles().psi[i] + 3.0));
  }
  EXPECT_GT(moved, 1e-3);
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(wa.matrix, wb.matrix, 1e-9 * std::abs(wa.matrix - WaterBalance{}.matrix) + 1e-18);
}

TEST(Richards, PairConductivityMeansKeepTheBalanceAndOrderTheUptake) {
  // The column takes up water from its held bottom (-0.5 m) into dry sand (-2 m) for 40 s at
  // a fixed step. The wetting front's pairs join a wet and a dry side, so the uptake orders
  // as the means do: upstream (the wet side) > arithmetic > geometric > harmonic (the dry
  // side). Every mean keeps the balance, and the static pair list agrees with the search.
  std::vector<std::pair<std::string, double>> uptake;
  for (PairConductivity mean : {PairConductivity::upstream, PairConductivity::arithmetic,
                                PairConductivity::geometric, PairConductivity::harmonic}) {
    CaseConfig c = column_case(true, true);
    c.richards_pair_conductivity = mean;
    c.dt_fixed = 0.2;  // s; below every mean's bound (arithmetic/upstream ~0.4 s here)
    Simulation a(c), b(c);
    b.allow_static_richards_pairs(false);
    const double m0 = a.water_balance().matrix;
    EXPECT_LT(drift_after(a, 200), 1e-12) << pair_conductivity_name(mean);
    EXPECT_LT(drift_after(b, 200), 1e-12) << pair_conductivity_name(mean);
    double worst = 0;
    for (std::size_t i = 0; i < a.particles().n_local; ++i)
      worst = std::max(worst, std::abs(a.particles().theta[i] - b.particles().theta[i]));
    EXPECT_LT(worst, 1e-10) << pair_conductivity_name(mean);
    uptake.emplace_back(pair_conductivity_name(mean), a.water_balance().matrix - m0);
  }
  for (std::size_t k = 0; k < uptake.size(); ++k)
    std::printf("pair conductivity %-10s: %.4g m^3 taken up in 40 s\n", uptake[k].first.c_str(),
                uptake[k].second);
  for (std::size_t k = 1; k < uptake.size(); ++k)
    EXPECT_GT(uptake[k - 1].second, uptake[k].second) << uptake[k - 1].first << " vs " << uptake[k].first;
  EXPECT_GT(uptake.back().second, 0.0);
}

TEST(Richards, SubCycledStageKeepsTheBalanceAndRestartsBitIdentically) {
  // physics.richards_every = 3 on water resting on dry matrix: the stage runs every third
  // step over the three steps' time. The balance holds to round-off at every step (between
  // updates nothing moves), the uptake matches the every-step run to a few per cent (the
  // explicit update over a longer interval), and a checkpoint taken mid-cycle (step 25 =
  // 3 x 8 + 1) restarts bit-identically: the pending time is part of the checkpoint.
  CaseConfig c = slab_with_water_case();
  CaseConfig c3 = c;
  c3.richards_every = 3;
  Simulation every(c), sub(c3);
  const double m0 = every.water_balance().matrix;
  for (int k = 0; k < 60; ++k) every.step();
  while (sub.time() < every.time()) {  // the same simulated time (its steps may be shorter)
    sub.step();
    ASSERT_LT(std::abs(sub.water_balance().drift()), 1e-12) << sub.step_count();
  }
  const double up1 = every.water_balance().matrix - m0, up3 = sub.water_balance().matrix - m0;
  std::printf("uptake in %.4g s: %.5g m^3 every step (60 steps), %.5g m^3 every third step (%llu steps)\n",
              every.time(), up1, up3, (unsigned long long)sub.step_count());
  EXPECT_GT(up1, 0.0);
  EXPECT_NEAR(up3 / up1, 1.0, 0.05);

  expect_restart_bit_identical(c3, "pfsph_richards_subcycle_restart_test");
}

TEST(Richards, AutoSubCycleStaysWithinTheBoundAndRestartsBitIdentically) {
  // physics.richards_every = "auto" on water resting on dry matrix: the stage runs when one
  // more step would take the time since its last update past its bound (or after
  // kRichardsAutoMaxSteps steps). That time never exceeds the bound of the last update, the
  // stage runs less often than every step but at least every kRichardsAutoMaxSteps steps, the
  // balance holds, the uptake matches the every-step run, and a restart is bit-identical.
  CaseConfig c = slab_with_water_case();
  // A matrix 30 x less conductive than the other tests': its bound is several Navier-Stokes
  // steps long, so the stage can skip steps (with 1e-3 m/s the bound sets the step itself).
  for (int a = 0; a < 3; ++a) c.materials[0].K_s[a] = 3e-5;
  CaseConfig ca = c;
  ca.richards_every = CaseConfig::kRichardsEveryAuto;
  Simulation every(c), aut(ca);
  const double m0 = every.water_balance().matrix;
  for (int k = 0; k < 60; ++k) every.step();
  int updates = 0, since = 0, longest = 0;
  double bound = aut.richards_dt_bound();
  while (aut.time() < every.time()) {
    aut.step();
    ++since;
    ASSERT_LE(aut.richards_pending(), bound * (1 + 1e-12)) << aut.step_count();
    if (aut.richards_pending() == 0) {  // the stage ran this step
      ++updates;
      longest = std::max(longest, since);
      since = 0;
      bound = aut.richards_dt_bound();
    }
    ASSERT_LT(std::abs(aut.water_balance().drift()), 1e-12) << aut.step_count();
  }
  const std::uint64_t steps = aut.step_count();
  std::printf("auto: %d updates in %llu steps (longest cycle %d steps), bound/dt %.3g\n", updates,
              (unsigned long long)steps, longest, aut.richards_dt_bound() / aut.dt());
  EXPECT_GT(updates, 0);
  EXPECT_LT(std::uint64_t(updates), steps);  // it skipped steps...
  EXPECT_GE(longest, 2);
  EXPECT_LE(longest, Simulation::kRichardsAutoMaxSteps);  // ...but never more than the cap
  const double up1 = every.water_balance().matrix - m0, upa = aut.water_balance().matrix - m0;
  EXPECT_GT(up1, 0.0);
  std::printf("uptake: %.5g m^3 every step, %.5g m^3 auto\n", up1, upa);
  EXPECT_NEAR(upa / up1, 1.0, 0.05);

  expect_restart_bit_identical(ca, "pfsph_richards_autocycle_restart_test");
}

TEST(Richards, RestartThroughTheCheckpointIsBitIdentical) {
  expect_restart_bit_identical(column_case(true, true), "pfsph_richards_restart_test");
}

TEST(Richards, ConductivityScheduleActsFromItsTime) {
  // The column's K_s held at 1e-4 m/s, then raised tenfold between t1 and t1 + 1 s: the same
  // steps as a constant K_s up to the last before t1 (to the bit), a faster uptake from the
  // held bottom after.
  const double t1 = 40.0;
  CaseConfig base = column_case(true, true);
  CaseConfig ramp = base;
  ramp.materials[0].K_s_schedule = {{t1, 1e-4}, {t1 + 1.0, 1e-3}};
  Simulation a(base), b(ramp);
  // (up to the step before t1: Richards-only steps land on a schedule's points, so b's step
  // into t1 ends there and a's need not)
  while (a.time() + 2.0 * a.dt() < t1) {
    a.step();
    b.step();
    ASSERT_EQ(a.time(), b.time());
    ASSERT_EQ(a.water_balance().boundary_in, b.water_balance().boundary_in);
  }
  const double in_a = a.water_balance().boundary_in, in_b = b.water_balance().boundary_in;
  const double t_end = t1 + 20.0;
  while (a.time() < t_end) a.step();
  while (b.time() < t_end) b.step();
  EXPECT_EQ(b.config().materials[0].K_s[0], 1e-3);
  EXPECT_EQ(b.config().materials[0].K_s[2], 1e-3);
  const double rate_a = (a.water_balance().boundary_in - in_a) / (a.time() - t1);
  const double rate_b = (b.water_balance().boundary_in - in_b) / (b.time() - t1);
  EXPECT_GT(rate_a, 0.0);
  EXPECT_GT(rate_b, 2.0 * rate_a);  // (a tenfold K: about 3x once the front has moved on)
  // The balance holds through the change.
  const WaterBalance w = b.water_balance();
  EXPECT_LT(std::abs(w.drift()), 1e-12);
}

namespace {
// The hydrostatic column (H = psi + z = -0.5 everywhere) whose held bottom follows
// `schedule` (psi at z = 0, the same gradient).
CaseConfig water_table_case(TimeSeries schedule) {
  CaseConfig c = column_case(true, true);
  for (auto& b : c.bodies) {
    b.water.psi = -0.5;
    b.water.psi_gradient = {0, 0, -1};
  }
  c.bodies[1].water.psi_schedule = std::move(schedule);
  c.bodies[1].water.held_group = 0;
  return c;
}
}  // namespace

TEST(Richards, HeldHeadScheduleRaisesTheWaterTableToItsNewEquilibrium) {
  // The held bottom's head rises by 0.2 m between t1 and t1 + 50 s: the same steps as a
  // constant head up to t1 (to the bit); then the column takes up water until it is
  // hydrostatic again at H = -0.3 m, and the water that entered is what the storage of the
  // new profile says, with the balance exact throughout.
  const double t1 = 50.0;
  Simulation a(water_table_case({})), b(water_table_case({{t1, -0.5}, {t1 + 50.0, -0.3}}));
  // (up to the step before t1: Richards-only steps land on a schedule's points, so b's step
  // into t1 ends there and a's need not)
  while (a.time() + 2.0 * a.dt() < t1) {
    a.step();
    b.step();
    ASSERT_EQ(a.time(), b.time());
    ASSERT_EQ(a.water_balance().boundary_in, b.water_balance().boundary_in);
    ASSERT_EQ(a.water_balance().matrix, b.water_balance().matrix);
  }
  double worst_drift = 0;
  while (b.time() < 40000.0) {  // (about 4 diffusion times L^2 C/K of the drier top)
    b.step();
    worst_drift = std::max(worst_drift, std::abs(b.water_balance().drift()));
  }
  EXPECT_LT(worst_drift, 1e-12);
  const Particles& p = b.particles();
  const SolidMaterial& m = b.config().materials[0];
  const RichardsMaterial mat = RichardsMaterial::make(
      VanGenuchten::make(m.theta_s, m.theta_r, m.vg_alpha, m.vg_n), 1000 * 9.81 * m.S_s, m.K_s);
  double worst_free = 0, worst_held = 0, expected_gain = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const double now = -0.3 - p.z[i];
    expected_gain += mat.storage(now) - mat.storage(-0.5 - p.z[i]);
    if (p.head_fixed[i]) {
      EXPECT_EQ(p.head_fixed[i], 2) << i;
      worst_held = std::max(worst_held, std::abs(p.psi[i] - now));
    } else {
      worst_free = std::max(worst_free, std::abs(p.psi[i] - now));
    }
  }
  expected_gain *= std::pow(b.config().dx, 3);  // (V0 = m0/rho0 = dx^3)
  EXPECT_LT(worst_held, 1e-12);
  EXPECT_LT(worst_free, 5e-3);  // (a 0.2 m rise: equilibrated to within 2.5 %)
  const double gain = b.water_balance().boundary_in;
  std::printf("water taken in %.6g m^3, new equilibrium's storage %.6g m^3, worst head %.3g m\n",
              gain, expected_gain, worst_free);
  EXPECT_NEAR(gain / expected_gain, 1.0, 0.01);
}

// A held-head pulse shorter than a Richards-only step (1 s against steps of about 40 s)
// still reaches the column: the steps land on the schedule's points (it was stepped over,
// the run bit-identical to one without it).
TEST(Richards, AHeadPulseShorterThanAStepIsNotSteppedOver) {
  const double t1 = 50.0;
  Simulation a(water_table_case({})),
      b(water_table_case({{t1, -0.5}, {t1 + 1e-3, 0.5}, {t1 + 1.0, 0.5}, {t1 + 1.0 + 1e-3, -0.5}}));
  ASSERT_GT(a.dt(), 5.0);  // (the steps are far longer than the pulse)
  while (a.time() < t1 + 200) a.step();
  while (b.time() < t1 + 200) b.step();
  EXPECT_GT(b.water_balance().boundary_in, a.water_balance().boundary_in + 1e-6);
  std::printf("head pulse of 1 s: %.4g m^3 in against %.4g without it\n", b.water_balance().boundary_in,
              a.water_balance().boundary_in);
}

TEST(Richards, HeldHeadScheduleRestartsBitIdentically) {
  // A falling water table across the checkpoint of the 25th of 60 steps.
  const CaseConfig c = water_table_case({{0.0, -0.5}, {3000.0, -1.0}});
  Simulation probe(c);
  for (int k = 0; k < 60; ++k) probe.step();
  ASSERT_LT(probe.time(), 3000.0);  // (the head still falls when the run ends)
  ASSERT_LT(probe.water_balance().boundary_in, 0.0);  // (the column drains)
  expect_restart_bit_identical(c, "pfsph_richards_head_schedule_restart_test");
}

TEST(Richards, HeldHeadScheduleInACoupledRunKeepsTheBalance) {
  // Water on a slab whose lower half is held at a head falling from -3 m to -6 m within the
  // run (Navier-Stokes on, the Richards stage every 4th step): the held heads follow psi(t)
  // at each step's t + dt, and the water balance stays exact through the change.
  CaseConfig c = slab_with_water_case();
  c.richards_every = 4;
  BodySpec lower = c.bodies[0];
  lower.name = "held-lower";
  lower.lo.y = -2.5e-3;
  lower.hi.y = -1.5e-3;
  lower.water.fixed_head = true;
  lower.water.psi_schedule = {{0.0, -3.0}, {3e-4, -6.0}};
  lower.water.held_group = 0;
  c.bodies[0].lo.y = -1.5e-3;
  c.bodies.insert(c.bodies.begin() + 1, lower);
  Simulation s(c);
  const double drift = drift_after(s, 120);
  EXPECT_LT(drift, 1e-12);
  const double t_last = s.time();  // (the last step applied the schedule at its end time)
  const double expect = piecewise_linear(lower.water.psi_schedule, t_last);
  std::size_t held = 0;
  for (std::size_t i = 0; i < s.particles().n_local; ++i)
    if (s.particles().head_fixed[i]) {
      ++held;
      ASSERT_EQ(s.particles().psi[i], expect) << i;
    }
  EXPECT_GT(held, 0u);
  EXPECT_GT(t_last, 1e-4);  // (the head has fallen by more than a third of the way)
  // The matrix gave water to the falling held layer: the boundary took some out.
  EXPECT_LT(s.water_balance().boundary_in, 0.0);
}

TEST(Richards, SlabWeightsCountTheRichardsStage) {
  // Several ranks balance their slabs by each particle's share of a step's work: a porous
  // solid weighs 0.02 + 0.25 x the share of steps that run the Richards stage, an inert one
  // 0.02, a fluid particle 1. Without the Richards term a porous matrix below a little water
  // gave the rank holding the water a thin slab and the other most of the exchange
  // (docs/performance.md, "Several processes").
  CaseConfig c = slab_with_water_case();
  SolidMaterial glass;
  glass.name = "glass";
  c.materials.push_back(glass);
  const float inert = WorkWeights::kSolidWeight, stage = WorkWeights::kPorousWeight;
  WorkWeights w = Simulation::work_weights(c);
  EXPECT_FLOAT_EQ(w(Kind::fluid, 0), 1.0f);
  EXPECT_FLOAT_EQ(w(Kind::solid, 0), inert + stage);
  EXPECT_FLOAT_EQ(w(Kind::solid, 1), inert);
  c.richards_every = 4;
  EXPECT_FLOAT_EQ(Simulation::work_weights(c)(Kind::solid, 0), inert + stage / 4);
  c.richards_every = CaseConfig::kRichardsEveryAuto;
  EXPECT_FLOAT_EQ(Simulation::work_weights(c)(Kind::solid, 0), inert + stage / 4);
  c.navier_stokes = false;  // (Richards-only: the stage every step)
  EXPECT_FLOAT_EQ(Simulation::work_weights(c)(Kind::solid, 0), inert + stage);
  EXPECT_FLOAT_EQ(Simulation::work_weights(c)(Kind::solid, 1), inert);

  // A thin water layer on the matrix (5 layers of porous solid, 1 of water), cut for 2 ranks
  // along y: the upper slab, with the water, takes part of the matrix so that both hold
  // about the same work. By counts (a solid 0.02) the water's slab had none of the matrix.
  c = slab_with_water_case();
  c.bodies[1].hi.y = c.dx;
  w = Simulation::work_weights(c);
  Particles p;
  build_bodies(c, p);
  Domain d;
  for (int a = 0; a < 3; ++a) { d.lo[a] = c.lo[a]; d.hi[a] = c.hi[a]; d.periodic[a] = c.periodic[a]; }
  auto split = [&](const SlabDecomposition& s) {  // (work below the cut / all, porous below / all)
    double below = 0, all = 0, porous_below = 0, porous = 0;
    for (std::size_t i = 0; i < p.n_local; ++i) {
      const double wi = w(p.kind[i], p.material[i]);
      all += wi;
      if (p.y[i] < s.bounds[1]) below += wi;
      if (p.kind[i] == Kind::solid) {
        porous += 1;
        porous_below += p.y[i] < s.bounds[1] ? 1 : 0;
      }
    }
    return std::pair{below / all, porous_below / porous};
  };
  const auto [work_below, matrix_below] = split(SlabDecomposition::balanced(p, d, 2, 0, c.h, 1, w));
  EXPECT_NEAR(work_below, 0.5, 0.05);
  EXPECT_NEAR(matrix_below, 0.8, 1e-12);  // (4 of its 5 layers)
  EXPECT_EQ(split(SlabDecomposition::balanced(p, d, 2, 0, c.h, 1)).second, 1.0);
}

// The drift is relative to the water in the system (Theta), not to what the pores could
// hold: a dry matrix (Theta 0.005 of Theta_s 0.186) with a drift of 1e-12 m^3 in 1e-6 m^3 of
// water reads 1e-6, where over the pores' capacity it would have read about 37 times less.
TEST(WaterBalance, DriftIsRelativeToTheWaterInTheSystem) {
  WaterBalance b;
  b.initial = 1e-6;
  b.matrix = 1e-6 + 1e-12;  // (all the water in the matrix, 1e-12 m^3 more than at the start)
  b.water = 1e-6;
  EXPECT_NEAR(b.drift(), 1e-6, 1e-12);
  // a system that has drained: over the water injected, not over the little left
  WaterBalance d;
  d.injected = 2e-6;
  d.removed = 2e-6 + 2e-15;
  d.water = 1e-12;
  EXPECT_NEAR(d.drift(), 1e-9, 1e-14);
}

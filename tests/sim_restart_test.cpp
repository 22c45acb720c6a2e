// Restart equivalence: a run continued from a checkpoint matches the uninterrupted run bit for
// bit (same thread count), through the real checkpoint file.
#include <gtest/gtest.h>

#include <filesystem>

#include "io/checkpoint.hpp"
#include "sim/simulation.hpp"
#include "sim_test_util.hpp"

using namespace pfsph;

namespace {
CaseConfig periodic_droplet_case() {
  CaseConfig c;
  c.file = "<test>";
  c.dx = 5e-5;
  c.h = 3.42 * c.dx;
  c.rho0 = 1000;
  c.c = 4.5;
  c.gamma = 3;
  c.mu = 1.296e-3;
  c.s_ff = 3.5e-6;
  c.g = {0, -9.81, 0};
  c.materials.push_back({"wall", 1.0e-6});
  c.periodic[0] = c.periodic[2] = true;  // exercises ghosts too
  c.lo = {0, -2.5e-4, 0};
  c.hi = {8e-4, 8e-4, 8e-4};
  BodySpec slab;
  slab.name = "slab"; slab.kind = "solid"; slab.shape = "box"; slab.material = "wall";
  slab.lo = {0, -2.5e-4, 0}; slab.hi = {8e-4, 0, 8e-4};
  BodySpec drop;
  drop.name = "drop"; drop.kind = "fluid"; drop.shape = "sphere";
  drop.center = {4e-4, 3.2e-4, 4e-4}; drop.radius = 2.5e-4;
  drop.velocity = {0.05, -0.1, 0.02};
  c.bodies = {slab, drop};
  return c;
}
}  // namespace

TEST(Restart, ContinuationIsBitIdentical) {
  const CaseConfig c = periodic_droplet_case();
  const int n1 = 37, n2 = 41;  // odd counts: the checkpoint falls between neighbour rebuilds
  Simulation whole(c);
  for (int k = 0; k < n1 + n2; ++k) whole.step();

  Simulation first(c);
  for (int k = 0; k < n1; ++k) first.step();
  const auto next = test::restart_through_checkpoint(c, first, "pfsph_restart_test");
  Simulation& second = *next;
  for (int k = 0; k < n2; ++k) second.step();

  ASSERT_GT(whole.rebuilds(), 2u);  // rebuilds happened on both sides of the checkpoint
  EXPECT_EQ(second.step_count(), whole.step_count());
  EXPECT_EQ(second.time(), whole.time());
  EXPECT_EQ(second.dt(), whole.dt());
  test::expect_same_particles(whole.particles(), second.particles());
}

// run.skin = "auto": the skin of the interval at the checkpoint and the cells of its cut
// are part of the engine state; a fast droplet makes the skin change before and after.
TEST(Restart, AutoSkinContinuationIsBitIdentical) {
  CaseConfig c = periodic_droplet_case();
  c.skin_auto = true;
  c.bodies[1].velocity = {0.6, -1.2, 0.3};
  const int n1 = 37, n2 = 41;
  Simulation whole(c);
  for (int k = 0; k < n1 + n2; ++k) whole.step();

  Simulation first(c);
  for (int k = 0; k < n1; ++k) first.step();
  ASSERT_GT(first.skin(), c.skin);  // the checkpoint holds a skin other than the case's
  const auto next = test::restart_through_checkpoint(c, first, "pfsph_restart_auto_skin_test");
  Simulation& second = *next;
  EXPECT_EQ(second.skin(), first.skin());
  for (int k = 0; k < n2; ++k) second.step();

  EXPECT_EQ(second.step_count(), whole.step_count());
  EXPECT_EQ(second.time(), whole.time());
  EXPECT_EQ(second.skin(), whole.skin());
  test::expect_same_particles(whole.particles(), second.particles());
}

// A droplet in a domain mostly empty (a grid of about 2e5 cells for 1 600 particles): the
// engine state codes the empty cells' starts as runs, is a fraction of the raw starts' size,
// and the continuation stays bit-identical.
TEST(Restart, SparseGridStateIsSmallAndBitIdentical) {
  CaseConfig c = periodic_droplet_case();
  c.hi = {8e-4, 4e-3, 8e-4};  // 4 mm of empty space above the droplet
  const int n1 = 23, n2 = 29;
  Simulation whole(c);
  for (int k = 0; k < n1 + n2; ++k) whole.step();
  Simulation first(c);
  for (int k = 0; k < n1; ++k) first.step();
  const double raw_starts = 4.0 * 4.0 * double(first.grid().n_cells());
  EXPECT_LT(double(first.engine_state().size()), 0.25 * raw_starts);
  const auto next = test::restart_through_checkpoint(c, first, "pfsph_restart_sparse_test");
  for (int k = 0; k < n2; ++k) next->step();
  EXPECT_EQ(next->step_count(), whole.step_count());
  EXPECT_EQ(next->time(), whole.time());
  test::expect_same_particles(whole.particles(), next->particles());
}

// Physics of the whole step on small systems: conservation, hydrostatics, determinism.
#include <gtest/gtest.h>

#include <omp.h>

#include <array>
#include <cmath>
#include <random>

#include "sim/simulation.hpp"
#include "sim_test_util.hpp"

using namespace pfsph;


// Every pair term is antisymmetric, so an isolated fluid droplet keeps its total momentum
// to round-off, whatever its internal motion.
TEST(Physics, IsolatedDropletConservesMomentum) {
  CaseConfig c = test::water_case(5e-5);
  c.lo = {-6e-4, -6e-4, -6e-4};
  c.hi = {6e-4, 6e-4, 6e-4};
  c.bodies.push_back(test::sphere_body("drop", {0, 0, 0}, 3e-4));
  Simulation sim(c);
  // Give it random internal velocities through a restart-style state.
  Particles p = sim.particles();
  p.drop_ghosts();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd(0, 0.05);
  double scale = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    p.vx[i] = nd(rng); p.vy[i] = nd(rng); p.vz[i] = nd(rng);
    scale += sim.particle_mass() * std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  }
  Simulation s2(c, p, 0.0, sim.dt(), 0);
  const Diagnostics d0 = s2.diagnostics();
  for (int k = 0; k < 60; ++k) s2.step();
  const Diagnostics d1 = s2.diagnostics();
  for (int a = 0; a < 3; ++a)
    EXPECT_LT(std::abs(d1.momentum[a] - d0.momentum[a]), 1e-9 * scale) << "axis " << a;
  // And it did move: the test is not vacuous.
  EXPECT_GT(d1.kinetic_energy, 0.0);
}

// The neighbour structure is rebuilt exactly when some fluid particle has moved more than
// half the skin from where the last rebuild put it (Simulation::step, LAMMPS's "check yes"),
// and between rebuilds the density pass still finds every partner: each density equals a
// brute-force sum over all particles. With run.skin = "auto" the same holds for the skin
// each interval had, which the fast stirring makes grow.
namespace {
void check_rebuild_rule(bool auto_skin) {
  // Fluid filling a periodic box (no free surface, so the lattice starts at rest) stirred
  // by random velocities.
  CaseConfig c = test::water_case(5e-5);
  c.skin_auto = auto_skin;
  c.lo = {0, 0, 0};
  c.hi = {6e-4, 6e-4, 6e-4};
  c.periodic[0] = c.periodic[1] = c.periodic[2] = true;
  c.bodies.push_back(test::box_body("water", "fluid", c.lo, c.hi));
  Simulation sim(c);
  Particles p = sim.particles();
  p.drop_ghosts();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd(0, 0.2);
  for (std::size_t i = 0; i < p.n_local; ++i) { p.vx[i] = nd(rng); p.vy[i] = nd(rng); p.vz[i] = nd(rng); }
  Simulation s2(c, p, 0.0, sim.dt(), 0);
  const double L = 6e-4;
  const WendlandC2 W = WendlandC2::make(c.h);
  const double m = s2.particle_mass();
  auto positions = [](const Particles& q) {  // by id
    std::vector<std::array<double, 3>> r(q.n_local);
    for (std::size_t i = 0; i < q.n_local; ++i) r[q.id[i]] = {q.x[i], q.y[i], q.z[i]};
    return r;
  };
  std::vector<std::array<double, 3>> built = positions(s2.particles());
  int rebuilds = 0, kept = 0;
  for (int k = 0; k < 80; ++k) {
    const std::uint64_t before = s2.rebuilds();
    const double skin = s2.skin(), half_skin = 0.5 * skin * c.h;  // (the interval's)
    s2.step();
    const Particles& q = s2.particles();
    const std::vector<std::array<double, 3>> now = positions(q);
    double d2 = 0;
    for (std::size_t id = 0; id < now.size(); ++id) {
      double dx = now[id][0] - built[id][0], dy = now[id][1] - built[id][1],
             dz = now[id][2] - built[id][2];
      // (a rebuild wraps positions into the box)
      dx -= L * std::round(dx / L); dy -= L * std::round(dy / L); dz -= L * std::round(dz / L);
      d2 = std::max(d2, dx * dx + dy * dy + dz * dz);
    }
    const bool rebuilt = s2.rebuilds() != before;
    ASSERT_EQ(rebuilt, 2.0 * std::sqrt(d2) > skin * c.h)
        << "step " << k << ": largest displacement " << std::sqrt(d2) << " m, half skin " << half_skin;
    if (rebuilt) {
      built = now;
      ++rebuilds;
      continue;
    }
    ++kept;
    for (std::size_t i = 0; i < q.n_local; ++i) {
      double sum = 0;
      for (std::size_t j = 0; j < q.n_local; ++j) {
        double dx = q.x[i] - q.x[j], dy = q.y[i] - q.y[j], dz = q.z[i] - q.z[j];
        dx -= L * std::round(dx / L); dy -= L * std::round(dy / L); dz -= L * std::round(dz / L);
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (r < c.h) sum += W.W(float(r));
      }
      ASSERT_NEAR(q.rho[i], m * sum, 1e-5 * q.rho[i]) << "particle " << i << " step " << k;
    }
  }
  EXPECT_GT(rebuilds, 2);  // the test saw both kinds of step
  EXPECT_GT(kept, 10);
  if (auto_skin) {
    EXPECT_GT(s2.largest_skin(), c.skin);  // the skin did follow the flow
  } else {
    EXPECT_EQ(s2.largest_skin(), c.skin);
  }
}
}  // namespace

TEST(Physics, RebuildWhenAParticleHasMovedHalfTheSkin) { check_rebuild_rule(false); }
TEST(Physics, AutoSkinRebuildsAtItsOwnHalfSkin) { check_rebuild_rule(true); }

// Without gravity and pairwise force a droplet at rest is in equilibrium.
TEST(Physics, DropletAtRestWithoutForcesStaysAtRest) {
  CaseConfig c = test::water_case(5e-5);
  c.pairwise_force = false;
  c.lo = {-6e-4, -6e-4, -6e-4};
  c.hi = {6e-4, 6e-4, 6e-4};
  c.bodies.push_back(test::sphere_body("drop", {0, 0, 0}, 3e-4));
  Simulation sim(c);
  for (int k = 0; k < 20; ++k) sim.step();
  const Diagnostics d = sim.diagnostics();
  for (int a = 0; a < 3; ++a) EXPECT_LT(std::abs(d.momentum[a]), 1e-12);
}

// A water column on a solid floor settles to hydrostatic pressure: dP/dy = -rho g.
TEST(Physics, HydrostaticColumnPressureGradient) {
  const double dx = 1e-3;
  CaseConfig c = test::water_case(dx);
  c.pairwise_force = false;
  c.s_ff = 0;
  c.c = 5.0;          // about 10 sqrt(g H): weakly compressible
  c.gamma = 7;
  c.mu = 0.05;        // viscous enough to settle fast at this coarse resolution
  c.g = {0, -9.81, 0};
  c.periodic[0] = c.periodic[2] = true;
  const double W = 8 * dx, Hc = 30 * dx;
  c.lo = {0, -5 * dx, 0};
  c.hi = {W, Hc + 10 * dx, W};
  c.bodies.push_back(test::box_body("floor", "solid", {0, -5 * dx, 0}, {W, 0, W}));
  c.bodies.push_back(test::box_body("water", "fluid", {0, 0, 0}, {W, Hc, W}));
  c.damping = {0.25, 60.0};
  Simulation sim(c);
  while (sim.time() < 0.3) sim.step();
  // Average pressure in layers of the bulk (away from floor and free surface).
  const Particles& p = sim.particles();
  std::vector<double> psum(40, 0), n(40, 0);
  for (std::size_t i = 0; i < p.n_local; ++i) {
    if (p.kind[i] != Kind::fluid) continue;
    const int layer = int(std::floor(p.y[i] / dx));
    if (layer >= 0 && layer < 40) { psum[layer] += p.p[i]; n[layer] += 1; }
  }
  // Least-squares slope of P(y) over layers 6..22.
  double sy = 0, sp = 0, syy = 0, syp = 0, m = 0;
  for (int l = 6; l <= 22; ++l) {
    if (n[l] == 0) continue;
    const double y = (l + 0.5) * dx, P = psum[l] / n[l];
    sy += y; sp += P; syy += y * y; syp += y * P; m += 1;
  }
  const double slope = (m * syp - sy * sp) / (m * syy - sy * sy);
  const double expected = -1000 * 9.81;
  EXPECT_NEAR(slope / expected, 1.0, 0.1) << "dP/dy = " << slope << " Pa/m";
  EXPECT_LT(sim.diagnostics().kinetic_energy, 1e-6);
}

// Same case, same thread count: bit-identical; different thread count: identical too
// (each particle's sums are formed in a fixed order by one thread).
TEST(Physics, DeterministicAcrossRunsAndThreads) {
  CaseConfig c = test::water_case(5e-5);
  c.g = {0, -9.81, 0};
  c.lo = {-6e-4, -4e-4, -6e-4};
  c.hi = {6e-4, 8e-4, 6e-4};
  c.bodies.push_back(test::box_body("slab", "solid", {-5e-4, -2.5e-4, -5e-4}, {5e-4, 0, 5e-4}));
  c.bodies.push_back(test::sphere_body("drop", {0, 3.5e-4, 0}, 2.5e-4));
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    Simulation sim(c);
    for (int k = 0; k < 40; ++k) sim.step();
    Particles p = sim.particles();
    p.drop_ghosts();
    return p;
  };
  const Particles a = run(2), b = run(2), d = run(1);
  ASSERT_EQ(a.n_local, b.n_local);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.vy, b.vy);
  EXPECT_EQ(a.x, d.x);
  EXPECT_EQ(a.vy, d.vy);
}

// The memory a case reports counts the neighbour grid at its peak per cell
// (CellGrid::kBytesPerCell: the 4 start arrays kept, the halo's sort, a checkpoint's copies;
// a run's peak RSS grows by 64 bytes a cell), not only the starts kept between steps: a
// small droplet in a large empty domain is mostly grid.
TEST(Physics, MemoryCountsTheGridAtItsPeakPerCell) {
  CaseConfig c = test::water_case(5e-5);
  c.lo = {-2e-3, -2e-3, -2e-3};
  c.hi = {2e-3, 2e-3, 2e-3};
  c.bodies.push_back(test::sphere_body("drop", {0, 0, 0}, 2e-4));
  Simulation sim(c);
  sim.step();
  const double cells = double(sim.grid().n_cells());
  ASSERT_GT(cells, 1e5);
  EXPECT_EQ(CellGrid::kBytesPerCell, 64.0);
  EXPECT_GE(double(sim.memory_bytes()), cells * CellGrid::kBytesPerCell);
  // the starts kept are a quarter of that
  const CellGrid& g = sim.grid();
  const double kept = 4.0 * double(g.fluid_start.capacity() + g.solid_start.capacity() +
                                   g.ghost_fluid_start.capacity() + g.ghost_solid_start.capacity());
  EXPECT_LE(kept, 16.5 * cells);
  EXPECT_LT(double(sim.memory_bytes()), cells * CellGrid::kBytesPerCell + 2000.0 * double(sim.particles().size()));
}

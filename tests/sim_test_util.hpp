#pragma once
// Shared by the sim-layer tests: small cases built in code, and a restart through a real
// checkpoint file carrying all the state the runner carries (src/sim/runner.cpp), so every
// restart test exercises the same path.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "io/checkpoint.hpp"
#include "sim/simulation.hpp"

namespace pfsph::test {

// A case with the Chapter 4 water (spec §5) at spacing dx, h = 3.42 dx, no gravity, one
// impermeable material "wall" with s_sf = 0, and no bodies yet: tests change what they need.
inline CaseConfig water_case(double dx) {
  CaseConfig c;
  c.file = "<test>";
  c.dx = dx;
  c.h = 3.42 * dx;
  c.rho0 = 1000;
  c.c = 4.5;
  c.gamma = 3;
  c.mu = 1.296e-3;
  c.s_ff = 3.5e-6;
  c.g = {0, 0, 0};
  c.materials.push_back({"wall", 0.0});
  return c;
}

inline BodySpec sphere_body(const char* name, Vec3 centre, double radius) {
  BodySpec b;
  b.name = name;
  b.kind = "fluid";
  b.shape = "sphere";
  b.center = centre;
  b.radius = radius;
  return b;
}

// A box of fluid or solid; a solid box is of material "wall".
inline BodySpec box_body(const char* name, const char* kind, Vec3 lo, Vec3 hi) {
  BodySpec b;
  b.name = name;
  b.kind = kind;
  b.shape = "box";
  b.lo = lo;
  b.hi = hi;
  if (std::string(kind) == "solid") b.material = "wall";
  return b;
}

// Both runs hold the same particles in the same order, bit for bit (positions, velocities,
// accelerations, density): a continued run against an uninterrupted one.
inline void expect_same_particles(const Particles& a, const Particles& b) {
  ASSERT_EQ(a.n_local, b.n_local);
  for (std::size_t i = 0; i < a.n_local; ++i) {
    ASSERT_EQ(a.id[i], b.id[i]) << i;
    ASSERT_EQ(a.x[i], b.x[i]) << i;
    ASSERT_EQ(a.y[i], b.y[i]) << i;
    ASSERT_EQ(a.z[i], b.z[i]) << i;
    ASSERT_EQ(a.vx[i], b.vx[i]) << i;
    ASSERT_EQ(a.vy[i], b.vy[i]) << i;
    ASSERT_EQ(a.vz[i], b.vz[i]) << i;
    ASSERT_EQ(a.ax[i], b.ax[i]) << i;
    ASSERT_EQ(a.ay[i], b.ay[i]) << i;
    ASSERT_EQ(a.rho[i], b.rho[i]) << i;
  }
}

// Saves `sim` to the temporary directory `name` (created afresh, removed afterwards), loads it
// back and returns the continuation built from the loaded file.
inline std::unique_ptr<Simulation> restart_through_checkpoint(const CaseConfig& c,
                                                              const Simulation& sim,
                                                              const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  CheckpointMeta m;
  m.time = sim.time();
  m.dt = sim.dt();
  m.step = sim.step_count();
  m.next_id = sim.next_id();
  m.engine_state = sim.engine_state();
  m.richards_state = sim.richards_state();
  save_checkpoint(dir.string(), sim.particles(), m);
  Particles loaded;
  const CheckpointMeta lm = load_checkpoint(dir.string(), loaded);
  auto next = std::make_unique<Simulation>(c, std::move(loaded), lm.time, lm.dt, lm.step,
                                           lm.engine_state);
  next->restore_richards_state(lm.richards_state);
  std::filesystem::remove_all(dir);
  return next;
}

}  // namespace pfsph::test

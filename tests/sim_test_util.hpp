#pragma once
// Shared by the sim-layer tests: a restart through a real checkpoint file, carrying all the
// state the runner carries (src/sim/runner.cpp), so every restart test exercises the same path.
#include <filesystem>
#include <memory>
#include <string>

#include "io/checkpoint.hpp"
#include "sim/simulation.hpp"

namespace pfsph::test {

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

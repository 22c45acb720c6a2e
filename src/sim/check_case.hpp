#pragma once
// `pfsph check`: validates a case file and estimates the run's cost on this machine (its
// particles, memory and time step, a few steps timed) without running it.
#include <cstddef>
#include <string>
#include <vector>

namespace pfsph {

struct CheckReport {
  std::size_t n_fluid = 0, n_solid = 0;
  double dt = 0;
  double bytes_per_particle = 0, bytes_total = 0;
  double steps_estimate = 0;
  double seconds_per_step = 0;  // measured here
  double run_seconds_estimate = 0;
};
// `ranks` > 1: also the slabs, particles and memory per rank of a run on that many MPI ranks.
int check_case(const std::string& case_path, const std::vector<std::string>& overrides,
               int threads, int ranks = 1);

}  // namespace pfsph

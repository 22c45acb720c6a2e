#pragma once
// `pfsph check`: validates a case file and estimates the run's cost on this machine (its
// particles, memory and time step, a few steps timed) without running it.
#include <string>
#include <vector>

namespace pfsph {

// `ranks` > 1: also the slabs, particles and memory per rank of a run on that many MPI ranks.
int check_case(const std::string& case_path, const std::vector<std::string>& overrides,
               int threads, int ranks = 1);

}  // namespace pfsph

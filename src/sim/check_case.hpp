#pragma once
// `pfsph check`: validates a case file and estimates the run's cost on this machine (its
// particles, memory and time step, a few steps timed) without running it.
#include <string>
#include <vector>

namespace pfsph {

// `ranks` > 1: also the slabs, particles and memory per rank of a run on that many MPI ranks.
// `json_path` (--json): the figures and warnings also as JSON, to that file or, for "-", to
// stdout (the text then goes to stderr).
int check_case(const std::string& case_path, const std::vector<std::string>& overrides,
               int threads, int ranks = 1, const std::string& json_path = "");

}  // namespace pfsph

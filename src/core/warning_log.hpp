#pragma once
// The warnings this process has printed (`pfsph: warning: ...` on stderr), kept in order so
// that a run's record (run.json `warnings`) and `pfsph check --json` list every one of them,
// whichever layer (the case's reader, the build, a restart's reading of its outputs) said it.
#include <string>
#include <vector>

namespace pfsph {

// Prints "pfsph: warning: <text>" on stderr and keeps the text (thread-safe).
void warn(const std::string& text);

// The texts warn() has printed so far in this process, in order.
std::vector<std::string> warnings_said();

// The texts of the lists in order, each once (a warning both in the case's list and printed
// at the start is listed once).
std::vector<std::string> merged_warnings(const std::vector<std::vector<std::string>>& lists);

}  // namespace pfsph

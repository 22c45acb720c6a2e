#pragma once
// A run directory's overrides.txt: the --set values of the run and of its restarts, one
// key=value a line. A restart with --set first appends a marker line
//   # restart at t = <time> s, step <N>: the values below apply after this time
// so that the values in force at a snapshot's time can be told apart (analyses); other lines
// whose first non-blank character is '#' are comments.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace pfsph {

// The overrides in force after t_after: the run's lines up to one restart marker, cumulative
// (a later line for the same key wins in load_case).
struct OverrideSegment {
  double t_after = -std::numeric_limits<double>::infinity();  // the first: the whole run
  std::vector<std::string> lines;
};

// The segments of `path` (an overrides.txt), the first with t_after = -infinity. A missing
// file throws CaseError when `required` (a restart needs it), else gives one empty segment.
// Throws CaseError for invalid UTF-8 or a marker without a time, naming the file and line.
std::vector<OverrideSegment> read_override_segments(const std::string& path, bool required);

// The overrides in force at time t: those of the last segment with t_after < t (a snapshot
// at exactly the restart time was written by the part before it).
const std::vector<std::string>& overrides_at(const std::vector<OverrideSegment>& segments, double t);

// The marker a restart writes before its --set lines (time as %.17g: read back exactly).
std::string restart_marker_line(double time, std::uint64_t step);
// Whether a line of the file is a restart marker (any marker, read or not; leading blanks
// allowed), as read_override_segments takes it.
bool is_restart_marker(const std::string& line);

}  // namespace pfsph

#include "io/run_overrides.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>

#include "io/atomic_file.hpp"
#include "io/case_file.hpp"

namespace pfsph {

namespace {
constexpr const char* kMarker = "# restart at t = ";
}

std::string restart_marker_line(double time, std::uint64_t step) {
  return fmt::format("{}{:.17g} s, step {}: the values below apply after this time", kMarker, time, step);
}

bool is_restart_marker(const std::string& line) {
  const std::size_t first = line.find_first_not_of(" \t");
  return first != std::string::npos && line.compare(first, std::string::traits_type::length(kMarker), kMarker) == 0;
}

std::vector<OverrideSegment> read_override_segments(const std::string& path, bool required) {
  std::vector<OverrideSegment> segments(1);
  // (the type checked before the open, which blocks on a FIFO)
  const bool regular = unreadable_file_reason(path).empty();
  std::ifstream f;
  if (regular) f.open(path);
  if (!regular || !f) {
    if (!required) return segments;
    throw CaseError(fmt::format("{}: missing or unreadable; it holds the run's --set values (every run "
                                "writes it, empty when there were none): restore it, or create it empty if "
                                "the run had no --set",
                                path));
  }
  std::string line;
  for (int number = 1; std::getline(f, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();  // (a CR of an edited file)
    if (const std::size_t at = invalid_utf8_at(line); at < line.size())
      throw CaseError(fmt::format("{}:{}: not valid UTF-8 (byte 0x{:02x} at position {}): the file holds the "
                                  "run's --set values, one key=value a line; it is damaged: restore it",
                                  path, number, (unsigned)(unsigned char)line[at], at + 1));
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    if (line[first] != '#') {
      // (a damaged line named here, with its line: applied, it would be blamed on case.toml)
      const std::size_t eq = line.find('=');
      if (eq == std::string::npos || line.find_first_not_of(" \t", first) == eq)
        throw CaseError(fmt::format("{}:{}: expected key=value (the run's --set values, one a line), got '{}': "
                                    "the file is damaged: restore it",
                                    path, number, line));
      segments.back().lines.push_back(line);
      continue;
    }
    if (!is_restart_marker(line)) continue;  // a comment
    const char* num = line.c_str() + first + std::string::traits_type::length(kMarker);
    char* end = nullptr;
    errno = 0;
    const double t = std::strtod(num, &end);
    if (end == num || errno == ERANGE || !std::isfinite(t) || std::string_view(end).substr(0, 2) != " s")
      throw CaseError(fmt::format("{}:{}: a restart marker without a time: expected '{}<seconds> s, step <N>: "
                                  "...', got '{}'",
                                  path, number, kMarker, line));
    OverrideSegment next;
    next.t_after = t;
    next.lines = segments.back().lines;  // (cumulative: the earlier values stay in force)
    segments.push_back(std::move(next));
  }
  return segments;
}

const std::vector<std::string>& overrides_at(const std::vector<OverrideSegment>& segments, double t) {
  // (in file order: a restart from an earlier checkpoint rewrote what came after its time)
  const OverrideSegment* in_force = &segments.front();
  for (const OverrideSegment& s : segments)
    if (s.t_after < t) in_force = &s;
  return in_force->lines;
}

}  // namespace pfsph

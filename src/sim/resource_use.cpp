// What this process uses (resource_use.hpp).
#include "sim/resource_use.hpp"

#include <cmath>
#include <fmt/format.h>
#include <fstream>

namespace pfsph {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::size_t peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
  return 0;
}

std::string human_seconds(double s) {
  if (!(s >= 0)) return "?";
  if (s > 1e9) return fmt::format("{:.3g} s (more than 30 years)", s);  // (time.end or dt off?)
  // (rounded to whole seconds or minutes first, so that 119.7 s is 2m00s, not 1m60s)
  // (under 10 s with a tenth: a tiny case's estimate of 0.3 s is not "0s")
  // (and below a twentieth not "0.0s", which reads as nothing at all)
  if (s < 0.05) return "under 0.1s";
  if (s < 9.95) return fmt::format("{:.1f}s", s);
  if (s < 59.5) return fmt::format("{:.0f}s", s);
  if (s < 3570) {
    const long long r = std::llround(s);
    return fmt::format("{}m{:02}s", r / 60, r % 60);
  }
  const long long m = std::llround(s / 60);
  return fmt::format("{}h{:02}m", m / 60, m % 60);
}

}  // namespace pfsph

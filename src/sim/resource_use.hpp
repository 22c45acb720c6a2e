#pragma once
// What this process uses, as the run loop (progress, run.json) and `pfsph check` (its
// estimate) report it: wall seconds, the peak resident memory, and a duration as people read it.
#include <chrono>
#include <cstddef>
#include <string>

namespace pfsph {

using Clock = std::chrono::steady_clock;
// Wall seconds from t0 to now.
double seconds_since(Clock::time_point t0);

// The process's peak resident memory (VmHWM), bytes; 0 where /proc does not say.
std::size_t peak_rss_bytes();

// A duration for people: "45s", "2m00s", "3h07m" ("?" for a negative or nan one; beyond 1e9 s
// the seconds, as more than 30 years).
std::string human_seconds(double s);

}  // namespace pfsph

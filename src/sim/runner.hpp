#pragma once
// Runs a Simulation from a case file to the end: output directory, VTU snapshots with a
// .pvd collection, series.csv, run.json, checkpoints, progress, signals, instability stops.
#include <cstdint>
#include <chrono>
#include <string>
#include <vector>

namespace pfsph {

struct RunOptions {
  std::string case_path;                 // fresh run
  std::string out_dir;                   // default: out/<case name>
  std::string restart_dir;               // continue the run in this directory
  std::vector<std::string> overrides;    // --set key=value
  int threads = 0;                       // 0 = OpenMP default
  bool force = false;                    // reuse a non-empty output directory
  bool quiet = false;
  // --max-wall-time: > 0 stops the run, as a signal does (checkpoint, exit 4, continue with
  // --restart), before a step that would end more than this many wall seconds after `start`
  // (a batch job's limit, with room left for the checkpoint).
  double max_wall_seconds = 0;
  // The process's start (RunOptions is made first thing in main): the build and a restart's
  // reading count against the limit too.
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

// Exit codes: 0 finished, 2 bad input, 3 unstable (stopped with a diagnosis),
// 4 interrupted by a signal or --max-wall-time (checkpoint written; continue with --restart), 5 an output could
// not be written (one process: run.json "failed", a checkpoint of the step if possible).
int run_case(const RunOptions& opt);

}  // namespace pfsph

// pfsph command line: run, check, analyze.
// The CLI wiring: each command's options, then the call that runs it; the analyze commands
// live in apps/analyze/ (one file each), the option checks in apps/cli_checks.*.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "analyze/commands.hpp"
#include "analyze/outputs.hpp"
#include "cli_checks.hpp"
#include "export_snapshot.hpp"
#include "core/communicator.hpp"
#include "geometry/export.hpp"
#include "pfsph_version.hpp"
#include "sim/check_case.hpp"
#include "sim/runner.hpp"
#include "sim/start_gate.hpp"

namespace fs = std::filesystem;
using namespace pfsph;
using namespace pfsph::cli;

// "3600", "3600s", "90min", "23.5h" -> seconds; 0 (refused by the caller) when it is none.
double parse_duration(const std::string& text) {
  // (a decimal number: stod alone would take hexadecimal, inf and nan)
  const std::size_t digits = text.find_first_not_of("0123456789.eE+-");
  if (digits == 0) return 0;
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text.substr(0, digits), &used);
  } catch (const std::exception&) {
    return 0;
  }
  if (used != std::min(digits, text.size())) return 0;
  const std::string unit = digits == std::string::npos ? "" : text.substr(digits);
  const double scale = unit.empty() || unit == "s" ? 1 : unit == "min" ? 60 : unit == "h" ? 3600 : 0;
  const double seconds = scale * v;
  return std::isfinite(seconds) ? seconds : 0;
}

// The first error of `pfsph run`'s arguments ("" for none), as the checks in main() find it:
// what each rank checks alone under mpirun before the start gate.
std::string run_argument_error(const RunOptions& ro, bool restart_given, const std::string& max_wall) {
  if (ro.case_path.empty() == ro.restart_dir.empty())
    return restart_given && ro.restart_dir.empty()
               ? "--restart: an empty path (expected the output directory of an earlier run)"
           : ro.case_path.empty() ? "pfsph run: give a case file (pfsph run CASE.toml) or --restart DIR"
                                  : "pfsph run: give a case file or --restart DIR, not both";
  try {
    if (!ro.case_path.empty()) require_path("", ro.case_path, PathKind::file, "a case file (TOML)");
    if (!ro.restart_dir.empty())
      require_path("--restart", ro.restart_dir, PathKind::directory, "the output directory of an earlier run");
  } catch (const std::exception& e) {
    return e.what();
  }
  if (!max_wall.empty() && !(parse_duration(max_wall) > 0))
    return fmt::format("--max-wall-time: expected a positive duration (seconds, or a number with s, min or h, "
                       "e.g. 3600, 90min, 23.5h), got '{}'", max_wall);
  return "";
}

int main(int argc, char** argv) {
#ifdef __GLIBC__
  // Large blocks from the heap, and freed memory kept for reuse: the neighbour rebuilds
  // allocate and free arrays of megabytes every few steps, and with glibc's default (a block
  // above an adaptive threshold is a fresh mmap, returned at free) each one faults its pages
  // in again. Fixed thresholds made the 185 000-particle block 8 % faster on 2 threads and
  // the rough fracture on 2 ranks 15 % faster, whose threshold had stayed low
  // (docs/performance.md, "Memory on several processes").
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
  // MPI only when started by mpirun (`mpirun -np N pfsph run ...`): see core/communicator.hpp.
  pfsph::MpiSession mpi(argc, argv);
  CLI::App app{"pfsph — pairwise-force SPH for water in fractured and porous rock"};
  // (CLI11's own messages too begin "pfsph: error:", like every other error)
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    return "pfsph: error: " + CLI::FailureMessage::simple(a, e);
  });
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("pfsph ") + PFSPH_VERSION +
                                        (pfsph::MpiSession::available() ? " (with MPI)" : " (without MPI)"));

  RunOptions ro;
  auto* run = app.add_subcommand("run", "run a case file (or continue one with --restart DIR)");
  run->add_option("case", ro.case_path, "case file (TOML)");
  run->add_option("--out", ro.out_dir, "output directory (default out/<case name>)")->check(kNonEmpty);
  run->add_option("--restart", ro.restart_dir, "continue the run in this output directory");
  run->add_option("--threads", ro.threads, "OpenMP threads (default: all cores; under mpirun each rank's share of its node's)")->transform(kThreads);
  run->add_option("--set", ro.overrides, "override a case key: key=value (repeatable)");
  run->add_flag("--force", ro.force, "overwrite an earlier run in the output directory");
  run->add_flag("--quiet", ro.quiet, "no progress output");
  std::string max_wall;
  run->add_option("--max-wall-time", max_wall,
                  "stop (checkpoint, exit 4; continue with --restart) before a step would end this "
                  "long after the start: seconds, or a number with s, min or h (a batch job's limit "
                  "less a margin for the checkpoint)")
      ->check(kNonEmpty);

  std::string check_path;
  std::vector<std::string> check_over;
  int check_threads = 0;
  auto* check = app.add_subcommand("check", "validate a case file and estimate cost without running");
  check->add_option("case", check_path, "case file (TOML)")->required();
  check->add_option("--set", check_over, "override a case key: key=value (repeatable)");
  check->add_option("--threads", check_threads, "OpenMP threads for the timing")->transform(kThreads);
  int check_ranks = 1;
  check->add_option("--ranks", check_ranks, "also show the slabs and memory per rank of a run on this many MPI ranks")
      ->transform(count_check(1, 65536, "from 1 to 65536"));
  std::string check_json;
  check->add_option("--json", check_json, "also write the figures and warnings as JSON to this file "
                                          "(- for stdout: the text then goes to stderr)")
      ->check(kNonEmpty);

  ExportOptions eo;
  auto* export_cmd = app.add_subcommand("export", "write the particles a case generates, or a run's snapshot holds, "
                                                  "to a LAMMPS data, CSV or XYZ file");
  export_cmd->add_option("case", eo.case_path, "case file (TOML), or a run's snapshot (.vtu)")->required();
  export_cmd->add_option("--case", eo.snapshot_case, "a snapshot's case file (default: its run's case.toml)")
      ->check(kNonEmptyPath);
  export_cmd->add_option("--out", eo.out, "output file")->required()->check(kNonEmpty);
  export_cmd->add_option("--format", eo.format, "lammps, csv or xyz (default: from the --out extension)")
      ->check(CLI::IsMember({"lammps", "csv", "xyz"}));
  export_cmd->add_option("--atom-style", eo.atom_style,
                         "LAMMPS only: atomic (id type x y z, the default) or sph (id type rho esph cv x y z)")
      ->check(CLI::IsMember({"atomic", "sph"}));
  export_cmd->add_option("--body", eo.body, "only this body (default: all; not for a snapshot)")->check(kNonEmpty);
  export_cmd->add_option("--set", eo.overrides, "override a case key: key=value (repeatable; not for a snapshot)");
  export_cmd->add_flag("--force", eo.force, "overwrite an existing file (never the case file, the snapshot, a particle file the case reads or a run's own files)");

  auto* analyze = app.add_subcommand("analyze", "measure what the dissertation's studies report");
  analyze->require_subcommand(1);
  std::string snap, case_file, json_out, csv_out;
  double surface_y = 0, fraction = 0.5, core_radius = 0;
  auto* ca = analyze->add_subcommand("contact-angle", "circle fits of a sessile droplet (Eq. 4.16)");
  ContactAngleSeriesCli cas;
  ca->add_option("snapshot", snap,
                 "VTU snapshot, or a run directory (or its snapshots.pvd) for the angle over the run")
      ->required();
  ca->add_option("--case", case_file, "case file (default: the run's case.toml)");
  auto* sy = ca->add_option("--surface-y", surface_y, "height of the solid surface, m (default: top of the solid)")->check(kFinite);
  ca->add_option("--from", cas.t_from, "over a run: first snapshot time, s")->check(kFinite);
  ca->add_option("--to", cas.t_to, "over a run: last snapshot time, s")->check(kFinite);
  ca->add_option("--json", json_out, "write the result as JSON");
  ca->add_option("--csv", csv_out, "write the result (over a run: one row per snapshot) as CSV");
  auto* dp = analyze->add_subcommand("droplet-pressure", "virial pressure (Eq. 4.15) and radius of a droplet");
  DropletPressureSeriesCli dps;
  dp->add_option("snapshot", snap, "VTU snapshot, or a run directory (or its snapshots.pvd) for every snapshot "
                                   "and the window's means")
      ->required();
  dp->add_option("--from", dps.t_from, "over a run: first snapshot time, s")->check(kFinite);
  dp->add_option("--to", dps.t_to, "over a run: last snapshot time, s")->check(kFinite);
  dp->add_option("--case", case_file, "case file (default: the run's case.toml)");
  dp->add_option("--core-fraction", fraction, "virial sphere radius as a fraction of R_eq (default 0.5)")
      ->check(range_check(0, 1, true, "in (0, 1] (the virial sphere lies inside the droplet)"));
  dp->add_option("--core-radius", core_radius, "virial sphere radius, m (overrides --core-fraction)")->check(kPositive);
  dp->add_option("--json", json_out, "write the result as JSON");
  dp->add_option("--csv", csv_out, "write the result (over a run: one row per snapshot) as CSV");
  FrontCli fc;
  auto* fr = analyze->add_subcommand("front", "fluid-front tracking in a fracture over a run's snapshots (Eq. 5.24-5.27)");
  fr->add_option("run", fc.run, "run directory (or its snapshots.pvd)")->required();
  CLI::Option* fr_flow = fr->add_option(
      "--flow-axis", fc.flow, "flow direction: axis with sign (default: down an inclined fracture's plane, else -y)");
  fr->add_option("--width-axis", fc.width, "axis across the fracture width (default x)");
  // (10 000 sections are narrower than a particle in any run's width; 1e8 took minutes)
  fr->add_option("--sections", fc.sections, "number of sections across the width (default 20)")
      ->transform(count_check(1, 10000, "from 1 to 10000"));
  fr->add_option("--width-lo", fc.width_lo, "width range start, m (default: periodic domain, else particle extent)")
      ->check(kFinite);
  fr->add_option("--width-hi", fc.width_hi, "width range end, m")->check(kFinite);
  fr->add_option("--origin", fc.origin, "inlet coordinate along the flow axis, m (default: upstream end of the solid, the top of the walls)")
      ->check(kFinite);
  fr->add_option("--plane", fc.plane, "arrival-plane coordinate along the flow axis, m (default: downstream end of the solid)")
      ->check(kFinite);
  fr->add_flag("--no-plane", fc.no_plane, "no arrival time");
  fr->add_option("--aperture", fc.aperture, "fracture aperture b, m, for v*, K_s (default: the run's fracture's, if it has one)")
      ->check(kPositive);
  fr->add_option("--Q", fc.Q, "injection rate, m^3/s, for q (default: the run's one inflow's: its constant Q, or the requested "
                 "mean over the fit window of a Q schedule or of a Q a restart changed, from series.csv)")
      ->check(kPositive);
  fr->add_option("--from", fc.t_from, "fit window start, s")->check(kFinite);
  fr->add_option("--to", fc.t_to, "fit window end, s")->check(kFinite);
  const CLI::Validator kFraction = range_check(0, 1, false, "from 0 to 1 (a fraction of the way to the arrival plane)");
  fr->add_option("--from-front", fc.front_from,
                 "fit window start by the front: the first snapshot whose front is this fraction of the way to the "
                 "arrival plane (0 to 1, e.g. 0.1)")
      ->check(kFraction);
  fr->add_option("--to-front", fc.front_to,
                 "fit window end by the front: the last snapshot before the front passes this fraction of the way "
                 "to the arrival plane (0 to 1, e.g. 0.9)")
      ->check(kFraction);
  const CLI::Validator kParticleCount = count_check(1, 1000000000, "from 1 to 1e9");
  fr->add_option("--min-cluster", fc.min_cluster, "ignore clusters with fewer particles for the front (default 1)")
      ->transform(kParticleCount);
  fr->add_option("--link", fc.link, "cluster linking distance, m (default 1.5 dx)")->check(kPositive);
  fr->add_option("--dx", fc.dx, "particle spacing, m (default: the run's particles.dx)")->check(kPositive);
  fr->add_flag("--no-tips", fc.no_tips, "skip the cluster search for fingertips (large runs)");
  fr->add_option("--tip-min", fc.tip_min, "fewest particles of a fingertip (default 8)")->transform(kParticleCount);
  fr->add_option("--phi", fc.phi_deg,
                 "fracture inclination from the vertical, deg (default: the run's fracture body, else flow axis vs gravity)")
      ->check(kFinite);
  fr->add_option("--mu", fc.mu, "viscosity, Pa s (default: the run's)")->check(kPositive);
  fr->add_option("--rho", fc.rho, "density, kg/m^3 (default: the run's rho0)")->check(kPositive);
  fr->add_option("--g", fc.g, "gravity, m/s^2 (default: |g| of the run)")->check(kPositive);
  fr->add_option("--csv", fc.csv, "write the per-section table as CSV");
  fr->add_option("--json", fc.json, "write everything as JSON");
  fr->add_option("--fronts-csv", fc.fronts_csv, "write the front positions per snapshot as CSV");
  fr->add_option("--tips-csv", fc.tips_csv, "write the fingertip observations as CSV");
  SlidingCli sc;
  auto* sl = analyze->add_subcommand("sliding", "velocity, Ca and Bo of a sliding droplet over a run's snapshots (Eq. 4.28-4.30)");
  sl->add_option("run", sc.run, "run directory (or its snapshots.pvd)")->required();
  sl->add_option("--direction", sc.direction, "downhill direction: axis (e.g. x, -y) or a,b,c (default: from gravity and the surface)")
      ->check(kNonEmpty);
  sl->add_option("--alpha", sc.alpha, "inclination from the horizontal, deg (default: from direction and gravity)")
      ->check(range_check(0, 90, false, "from 0 to 90 (deg from the horizontal)"));
  sl->add_option("--sigma", sc.sigma, "surface tension, N/m (default 0.07314)")->check(kPositive);
  sl->add_option("--mu", sc.mu, "viscosity, Pa s (default: the run's)")->check(kPositive);
  sl->add_option("--rho", sc.rho, "density, kg/m^3 (default: the run's rho0)")->check(kPositive);
  sl->add_option("--g", sc.g, "gravity, m/s^2 (default: |g| of the run)")->check(kNonNegative);
  sl->add_option("--dx", sc.dx, "particle spacing, m (default: the run's)")->check(kPositive);
  sl->add_option("--from", sc.t_from, "steady window start, s")->check(kFinite);
  sl->add_option("--to", sc.t_to, "steady window end, s")->check(kFinite);
  sl->add_flag("--largest-cluster", sc.largest, "follow the largest connected cluster, not all fluid");
  sl->add_option("--csv", sc.csv, "write the time series as CSV");
  sl->add_option("--json", sc.json, "write everything as JSON");

  RoughnessCli rc;
  auto* ro_cmd = analyze->add_subcommand("roughness", "Hurst exponent of a surface in a particle file or a snapshot (spec §6)");
  ro_cmd->add_option("file", rc.file, "particle file (pfsph export: .csv, .xyz, LAMMPS .data) or a run's snapshot (.vtu: its solids)")->required();
  ro_cmd->add_option("--format", rc.format, "lammps, csv, xyz or auto (default: by extension)")
      ->check(CLI::IsMember({"auto", "lammps", "csv", "xyz"}));
  ro_cmd->add_option("--normal", rc.normal, "axis of the heights (default y)")->check(CLI::IsMember({"x", "y", "z"}));
  ro_cmd->add_option("--face", rc.face, "first: top of the lowest solid run per column (default); last: bottom of the highest")
      ->check(CLI::IsMember({"first", "last"}));
  ro_cmd->add_option("--type", rc.type, "only particles with this type label or name (e.g. rock)")->check(kNonEmpty);
  ro_cmd->add_option("--dx", rc.dx, "lattice spacing, m (default: the smallest coordinate gap)")->check(kPositive);
  ro_cmd->add_flag("--no-periodic", rc.no_periodic, "the sample is not one period: Hann window");
  ro_cmd->add_option("--json", rc.json, "write the result as JSON");

  BandsCli bc;
  auto* vb = analyze->add_subcommand("velocity-bands", "fluid velocity in bands of distance from a plane (e.g. below an inflow source)");
  vb->add_option("snapshot", bc.snapshot, "VTU snapshot")->required();
  vb->add_option("--axis", bc.axis, "normal of the plane (default y)")->check(CLI::IsMember({"x", "y", "z"}));
  vb->add_option("--plane", bc.plane, "coordinate of the plane on that axis, m")->required()->check(kFinite);
  vb->add_option("--side", bc.side, "the bands lie below (default) or above the plane")->check(CLI::IsMember({"below", "above"}));
  vb->add_option("--edges", bc.edges, "band edges: distances from the plane, m, increasing (e.g. 0,1e-3,2e-3,5e-3,1e-2)")
      ->required()->delimiter(',')->expected(2, 1000)->check(kFinite);
  vb->add_option("--json", bc.json, "write the result as JSON");
  vb->add_option("--csv", bc.csv, "write the bands as CSV");

  InfiltrationCli ic;
  auto* inf = analyze->add_subcommand("infiltration", "matrix water, wetting front, water level, outflow and eta over a run (Ch. 6, Eq. 6.29)");
  inf->add_option("run", ic.run, "run directory (or its snapshots.pvd)")->required();
  inf->add_option("--axis", ic.axis, "depth axis into the matrix, with a sign (default: along gravity)")->check(kNonEmpty);
  inf->add_option("--surface", ic.surface, "matrix surface coordinate on that axis, m (default: top face of the porous particles)")
      ->check(kFinite);
  inf->add_option("--wet", ic.wet, "effective saturation at or above which a porous particle is wetted (default 0.5)")
      ->check(range_check(0, 1, false, "from 0 to 1"));
  inf->add_option("--lateral-lo", ic.lat_lo, "plan extent start on the two other axes, m (default: periodic domain or matrix extent)")
      ->expected(2)->check(kFinite);
  inf->add_option("--lateral-hi", ic.lat_hi, "plan extent end, m")->expected(2)->check(kFinite);
  inf->add_option("--at", ic.at, "also report eta at this time, s (within series.csv's times)")->check(kFinite);
  inf->add_option("--Q", ic.Q, "injection rate, m^3/s: eta from Q t instead of the sources' requested volume")->check(kPositive);
  inf->add_flag("--no-snapshots", ic.no_snapshots, "series.csv only (outflow, eta, arrival)");
  inf->add_option("--csv", ic.csv, "write the per-snapshot table as CSV");
  inf->add_option("--series-csv", ic.series_csv, "write outflow and eta per series row as CSV");
  inf->add_option("--json", ic.json, "write everything as JSON");

  HeadProfileCli hc;
  auto* hp = analyze->add_subcommand("head-profile", "pressure-head profile of the matrix by layer along the vertical, and the water table (Ch. 6.3.1, Fig. 6.3)");
  hp->add_option("run", hc.run, "run directory (or its snapshots.pvd)")->required();
  hp->add_option("--axis", hc.axis, "the up direction, with a sign (default: against gravity)")->check(kNonEmpty);
  hp->add_option("--at", hc.at, "snapshot times, s (the nearest snapshot each, within the run's times; default: every snapshot)")->check(kFinite);
  hp->add_option("--csv", hc.csv, "write the layers of every snapshot as CSV");
  hp->add_option("--json", hc.json, "write everything as JSON");

  WettingStateCli wc;
  auto* ws = analyze->add_subcommand("wetting-state", "Cassie or Wenzel: the fill of the gaps under a droplet on a rough surface (Ch. 4.5-4.9)");
  ws->add_option("snapshot", wc.input, "VTU snapshot, or a run directory (or its snapshots.pvd) for every snapshot")
      ->required();
  ws->add_option("--case", wc.case_path, "case file (default: the run's case.toml)");
  ws->add_option("--surface-y", wc.surface_y, "height of the roughness tops, m (default: the case's surface body's)")
      ->check(kFinite);
  ws->add_option("--depth", wc.depth, "depth of the gaps below the tops, m (default: the case's surface body's)")
      ->check(kPositive);
  ws->add_option("--from", wc.t_from, "over a run: first snapshot time, s")->check(kFinite);
  ws->add_option("--to", wc.t_to, "over a run: last snapshot time, s")->check(kFinite);
  ws->add_option("--json", wc.json, "write the result as JSON");
  ws->add_option("--csv", wc.csv, "write the result (over a run: one row per snapshot) as CSV");

  // A command word that is none of the commands: named, with the ones there are (CLI11 says
  // only "A subcommand is required", for `pfsph frobnicate` as for `pfsph`).
  {
    const CLI::App* parent = &app;
    std::string path = "pfsph";
    for (int k = 1; k < argc && parent && !parent->get_subcommands({}).empty(); ++k) {
      const std::string word = argv[k];
      const CLI::App* found = nullptr;
      std::string names;
      for (const CLI::App* sub : parent->get_subcommands({})) {
        names += (names.empty() ? "" : ", ") + sub->get_name();
        if (sub->get_name() == word) found = sub;
      }
      // (an option before any command: only --help and --version are pfsph's own)
      if (parent == &app && !word.empty() && word[0] == '-' && word != "-h" && word != "--help" &&
          word != "--version") {
        if (Communicator::world().root())
          std::fprintf(stderr, "pfsph: error: pfsph %s: no such option; expected a command first: %s (pfsph --help)\n",
                       word.c_str(), names.c_str());
        return 2;
      }
      if (word.empty() || word[0] == '-') break;
      if (!found) {
        if (Communicator::world().root())
          std::fprintf(stderr, "pfsph: error: %s %s: no such command; expected one of: %s (%s --help)\n",
                       path.c_str(), word.c_str(), names.c_str(), path.c_str());
        return 2;
      }
      path += " " + word;
      parent = found;
    }
  }
  // Every analyze command's file options: an empty value is refused, naming the option (it
  // wrote nothing, or took the default: `--json ''` exited 0 without a file).
  const std::vector<const char*> kAnalyzeOutputs = {"--json", "--csv", "--fronts-csv", "--tips-csv", "--series-csv"};
  for (CLI::App* sub : analyze->get_subcommands([](CLI::App*) { return true; })) {
    if (CLI::Option* opt = sub->get_option_no_throw("--case")) opt->check(kNonEmptyPath);
    for (const char* name : kAnalyzeOutputs)
      if (CLI::Option* opt = sub->get_option_no_throw(name))
        opt->check(kNonEmptyPath)->description(opt->get_description() + " (-: stdout, the text summary then on stderr)");
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; any misuse (missing file, unknown option) is bad input: 2.
    // Under mpirun every rank passes the start gate (one whose line alone is wrong must not
    // leave the others waiting); when every rank parsed the same line only the first prints.
    const Communicator comm = Communicator::world();
    if (comm.parallel() &&
        start_gate(comm, e.get_exit_code() == 0 ? std::string("--help or --version, not a run") : std::string(e.what())) ==
            StartVerdict::refused)
      return 2;
    if (!comm.root()) return e.get_exit_code() == 0 ? 0 : 2;
    return app.exit(e) == 0 ? 0 : 2;
  }
  // Under mpirun the command line's errors below pass the start gate first: a rank that
  // meets one alone (its node cannot see the case file, mpirun gave it other arguments) ends
  // every rank with exit 2 and the root names it; errors every rank meets are said as on one
  // process, below.
  if (const Communicator comm = Communicator::world(); comm.parallel()) {
    std::string error;
    if (!*run)
      error = "only `pfsph run` runs on several processes";
    else
      error = run_argument_error(ro, bool(*run->get_option("--restart")), max_wall);
    if (start_gate(comm, error) == StartVerdict::refused) return 2;
  }
  if (const Communicator comm = Communicator::world(); comm.parallel() && !*run) {
    if (comm.root())
      std::fprintf(stderr, "pfsph: error: only `pfsph run` runs on several processes; run the "
                           "other commands without mpirun\n");
    return 2;
  }
  // The path arguments, with messages naming the path and what was expected (not CLI11's
  // "run: Path does not exist", which names the positional by its internal name).
  const std::string kCaseFile = "a case file (TOML)";
  const std::string kRunDir = "a run directory holding snapshots.pvd, or its snapshots.pvd";
  const std::string kSnapshot = "a snapshot .vtu";
  try {
    if (*run) {
      if (const std::string e = run_argument_error(ro, bool(*run->get_option("--restart")), max_wall); !e.empty()) {
        if (Communicator::world().root()) std::fprintf(stderr, "pfsph: error: %s\n", e.c_str());
        return 2;
      }
      if (!max_wall.empty()) ro.max_wall_seconds = parse_duration(max_wall);
      return run_case(ro);
    }
    if (*check) require_path("", check_path, PathKind::file, kCaseFile);
    if (*export_cmd) {
      // (a case file or a snapshot: by the extension, either when it says neither)
      const std::string ext = fs::path(eo.case_path).extension().string();
      require_path("", eo.case_path, PathKind::file,
                   is_snapshot_path(eo.case_path) ? kSnapshot
                   : ext == ".toml"               ? kCaseFile
                                                  : kCaseFile + ", or " + kSnapshot + " of a run");
      if (!eo.snapshot_case.empty()) require_path("--case", eo.snapshot_case, PathKind::file, kCaseFile);
    }
    if (*ca) require_path("", snap, PathKind::any, kSnapshot + ", or " + kRunDir);
    if (*dp) require_path("", snap, PathKind::any, kSnapshot + ", or " + kRunDir);
    if (*vb) require_path("", bc.snapshot, PathKind::file, kSnapshot);
    if (*ws) require_path("", wc.input, PathKind::any, kSnapshot + ", or " + kRunDir);
    if (*fr) require_path("", fc.run, PathKind::any, kRunDir);
    if (*sl) require_path("", sc.run, PathKind::any, kRunDir);
    if (*inf) require_path("", ic.run, PathKind::any, kRunDir);
    if (*hp) require_path("", hc.run, PathKind::any, kRunDir);
    if (*ro_cmd)
      require_path("", rc.file, PathKind::file, "a particle file: .csv, .xyz or LAMMPS .data, as pfsph export writes");
    // An analyze output "-" is standard output: the text summary goes to stderr instead, so
    // that stdout holds only that output (docs/analysis.md, "Outputs for scripts").
    for (CLI::App* sub : analyze->get_subcommands([](CLI::App*) { return true; }))
      if (sub->parsed())
        for (const char* name : kAnalyzeOutputs)
          if (CLI::Option* opt = sub->get_option_no_throw(name); opt && is_stdout_name(opt->as<std::string>()))
            summary_to_stderr();
    if (*check) {
      if (check_json != "-") cli::check_outputs({{"--json", check_json}}, {{"case file", check_path}});
      return check_case(check_path, check_over, check_threads, check_ranks, check_json);
    }
    if (*export_cmd) return is_snapshot_path(eo.case_path) ? export_snapshot(eo) : export_case(eo);
    if (*ca) {
      if (fs::is_directory(snap) || fs::path(snap).extension() == ".pvd") {
        cas.run = snap;
        cas.case_path = case_file;
        cas.surface_y = surface_y;
        cas.surface_given = sy->count() > 0;
        cas.json = json_out;
        cas.csv = csv_out;
        return analyze_contact_angle_series(cas);
      }
      if (std::isfinite(cas.t_from) || std::isfinite(cas.t_to))
        throw std::runtime_error("analyze contact-angle: --from and --to need a run directory, not a snapshot");
      return analyze_contact_angle(snap, case_file, surface_y, sy->count() > 0, json_out, csv_out);
    }
    if (*dp) {
      if (fs::is_directory(snap) || fs::path(snap).extension() == ".pvd") {
        dps.run = snap;
        dps.case_path = case_file;
        dps.fraction = fraction;
        dps.core_radius = core_radius;
        dps.json = json_out;
        dps.csv = csv_out;
        return analyze_droplet_pressure_series(dps);
      }
      if (std::isfinite(dps.t_from) || std::isfinite(dps.t_to))
        throw std::runtime_error("analyze droplet-pressure: --from and --to need a run directory, not a snapshot");
      return analyze_droplet_pressure(snap, case_file, fraction, core_radius, json_out, csv_out);
    }
  if (*fr) {
      fc.flow_given = fr_flow->count() > 0;
      return analyze_front(fc);
    }
    if (*sl) return analyze_sliding_cli(sc);
    if (*ro_cmd) return analyze_roughness_cli(rc);
    if (*inf) return analyze_infiltration_cli(ic);
    if (*hp) return analyze_head_profile_cli(hc);
    if (*vb) return analyze_velocity_bands(bc);
    if (*ws) {
      if (fs::is_directory(wc.input) || fs::path(wc.input).extension() == ".pvd") return analyze_wetting_state_series(wc);
      if (std::isfinite(wc.t_from) || std::isfinite(wc.t_to))
        throw std::runtime_error("analyze wetting-state: --from and --to need a run directory, not a snapshot");
      return analyze_wetting_state(wc);
    }
  } catch (const OutputWriteError& e) {  // (an analyze output not written: exit 5, as pfsph run's)
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 5;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 2;
  }
  return 0;
}

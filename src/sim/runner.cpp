#include "sim/runner.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <sched.h>
#include <unistd.h>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <limits>
#include <optional>
#include <sstream>
#include <tuple>

#include "core/warning_log.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/case_record.hpp"
#include "io/checkpoint.hpp"
#include "io/run_files.hpp"
#include "io/run_overrides.hpp"
#include "io/series_csv.hpp"
#include "io/vtk.hpp"
#include "pfsph_version.hpp"
#include "sim/inflow_outflow.hpp"
#include "sim/resource_use.hpp"
#include "sim/run_directory.hpp"
#include "sim/simulation.hpp"
#include "sim/start_gate.hpp"

namespace fs = std::filesystem;

namespace pfsph {

namespace {

std::atomic<int> g_signal{0};
// Installed at run_case's start: a signal while a new run's case is built stops it once
// built, at step 0, with a checkpoint, run.json "interrupted" and exit 4, as one during the
// run does; a restart reading its checkpoint stops before its first step, the run as it was;
// a --force run puts the earlier run back and ends by the signal. Until then the first
// signal only says so, and a second one ends the process at once (the default action), for a
// build of minutes.
std::atomic<bool> g_starting{false};
std::atomic<bool> g_root{true};  // (the rank that prints: under mpirun every rank gets the signal)
extern "C" void on_signal(int s) {
  if (g_signal.exchange(s) != 0 && g_starting.load()) {
    std::signal(s, SIG_DFL);
    std::raise(s);
    return;
  }
  if (g_starting.load() && g_root.load()) {
    static const char kSaid[] =
        "pfsph: signal received while the run starts: it stops once the case is built, before its first "
        "step (a second signal stops it at once)\n";
    [[maybe_unused]] const ssize_t n = write(2, kSaid, sizeof kSaid - 1);  // (async-signal-safe, unlike stdio)
  }
}
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGXCPU, SIGUSR1, SIGUSR2};
void install_stop_signals() {
  // (SIGHUP: the terminal or ssh session closed; SIGXCPU: a batch system's CPU-time limit;
  // SIGUSR1/SIGUSR2: a batch system's warning before the limit, as Slurm's --signal=USR1@T,
  // whose default action would end the run without a checkpoint)
  for (int s : kStopSignals) std::signal(s, on_signal);
}
// A start that ends before the run loop (bad input: exit 2) gives the signals their default
// action back: past that point the handler would only note them.
struct StartSignals {
  ~StartSignals() {
    if (!g_starting.exchange(false)) return;
    for (int s : kStopSignals) std::signal(s, SIG_DFL);
  }
};

const char* signal_name(int s) {
  switch (s) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    case SIGXCPU: return "SIGXCPU";
    case SIGUSR1: return "SIGUSR1";
    case SIGUSR2: return "SIGUSR2";
    default: return "a signal";
  }
}

// A wall-clock time as UTC ISO 8601 with milliseconds ("2026-12-25T12:06:57.123Z").
std::string utc_iso8601(std::chrono::system_clock::time_point t) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
  const std::time_t seconds = std::time_t(ms / 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03d}Z", text, int(ms % 1000));
}

// This machine's name (run.json's host); "" if the system gives none.
std::string host_name() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "";
  return name;
}

// How often at most the run refreshes run.json's step, time and updated_at at a series row
// between checkpoints (each checkpoint writes the whole record): a run with a long
// output.checkpoint_every still shows it is alive, at the cost of one small file write.
constexpr double kRecordRefreshSeconds = 30.0;

const std::vector<std::string> kSeriesColumns = {
    "time", "step", "dt", "n_fluid", "n_solid", "kinetic_energy", "max_density_deviation",
    "total_mass", "momentum_x", "momentum_y", "momentum_z", "max_speed", "wall_corrections",
    // Inflow/outflow totals since t = 0 (sources, sinks, escape = "remove"); volumes in m^3,
    // V0 = dx^3 per particle. The outflow series is removed_volume against time.
    "n_injected", "injected_volume", "requested_volume", "n_removed", "removed_volume", "escaped",
    // Water balance (spec §4, Eq. 6.17), m^3: V0 sum Theta_f, V0 sum W (porous), net inflow
    // through constant-head particles, the relative drift of the balance, and the carried
    // remainder (pooled water of desaturated fluid particles, less than one particle's).
    // (New columns go at the end: a run begun by an older version keeps its header.)
    "water_fluid", "water_matrix", "water_boundary_in", "water_removed", "water_drift",
    "water_carried",
    // The inlet buffers' water not yet released (mode = "buffer"), m^3: counted in
    // water_fluid, not in injected_volume.
    "buffered_volume"};

// The columns of a case's series.csv: kSeriesColumns, then water_boundary_in.<body> for
// each boundary body (fixed_head, free_drainage) in file order (its share of
// water_boundary_in, m^3).
std::vector<std::string> series_columns(const CaseConfig& cfg) {
  std::vector<std::string> columns = kSeriesColumns;
  std::vector<std::pair<int, std::string>> held;
  for (const BodySpec& b : cfg.bodies)
    if (b.water.held_group >= 0) held.emplace_back(b.water.held_group, "water_boundary_in." + b.name);
  std::sort(held.begin(), held.end());
  for (auto& h : held) columns.push_back(std::move(h.second));
  // [[matrix_source]] terms (only then): the water they gave the matrix (< 0: took) and
  // requested since t = 0, m^3, then each one's given water, in file order.
  if (!cfg.matrix_sources.empty()) {
    columns.push_back("water_source_in");
    columns.push_back("water_source_requested");
    for (const auto& m : cfg.matrix_sources) columns.push_back("water_source_in." + m.name);
  }
  return columns;
}

std::vector<double> series_row(const Simulation& sim) {
  const Diagnostics d = sim.diagnostics();
  const InflowOutflow& f = sim.flows();
  const double v0 = f.particle_volume();
  const WaterBalance w = sim.water_balance();
  double buffered = 0;
  for (const auto& r : f.source_reports(sim.time())) buffered += r.buffered_volume;
  std::vector<double> row = {
      sim.time(), double(sim.step_count()), sim.dt(), double(d.n_fluid), double(d.n_solid),
      d.kinetic_energy, d.max_density_deviation, d.total_mass, d.momentum[0], d.momentum[1],
      d.momentum[2], d.max_speed, double(sim.wall_corrections()),
      double(f.n_injected()), double(f.n_injected()) * v0, f.requested_volume(sim.time()),
      double(f.n_removed()), double(f.n_removed()) * v0, double(f.escaped()),
      w.fluid, w.matrix, w.boundary_in, w.removed, w.drift(), w.remainder, buffered};
  row.insert(row.end(), w.boundary_in_by_body.begin(), w.boundary_in_by_body.end());
  if (!w.source_in_by_source.empty()) {
    double requested = 0;
    for (const double v : w.source_requested_by_source) requested += v;
    row.push_back(w.source_in);
    row.push_back(requested);
    row.insert(row.end(), w.source_in_by_source.begin(), w.source_in_by_source.end());
  }
  return row;
}

// Per-particle water fields of every snapshot (spec §4): theta (Theta_f, or the porous
// Theta(psi) <= Theta_s), psi (m), saturation (Theta_f, or Se), storage (the state W).
std::vector<SnapshotField> water_fields(const Simulation& sim, const Particles& particles) {
  Simulation::WaterFields w = sim.water_fields_of(particles);
  std::vector<SnapshotField> f = {{"theta", 1, std::move(w.theta)},
                                  {"psi", 1, std::move(w.psi)},
                                  {"saturation", 1, std::move(w.saturation)},
                                  {"storage", 1, std::move(w.storage)}};
  // (a case with a held-head body: which particles hold their head, 1, so that analyses
  // can leave the boundary out)
  if (!w.held.empty()) f.push_back({"head_fixed", 1, std::move(w.held)});
  return f;
}

nlohmann::json restart_fixed_part(const CaseConfig& cfg);

// The key of a checkpoint's record (extra_json) that marks it as written at the end of a
// finished run; not a case value, so left out of the restart's comparison with the case.
constexpr const char* kFinishedKey = "checkpoint.written_at_the_end";
// The key of the record's whole case (case_record, since session 31): a restart judges the
// run's case files by it, not only by restart_fixed_part.
constexpr const char* kCaseKey = "checkpoint.case";
constexpr const char* kCaseFormatKey = "checkpoint.case_format";  // (kCaseRecordFormat)

// Refuses a restart whose case files (DIR/case.toml with DIR/overrides.txt) no longer give the
// case the checkpoint was written with (`recorded`, at simulated time t): an edit of the run's
// case would re-label its history (run.json, and the analyses of its earlier snapshots, would
// take the new value for the whole run), where a restart's --set is recorded from its time on.
// The overrides in force at t: those up to the restart marker before t, or up to one at t (a
// restart at t that wrote this checkpoint, e.g. stopped by an output that failed).
void check_case_unedited(const std::string& dir, const nlohmann::json& recorded, double t, bool strict) {
  const std::vector<OverrideSegment> segments = read_override_segments(dir + "/overrides.txt", false);
  std::optional<nlohmann::json> loaded;
  for (const bool at_t : {false, true}) {
    const std::vector<std::string>* lines = &segments.front().lines;
    for (const auto& s : segments)
      if (at_t ? s.t_after <= t : s.t_after < t) lines = &s.lines;
    nlohmann::json now;
    try {
      now = case_record(load_case(dir + "/case.toml", *lines));
    } catch (const CaseError&) {
      continue;  // (no longer loads as it was: the restart's own load judges it)
    }
    if (first_difference(recorded, now, strict).empty()) return;
    if (!loaded) loaded = now;
  }
  if (!loaded) return;
  const std::string key = first_difference(recorded, *loaded, strict);
  auto shown = [&](const nlohmann::json& r) { return r.contains(key) ? r[key].dump() : std::string("not set"); };
  throw CaseError(fmt::format(
      "{0}/case.toml (with {0}/overrides.txt): '{1}' is {2}, but the run that wrote the checkpoint "
      "(t = {3:.6g} s) had {4}: the run's case was edited since (or checkpoint.bin is another run's), "
      "which would re-label its history (run.json and the analyses of its earlier snapshots would take "
      "the new value for the whole run); restore the file (or the run's own checkpoint){5}",
      dir, key, shown(*loaded), t, shown(recorded),
      loaded->contains(key)
          ? fmt::format(" first; then a change is the restart's, which overrides.txt records from this time on: "
                        "pfsph run --restart {} --set {}={}",
                        dir, key, shown(*loaded))
          : std::string(" (a key taken away cannot be a restart's --set; a --set of another value can)")));
}

// The key of an overrides line ("key = value": "key").
std::string override_key(const std::string& line) {
  std::string key = line.substr(0, line.find('='));
  key.erase(0, key.find_first_not_of(" \t"));
  key.erase(key.find_last_not_of(" \t") + 1);
  return key;
}
// Whether a --set of `key` replaces an earlier one of `older`: the same key, or one below it
// (`output={...}` replaces output.checkpoint_every too).
bool override_replaces(const std::string& key, const std::string& older) {
  return older == key || older.starts_with(key + ".");
}

// What each snapshot (and interrupted_state.vtu, unstable_state.vtu) says of where it came
// from, in its FieldData (docs/output.md, "Snapshots"): the pfsph version, the case's name and
// the fingerprint of the run's case.toml, the case file as given, byte for byte (FNV-1a 64, 16
// hex digits; the --set values are in overrides.txt). Nothing of the directory: a run's
// snapshots are the same files wherever it ran (its restarts', another directory's).
std::vector<SnapshotLabel> snapshot_labels(const CaseConfig& cfg, const std::string& out) {
  std::string name = cfg.name;
  std::replace(name.begin(), name.end(), '\0', '?');  // (a TOML "\u0000": a label holds no NUL)
  std::vector<SnapshotLabel> labels = {{"PFSPH_VERSION", PFSPH_VERSION}, {"CASE_NAME", name}};
  std::error_code ec;
  if (fs::is_regular_file(out + "/case.toml", ec))
    labels.push_back({"CASE_FINGERPRINT", fingerprint(read_file(out + "/case.toml"))});
  return labels;
}

// overrides.txt (`path`, of the case file `case_path`) once a restart at (time, step) has added
// its --set values `added`, so that each leg's part says exactly what it ran with: below a
// marker at this time, or below the last one when that is at this time (a retry from the same
// checkpoint: the values below it are the failed leg's, and a value of the same key, or of a
// table above it, replaces its line). A line that changes nothing in force (the same value
// again, as a script that gives one restart command leg after leg has it) is left out; with no
// value left below it, so is the marker.
std::string overrides_after_restart(const std::string& path, const std::string& case_path, double time,
                                    std::uint64_t step, const std::vector<std::string>& added) {
  const std::vector<OverrideSegment> segments = read_override_segments(path, false);
  const bool same_time = segments.size() >= 2 && segments.back().t_after == time;
  // The file as lines: `head` up to the marker at this time, `below` after it.
  std::vector<std::string> head, below;
  {
    std::istringstream in(read_file_or_empty(path));
    for (std::string line; std::getline(in, line);) head.push_back(line);
  }
  if (same_time) {
    std::size_t marker = head.size();
    while (!is_restart_marker(head[--marker])) {}
    below.assign(head.begin() + long(marker) + 1, head.end());
    head.resize(marker);  // (the marker goes back above `below` if a value stays)
  }
  auto is_value = [](const std::string& l) {
    const std::size_t first = l.find_first_not_of(" \t");
    return first != std::string::npos && l[first] != '#';
  };
  for (const std::string& o : added) {
    const std::string key = override_key(o);
    std::erase_if(below, [&](const std::string& l) { return is_value(l) && override_replaces(key, override_key(l)); });
    below.push_back(o);
  }
  // (what the case is with the lines of `below` on top of those in force before the marker;
  // none when it does not load: every line is then kept)
  const std::vector<std::string>& before = same_time ? segments[segments.size() - 2].lines : segments.back().lines;
  auto case_with = [&](const std::vector<std::string>& lines) -> std::optional<nlohmann::json> {
    std::vector<std::string> all = before;
    for (const std::string& l : lines)
      if (is_value(l)) all.push_back(l);
    try {
      return case_to_json(load_case(case_path, all));
    } catch (const std::exception&) {
      return std::nullopt;
    }
  };
  if (const std::optional<nlohmann::json> whole = case_with(below))
    for (std::size_t i = below.size(); i-- > 0;) {
      if (!is_value(below[i])) continue;
      std::vector<std::string> without = below;
      without.erase(without.begin() + long(i));
      if (case_with(without) == whole) below = std::move(without);
    }
  if (std::any_of(below.begin(), below.end(), is_value)) head.push_back(restart_marker_line(time, step));
  std::string text;
  for (const auto& lines : {head, below})
    for (const std::string& l : lines) text += l + "\n";
  return text;
}

class Run {
 public:
  Run(const RunOptions& opt, CaseConfig cfg, std::string out)
      : opt_(opt), cfg_(std::move(cfg)), out_(std::move(out)), started_at_(wall_clock_at(opt.start)) {}
  // A restart: the wall seconds and the number of processes (legs) of the run before it, as
  // its run.json gave them; this process's record adds its own (wall_seconds_total, legs).
  void earlier_legs(double wall_seconds, std::uint64_t legs) {
    earlier_wall_seconds_ = wall_seconds;
    earlier_legs_ = legs;
  }
  // The restart read checkpoint.prev.bin because checkpoint.bin failed its check.
  void restarted_from_fallback() { from_fallback_ = true; }
  // Whether the checkpoint restarted from was written at the end of a finished run (its
  // off-grid end row belongs to the series), as the checkpoint records it, and run.json's
  // status before the restart (previous_status, the root's on every rank).
  void restarted_from_finished(bool finished, std::string previous_status) {
    from_finished_ = finished;
    previous_status_ = std::move(previous_status);
  }
  // output.series_every of the run before this restart's --set values (the rows' interval).
  void series_every_before(std::uint64_t every) { series_every_before_ = every; }
  // What the root does when opening the outputs refuses the start (a restart's snapshot list
  // or series.csv that are not the run's, a snapshots/ that cannot be made), before the
  // error goes on: run_case puts the directory back (the lock file it made removed).
  void on_start_refused(std::function<void()> undo) { on_start_refused_ = std::move(undo); }

  // On several ranks every rank runs this loop in step (the simulation's collectives); the
  // root alone writes files and prints.
  int execute(std::unique_ptr<Simulation> sim, bool restarted) {
    take_up(std::move(sim));
    // The outputs due now: a new run's first; at a restart those due at its step and missing.
    Start start;
    start.series_due = start.snapshot_due = !restarted;
    if (root_) {
      try {
        start.error = open_outputs(restarted);  // (series.csv could not be started: a new run stops below)
      } catch (...) {
        if (on_start_refused_) on_start_refused_();
        throw;
      }
    }
    if (restarted) resume_outputs(start);
    else next_snapshot_ = cfg_.snapshot_every;
    write_due_outputs(start);
    if (restarted) judge_restart_at_end(start);
    // A restart's --set values join overrides.txt only now that the checkpoint, the case and
    // the outputs have been read: a restart that fails leaves the run as it was.
    if (restarted && !opt_.overrides.empty() && !start.nothing_to_run) record_restart_overrides(start.error);
    if (restarted && root_ && start.error.empty()) remove_continued_states();
    if (from_fallback_ && root_) set_aside_damaged_checkpoint();
    if (start.error.empty() && !start.keep_record) write_running_record(start.error);
    // (on ranks: run.json is there before any rank can meet an error and mark it failed)
    if (sim_->comm().parallel()) sim_->comm().barrier();
    const bool tty = isatty(STDERR_FILENO) && !opt_.quiet;
    const std::uint64_t step0 = sim_->step_count();
    Outcome end;
    if (!start.error.empty()) {
      end.status = "failed";
      end.reason = start.error;
      end.code = 5;
    }
    if (restarted) say_nothing_to_run();
    step_loop(tty, step0, end);
    if (tty) std::fputs("\n", stderr);
    write_end_outputs(step0, end);
    report_stop(end);
    gather_end_warnings(end.code);
    write_end_record(start, end);
    return end.code;
  }

 private:
  // What execute's start found: the outputs due at the first step, an output that failed
  // (exit 5, the loop does not run), and whether a restart of a finished run at its end has
  // nothing to run (and keeps run.json's record of the run).
  struct Start {
    bool series_due = false, snapshot_due = false;
    std::string error;
    bool nothing_to_run = false, keep_record = false;
  };
  // How the run ended: run.json's status and reason, and the exit code.
  struct Outcome {
    std::string status = "finished", reason;
    int code = 0;
  };

  // Takes the simulation over from run_case: every phase below works on sim_ and knows its rank.
  void take_up(std::unique_ptr<Simulation> sim) {
    sim_ = std::move(sim);
    rebuilds_at_start_ = sim_->rebuilds();  // (a restart's count goes on from the checkpoint's)
    root_ = sim_->comm().root();
    // (from here a signal stops the run after a step, one during the start at step 0: the
    // first outputs are not cut short; the handlers are run_case's, SIGPIPE is ignored)
    g_starting.store(false);
    if (!root_) opt_.quiet = true;
    if (root_) labels_ = snapshot_labels(cfg_, out_);
  }

  // The root opens the outputs (snapshots/, snapshots.pvd, series.csv), a restart's after
  // checking that they are the run's; returns why series.csv could not be started ("" if it
  // could), which stops a new run as any output that fails does. A restart refused here
  // leaves the directory as it was (a snapshots/ made for it removed again).
  std::string open_outputs(bool restarted) {
    std::error_code dir_error;
    const bool made = fs::create_directories(out_ + "/snapshots", dir_error);
    if (dir_error)
      throw std::runtime_error(fmt::format("cannot create the snapshot folder '{}/snapshots': {}", out_,
                                           dir_error.message()));
    try {
      return open_files(restarted);
    } catch (...) {
      std::error_code ec;
      if (made) fs::remove(out_ + "/snapshots", ec);
      throw;
    }
  }
  // (open_outputs' part once snapshots/ is there)
  std::string open_files(bool restarted) {
    const auto& c = cfg_;
    // (the snapshot list read first: a damaged one stops the restart before series.csv is
    // rewritten)
    if (restarted && !fs::exists(out_ + "/snapshots.pvd")) {
      // Numbered from 0 again, the continued run would write over the snapshots there.
      std::size_t n_vtu = 0;
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(out_ + "/snapshots", ec))
        if (e.path().extension() == ".vtu") ++n_vtu;
      if (n_vtu > 0)
        throw CaseError(fmt::format("{}/snapshots.pvd is missing while snapshots/ holds {} snapshot{}: the "
                                    "restart would number its snapshots from 0 again, over them; restore "
                                    "snapshots.pvd, or move snapshots/ away",
                                    out_, n_vtu, n_vtu == 1 ? "" : "s"));
    }
    pvd_ = restarted && fs::exists(out_ + "/snapshots.pvd")
               ? std::make_unique<PvdCollection>(PvdCollection::load(out_ + "/snapshots.pvd"))
               : std::make_unique<PvdCollection>(out_ + "/snapshots.pvd");
    const std::vector<fs::path> abandoned = restarted ? check_snapshot_list() : std::vector<fs::path>();
    // The row an interruption wrote off the series_every grid is dropped: the continued
    // series is the uninterrupted run's. (A finished run extended keeps its end's row, as
    // it keeps its end's snapshot.)
    const std::uint64_t s = sim_->step_count();
    // (the grid the rows were written on is the interval before this restart's --set
    // values; a row on the new grid stays too)
    const std::uint64_t before = series_every_before_;
    const bool on_grid = s == 0 || (before && s % before == 0) || (c.series_every && s % c.series_every == 0);
    const bool drop = restarted && !on_grid && !from_finished_;
    try {
      series_ = std::make_unique<SeriesWriter>(out_ + "/series.csv", series_columns(c), restarted,
                                               drop ? s - 1 : s);
    } catch (const std::exception& e) {
      // (a restart that cannot rewrite it leaves the directory as it was: exit 2; a new
      // run stops as at any output that fails, below)
      if (restarted) throw;
      return output_failure(e);
    }
    set_aside_abandoned_snapshots(abandoned);  // (once nothing refuses the restart)
    return {};
  }

  // A restart takes up the outputs where the checkpoint left them: the snapshot list cut at
  // its time, warnings for damaged or missing rows, and (on every rank alike, so that the
  // ranks' loops stay in step) what is already written and what is due at its step.
  void resume_outputs(Start& start) {
    const auto& c = cfg_;
    // (what the root found in the output, on every rank: the ranks' loops stay in step)
    long long kept_step = -1;
    double last_snapshot_time = -1;
    std::size_t n_snapshots = 0;
    if (root_) {
      pvd_->truncate_after(sim_->time());
      try {  // (disk full, permissions: the run stops as at an output that fails, exit 5)
        pvd_->write();
      } catch (const std::exception& e) {
        if (start.error.empty()) start.error = output_failure(e);
      }
      kept_step = series_->last_kept_step();
      if (series_->damaged_rows() > 0)
        warn(fmt::format("{}/series.csv had {} damaged line{} (not rows of its columns): left out of it, kept in {}",
                         out_, series_->damaged_rows(), series_->damaged_rows() == 1 ? "" : "s",
                         series_->damaged_path()));
      // (rows lost before the restart: a cut or replaced file; the run goes on, and says so)
      // (only the restart step's own row missing: a run stopped there by an output that
      // failed, whose checkpoint holds that step; it is written below)
      const long long step = (long long)sim_->step_count();
      // (judged at the interval the rows were written at: a restart may change it)
      const long long every = (long long)series_every_before_;
      const long long expected = every ? step / every * every : -1;
      const bool only_this_row = expected == step && kept_step >= step - every;
      if (every && kept_step < expected && !only_this_row)
        warn(fmt::format("{}/series.csv {}, the checkpoint is at step {}: its rows {} missing (the file was cut, "
                         "replaced or removed) and stay missing",
                         out_, kept_step < 0 ? "holds no row" : fmt::format("ends at step {}", kept_step),
                         sim_->step_count(), kept_step < 0 ? "up to it are" : "in between are"));
      n_snapshots = pvd_->entries().size();
      if (n_snapshots) last_snapshot_time = pvd_->entries().back().first;
    }
    if (sim_->comm().parallel()) {
      // (as integers: a step count above 2^53 stays exact)
      struct {
        std::int64_t kept_step;
        std::uint64_t n_snapshots;
        double last_snapshot_time;
      } v{kept_step, n_snapshots, last_snapshot_time};
      const std::string bytes = sim_->comm().broadcast(std::string(reinterpret_cast<const char*>(&v), sizeof v));
      std::memcpy(&v, bytes.data(), sizeof v);
      kept_step = v.kept_step;
      n_snapshots = v.n_snapshots;
      last_snapshot_time = v.last_snapshot_time;
    }
    // The snapshot time the uninterrupted run waits for (the loop below computes the same).
    next_snapshot_ = next_snapshot_time();
    snapshot_index_ = n_snapshots;
    // Output already written at the restart step is not written again.
    if (kept_step == (long long)sim_->step_count()) series_last_step_ = sim_->step_count();
    if (n_snapshots > 0 && last_snapshot_time == sim_->time())
      last_snapshot_step_ = sim_->step_count();
    last_checkpoint_step_ = sim_->step_count();
    last_checkpoint_finished_ = from_finished_;
    // Output due at the restart step and missing: a run that stopped with exit 5 checkpointed
    // the step whose snapshot or series row failed; written now, the series goes on as the
    // uninterrupted run's. (A run stopped otherwise wrote them before its checkpoint.)
    const std::uint64_t s = sim_->step_count();
    // (series_every = 0: the first row, at step 0, is due too; a finished run's checkpoint:
    // its end row and end snapshot, the end's outputs, which an output that failed there
    // did not write)
    start.series_due = ((c.series_every && s % c.series_every == 0) || s == 0 || from_finished_) &&
                       kept_step < (long long)s;
    if (from_finished_ && (n_snapshots == 0 || last_snapshot_time != sim_->time())) {
      start.snapshot_due = true;
    } else if (c.snapshot_every > 0) {
      const double due = std::floor((sim_->time() + time_slack(c.snapshot_every)) / c.snapshot_every) * c.snapshot_every;
      start.snapshot_due = n_snapshots == 0 || last_snapshot_time + time_slack(c.snapshot_every) < due;
    } else {
      start.snapshot_due = n_snapshots == 0;  // (the first snapshot, of step 0)
    }
  }

  // Writes the outputs due at the first step (unless one already failed).
  void write_due_outputs(Start& start) {
    // (disk full, permissions) An output that fails here stops the run as one in the loop
    // does: exit 5, run.json "failed", a checkpoint of this step if it can be written.
    try {
      if (start.error.empty() && start.series_due) write_series();
      if (start.error.empty() && start.snapshot_due) write_snapshot();
    } catch (const std::exception& e) {
      start.error = output_failure(e);
    }
  }

  // Whether a restart is already at its end (no fluid left, or time.end / time.max_steps
  // reached), and for a finished run's restart there whether nothing is to run at all.
  void judge_restart_at_end(Start& start) {
    const auto& c = cfg_;
    // (a restart of a run that stopped with no fluid left stops again before its first step)
    if (sim_->step_count() > 0 && c.stop_when_no_fluid) out_of_fluid_ = sim_->out_of_fluid(c.t_end);
    // A restart of a finished run (run.json "finished", its checkpoint the end's) that is at
    // its end runs nothing: its --set values are not recorded (they took no effect), and
    // run.json keeps the record of the run (its wall time and rates), unless an output was
    // due or failed here. A restart that its own --set puts at its end (max_steps = the
    // checkpoint's step after an interruption) is recorded as before: those values end it.
    // (every rank alike: run.json's write is a collective)
    if (from_finished_ && (out_of_fluid_ || done())) {
      start.nothing_to_run = previous_status_ == "finished";
      start.keep_record = start.nothing_to_run && !start.series_due && !start.snapshot_due && start.error.empty();
    }
  }

  // Adds a restart's --set values to overrides.txt below a restart marker at its time
  // (overrides_after_restart), so that analyses of the earlier snapshots keep the values above
  // it; a write that fails stops the run before its first step (start_error).
  void record_restart_overrides(std::string& start_error) {
    sim_->comm().barrier();  // (every rank has read overrides.txt)
    if (root_) {
      try {
        // (the marker: analyses of the snapshots before it use the values above it)
        const std::string path = out_ + "/overrides.txt";
        const std::string ov =
            overrides_after_restart(path, out_ + "/case.toml", sim_->time(), sim_->step_count(), opt_.overrides);
        if (ov != read_file_or_empty(path)) write_file_atomic(path, ov);
      } catch (const std::exception& e) {
        // (the run stops before its first step: its --set values never took effect)
        if (start_error.empty())
          start_error = output_failure(e) + " (overrides.txt: this restart's --set values are not recorded; "
                                            "give them again when continuing)";
      }
    }
  }

  // Removes the state files of an earlier stop (the root, at a restart that starts well):
  // this run continues from that state, or meets the instability again.
  void remove_continued_states() const {
    std::error_code ec;
    fs::remove(out_ + "/interrupted_state.vtu", ec);  // (the state this run continues from)
    fs::remove(out_ + "/unstable_state.vtu", ec);     // (a stop this run goes past, or meets again)
  }

  // The root sets the damaged checkpoint.bin aside when the restart read checkpoint.prev.bin.
  void set_aside_damaged_checkpoint() const {
    // The damaged checkpoint.bin is set aside: the next checkpoint would otherwise rotate it
    // into checkpoint.prev.bin, over the good one this run continues from.
    std::error_code ec;
    fs::rename(out_ + "/checkpoint.bin", out_ + "/checkpoint.damaged.bin", ec);
    if (!ec && !opt_.quiet)
      std::fprintf(stderr, "pfsph: the damaged checkpoint.bin is kept as checkpoint.damaged.bin\n");
  }

  // run.json "running" before the first step (a collective); a write that fails: exit 5.
  void write_running_record(std::string& start_error) {
    try {
      write_run_json("running", "", std::nullopt);
    } catch (const std::exception& e) {
      start_error = output_failure(e);  // (exit 5; run.json is tried again at the end)
    }
  }

  // A restart that is already at its end says so (and how to go further) before its loop.
  void say_nothing_to_run() const {
    const auto& c = cfg_;
    if (out_of_fluid_ && !opt_.quiet)
      std::fprintf(stderr,
                   "pfsph: %s has no fluid left (t = %.6g s, step %llu; time.stop_when_no_fluid = true): "
                   "nothing to run; go further with --set time.stop_when_no_fluid=false\n",
                   out_.c_str(), sim_->time(), (unsigned long long)sim_->step_count());
    else if (done() && !opt_.quiet)
      std::fprintf(stderr,
                   "pfsph: %s is already at its end (t = %.6g s, step %llu; time.end = %.6g s, "
                   "time.max_steps = %llu): nothing to run; go further with --set time.end=... "
                   "or --set time.max_steps=...\n",
                   out_.c_str(), sim_->time(), (unsigned long long)sim_->step_count(), c.t_end,
                   (unsigned long long)c.max_steps);
  }

  // The step loop: steps with their outputs and progress until the run is done, or a signal,
  // --max-wall-time, a failed step, an instability or an output that fails stops it (`end`).
  void step_loop(bool tty, std::uint64_t step0, Outcome& end) {
    const auto t_start = Clock::now();
    auto last_print = Clock::now();
    double last_step_seconds = 0;  // (wall seconds of the last step: --max-wall-time)
    while (end.code == 0) {
      if (done()) break;
      if (stop_requested(step0, last_step_seconds, end)) break;
      if (!take_step(last_step_seconds, end)) break;
      if (!write_step_outputs(end)) break;
      const double since = seconds_since(last_print);
      if ((tty && since > 0.5) || (!opt_.quiet && !tty && since > 10.0)) {
        print_progress(tty, step0, t_start);
        last_print = Clock::now();
      }
    }
  }

  // Whether a signal or --max-wall-time stops the run before its next step (on every rank at
  // the same step); if so, `end` says why.
  bool stop_requested(std::uint64_t step0, double last_step_seconds, Outcome& end) {
    // --max-wall-time: stop before a step that would end past the limit (the last step's
    // wall time as its estimate).
    const double elapsed = seconds_since(opt_.start);
    const bool wall_out = opt_.max_wall_seconds > 0 && elapsed + last_step_seconds > opt_.max_wall_seconds;
    // (a signal, or the limit, may reach the ranks at different steps: they stop at the same
    // one; the flag rides above the signal numbers)
    constexpr int kWallFlag = 1024;
    int stop = g_signal.load() + (wall_out ? kWallFlag : 0);
    if (sim_->comm().parallel()) stop = int(sim_->comm().max(double(stop)));
    if (!stop) return false;
    const int sig = stop % kWallFlag;
    end.status = "interrupted";
    end.reason = sig ? fmt::format("signal {} ({})", sig, signal_name(sig))
                     : fmt::format("the wall-time limit of {:g} s (--max-wall-time): {:.4g} s had passed since "
                                   "the start and a step took {:.3g} s",
                                   opt_.max_wall_seconds, elapsed, last_step_seconds);
    end.code = 4;
    if (!sig && sim_->step_count() == step0) {
      // (its start alone took the time: a resubmitted job would never get further)
      end.status = "failed";
      end.reason = fmt::format("step {} (t = {:.6g} s): the wall-time limit of {:g} s (--max-wall-time) was "
                               "reached before this run's first step ({:.4g} s had passed since the start): "
                               "give a longer limit",
                               step0 + 1, sim_->time(), opt_.max_wall_seconds, elapsed);
      end.code = 2;
    } else if (!sig && root_) {
      std::fprintf(stderr, "pfsph: %s\n", end.reason.c_str());
    }
    return true;
  }

  // One step, timed (its wall seconds in `seconds`), and the health check after it; false
  // when the step failed or left the state unstable (`end` says why).
  bool take_step(double& seconds, Outcome& end) {
    const auto ts = Clock::now();
    particle_steps_ += sim_->total_particles();  // (sources and sinks change it)
    const std::uint64_t step_before = sim_->step_count();
    const double time_before = sim_->time();
    try {
      sim_->step();
    } catch (const std::exception& e) {
      // (a source that finds no room, memory run out) The step is half done: like an
      // unstable one it joins no output; run.json says why. On several ranks one rank
      // alone may meet it, and run_case ends them all.
      if (sim_->comm().parallel()) {
        // The other ranks may wait in a collective this one never reaches: run_case ends
        // them all. The record says why first (run.json as written at the start, edited
        // here without any collective; each failing rank writes the same).
        mark_run_failed(fmt::format("step {} (from t = {:.6g} s) on rank {}: {}", step_before + 1, time_before,
                                    sim_->comm().rank(), e.what()));
        throw;
      }
      end.status = "failed";
      end.reason = dynamic_cast<const std::bad_alloc*>(&e)
                       ? std::string("out of memory (the particles or an inflow need more memory than this "
                                     "machine gives; `pfsph check` estimates it)")
                       : std::string(e.what());
      end.reason = fmt::format("step {} (from t = {:.6g} s): {}", step_before + 1, time_before, end.reason);
      end.code = 2;
      return false;
    }
    seconds = seconds_since(ts);
    step_seconds_ += seconds;
    ++steps_timed_;
    const Health hl = sim_->check_health();
    if (!hl.ok) {
      end.status = "unstable";
      end.reason = hl.reason;
      end.code = 3;
      return false;
    }
    return true;
  }

  // The outputs due after a step (series row, snapshot, checkpoint); false when one could
  // not be written (`end`: exit 5).
  bool write_step_outputs(Outcome& end) {
    const auto& c = cfg_;
    if (c.stop_when_no_fluid) out_of_fluid_ = sim_->out_of_fluid(c.t_end);  // (done() reads it)
    const std::uint64_t s = sim_->step_count();
    try {
      if (c.series_every && s % c.series_every == 0) {
        write_series();
        refresh_running_record();
      }
      if (c.snapshot_every > 0 && sim_->time() + time_slack(c.snapshot_every) >= next_snapshot_) {
        write_snapshot();
        next_snapshot_ = next_snapshot_time();
      }
      // (on the run's last step the checkpoint is the end's: an extension keeps its end row)
      if (c.checkpoint_every && s % c.checkpoint_every == 0) {
        write_checkpoint(/*finished=*/done());
        // run.json "running" at the checkpoint's step (a collective): a run killed later
        // (SIGKILL, out of memory, a node lost) leaves a record of where it got to, and
        // updated_at says when
        write_run_json("running", "", std::nullopt);
      }
    } catch (const std::exception& e) {
      end.status = "failed";
      end.reason = output_failure(e);
      end.code = 5;
      return false;
    }
    return true;
  }

  // The outputs of the run's last step, for a run that finished or was interrupted: its series
  // row, its snapshot (interrupted: interrupted_state.vtu instead) and its checkpoint.
  void write_end_outputs(std::uint64_t step0, Outcome& end) {
    if (end.code == 0 && out_of_fluid_) {
      end.reason = "no fluid particle left (time.stop_when_no_fluid = true)";
      if (!opt_.quiet && sim_->step_count() > step0)  // (a restart that took no step said so above)
        std::fprintf(stderr, "pfsph: no fluid particle left at t = %.6g s, step %llu, and no source will add one: "
                     "the run ends (time.stop_when_no_fluid = true)\n",
                     sim_->time(), (unsigned long long)sim_->step_count());
    }
    if (end.code == 0 || end.code == 4) {
      try {
        if (series_last_step_ != sim_->step_count()) write_series();
        if (end.code == 4) {
          // The state at the interruption goes to a file of its own, not into the snapshot
          // series: a restarted run's snapshots are the uninterrupted run's, file for file.
          if (last_snapshot_step_ != sim_->step_count())
            write_vtu(out_ + "/interrupted_state.vtu", sim_->particles(), sim_->time(), sim_->step_count(),
                      water_fields(*sim_, sim_->particles()), {}, sim_->comm(), labels_);  // (collective)
        } else if (last_snapshot_step_ != sim_->step_count()) {
          write_snapshot();
        }
        // (a finished run's checkpoint says so: an extension keeps its end row, see from_finished_)
        if (last_checkpoint_step_ != sim_->step_count() || (end.code == 0 && !last_checkpoint_finished_))
          write_checkpoint(/*finished=*/end.code == 0);
        if (end.code == 4 && root_)
          std::fprintf(stderr, "pfsph: interrupted at t = %.6g s; continue with: %s\n", sim_->time(),
                       restart_command().c_str());
      } catch (const std::exception& e) {
        // (at the end as in the loop: exit 5, and a checkpoint if it can be written)
        end.status = "failed";
        end.reason = output_failure(e);
        end.code = 5;
      }
    }
  }

  // The command that continues the run, as the user would type it (mpirun on several ranks,
  // which may be another number of them).
  std::string restart_command() const {
    const int n = sim_->comm().size();
    // (with this run's threads, per rank, which a restart would otherwise choose anew: the
    // continuation is bit for bit the uninterrupted run's at the same thread count only)
    return n > 1 ? fmt::format("mpirun -np {} pfsph run --restart {} --threads {} (or on another number of ranks)",
                               n, out_, omp_get_max_threads())
                 : fmt::format("pfsph run --restart {} --threads {}", out_, omp_get_max_threads());
  }

  // A run that stopped unstable (3), in a failed step (2) or at an output that failed (5):
  // the last good output is kept (the state of an output failure checkpointed), and said.
  void report_stop(const Outcome& end) {
    const std::string& reason = end.reason;
    if (end.code == 3) {
      // Keep the last good output: no checkpoint or snapshot of the broken state joins the
      // series; the broken state goes to a separate file for inspection.
      std::string state_file = "state at the failure: unstable_state.vtu";
      try {
        write_vtu(out_ + "/unstable_state.vtu", sim_->particles(), sim_->time(), sim_->step_count(),
                  water_fields(*sim_, sim_->particles()), {}, sim_->comm(), labels_);  // (collective)
      } catch (const std::exception& e) {
        state_file = fmt::format("the state at the failure could not be written: {}", e.what());
      }
      if (root_) {
        std::fprintf(stderr, "pfsph: run stopped at t = %.6g s, step %llu: %s\n", sim_->time(),
                     (unsigned long long)sim_->step_count(), reason.c_str());
        std::fprintf(stderr, "pfsph: last good output kept in %s (%s)\n", out_.c_str(), state_file.c_str());
      }
    } else if (end.code == 2) {
      const std::string kept = last_checkpoint_step_ == ~0ull
                                   ? std::string("no checkpoint was written before it")
                                   : fmt::format("checkpoint.bin holds step {}", last_checkpoint_step_);
      // (on several ranks only a stop every rank makes comes here, the start's wall-time
      // limit: a failed step ends the ranks from run_case)
      if (root_) {
        std::fprintf(stderr, "pfsph: run stopped in %s\n", reason.c_str());
        std::fprintf(stderr, "pfsph: last good output kept in %s (%s)\n", out_.c_str(), kept.c_str());
      }
    } else if (end.code == 5) {
      // The state of this step is good: a checkpoint of it loses nothing, if it can be written.
      std::string saved;
      try {
        // (at the run's last step the checkpoint is the end's: a restart writes the end's
        // outputs that failed, and an extension keeps them)
        if (last_checkpoint_step_ != sim_->step_count()) write_checkpoint(/*finished=*/done());
        saved = fmt::format("checkpoint.bin holds step {}", sim_->step_count());
      } catch (const std::exception&) {
        saved = last_checkpoint_step_ == ~0ull ? std::string("no checkpoint could be written")
                                               : fmt::format("the last checkpoint written (step {}) is kept",
                                                             last_checkpoint_step_);
      }
      std::fprintf(stderr, "pfsph: run stopped at t = %.6g s, step %llu: %s\n", sim_->time(),
                   (unsigned long long)sim_->step_count(), reason.c_str());
      if (last_checkpoint_step_ == ~0ull)
        std::fprintf(stderr, "pfsph: %s; free space (or fix the permissions), then start it again: "
                     "pfsph run CASE.toml --out %s --force (with the --set values of %s/overrides.txt)\n",
                     saved.c_str(), out_.c_str(), out_.c_str());
      else
        std::fprintf(stderr, "pfsph: %s; free space (or fix the permissions), then continue with: %s\n",
                     saved.c_str(), restart_command().c_str());
    }
  }

  // What the run found, for the end's warnings (end_warnings_: printed and in run.json):
  // superseded snapshots set aside (a finished run), inflow shortfalls, escapes, exfiltration.
  void gather_end_warnings(int code) {
    // A finished restart that ended before an earlier part of the run had got (restarted from
    // an older checkpoint, an earlier time.end) leaves that part's later snapshots behind: not
    // in the list, but in the folder, where ParaView's file-series grouping and a later
    // extension (which refuses unlisted snapshots of a passed time) would meet them. They go
    // to snapshots/superseded/, kept.
    if (code == 0 && root_) {
      try {
        const std::size_t moved = set_aside_superseded_snapshots();
        if (moved > 0)
          end_warnings_.push_back(fmt::format(
              "{} snapshot file{} of an earlier part of the run, after this run's end and not in snapshots.pvd, "
              "moved to {}/snapshots/superseded/",
              moved, moved == 1 ? "" : "s", out_));
      } catch (const std::exception& e) {
        end_warnings_.push_back(fmt::format("snapshots of an earlier part of the run could not be set aside: {}", e.what()));
      }
    }
    // What the run found (warnings, not progress: printed with --quiet too, and in run.json).
    for (const auto& r : sim_->flows().source_reports(sim_->time()))
      if (r.shortfall_steps > 0) {
        // (whole drops: a source always trails Q t by less than a batch; one that did no
        // more than that by the end caught up after its short steps)
        const double deficit = r.requested_volume - r.injected_volume;
        const std::string how =
            deficit < r.batch_volume * (1.0 - 1e-9)
                ? fmt::format("it caught up later: injected {:.6g} of {:.6g} m^3 requested by the end{}",
                              r.injected_volume, r.requested_volume,
                              deficit > 1e-9 * r.requested_volume
                                  ? fmt::format(" (the {:.3g} m^3 left is less than one batch of {:.3g} m^3, not yet "
                                                "due: a source places whole batches)",
                                                deficit, r.batch_volume)
                                  : std::string())
                : fmt::format("injected {:.6g} of {:.6g} m^3 requested, {:.3g} % short", r.injected_volume,
                              r.requested_volume, 100.0 * deficit / r.requested_volume);
        end_warnings_.push_back(fmt::format("inflow '{}' found too few free sites on {} step{}: {} (see run.json)",
                                            r.name, r.shortfall_steps, r.shortfall_steps == 1 ? "" : "s", how));
      }
    // (escape = "remove" keeps a run going past particles thrown out; how many is said,
    // since a run that became unstable can lose most of its water this way)
    if (const std::uint64_t escaped = sim_->flows().escaped(); escaped > 0)
      end_warnings_.push_back(fmt::format("{} fluid particles left the domain through a closed side and were removed "
                                          "(domain.escape = \"remove\"; series.csv column escaped)", escaped));
    // (an extraction its floor limited: the run took less water than the case asked for)
    if (!cfg_.matrix_sources.empty()) {
      const WaterBalance w = sim_->water_balance();
      const std::vector<double> limited = sim_->matrix_source_limited();
      for (std::size_t k = 0; k < cfg_.matrix_sources.size(); ++k)
        if (limited[k] > 0) {
          const double req = w.source_requested_by_source[k], got = w.source_in_by_source[k];
          end_warnings_.push_back(fmt::format(
              "matrix_source '{}' took {:.6g} of the {:.6g} m^3 requested ({:.3g} % short): {:.0f} particle "
              "update{} met the floor, the storage at psi_min = {:g} m (see run.json)",
              cfg_.matrix_sources[k].name, -got, -req, req != 0 ? 100.0 * (req - got) / req : 0.0, limited[k],
              limited[k] == 1 ? "" : "s", cfg_.matrix_sources[k].psi_min));
        }
    }
    // (spec §4 has no exfiltration: water a matrix at a higher total head gives the fluid
    // is booked to the particles, whose mass stays m0)
    if (const double th = sim_->max_fluid_theta(); th > 1.01)
      end_warnings_.push_back(fmt::format(
          "fluid particles took up water from the matrix beyond saturation (largest Theta_f {:.3g}): the "
          "matrix's total head rose above the water's; the model (spec §4) has no exfiltration, so that water "
          "is counted in water_fluid while the particles' mass stays m0 (docs/case-format.md, \"Porous "
          "materials\")",
          th));
  }

  // The end's record: run.json with the status (a write that fails turns a finished run into
  // exit 5), the end's warnings, and the summary line.
  void write_end_record(const Start& start, Outcome& end) {
    int& code = end.code;
    try {
      if (!(start.keep_record && code == 0)) write_run_json(end.status, end.reason, code);
    } catch (const std::exception& e) {
      // (disk full, permissions) An output that fails: the run's other files stand; a
      // finished run says so with exit 5, as for any output, and a stop for another reason
      // keeps its own code and diagnosis.
      if (code == 5) {
        std::fprintf(stderr, "pfsph: run.json not updated either: %s\n", e.what());
      } else {
        const std::string kept = last_checkpoint_step_ == ~0ull
                                     ? std::string("no checkpoint was written")
                                     : fmt::format("checkpoint.bin holds step {}", last_checkpoint_step_);
        std::fprintf(stderr, "pfsph: error: run.json could not be written (it still says \"running\"): %s\n",
                     e.what());
        if (code == 0) {
          code = 5;
          std::fprintf(stderr, "pfsph: %s, the run's end; free space (or fix the permissions), then write "
                       "run.json with: pfsph run --restart %s\n", kept.c_str(), out_.c_str());
        }
      }
    }
    if (root_)
      for (const auto& w : end_warnings_) warn(w);
    if (!opt_.quiet && !(start.nothing_to_run && code == 0))  // (a restart at its end said so above)
      std::fprintf(stderr, "pfsph: %s: %llu steps, t = %.6g s, %.3g particle-steps/s; output in %s\n",
                   end.status.c_str(), (unsigned long long)sim_->step_count(), sim_->time(),
                   particle_steps_per_s(), out_.c_str());
  }
  bool done() const {
    if (out_of_fluid_) return true;
    if (cfg_.max_steps && sim_->step_count() >= cfg_.max_steps) return true;
    // (at least one step: before it a time step of 1000 time.end would count time.end as
    // reached within the slack, and a run of 0 steps would say "finished")
    if (cfg_.t_end > 0 && sim_->step_count() > 0 && sim_->time() + time_slack(cfg_.t_end) >= cfg_.t_end)
      return true;
    return false;
  }
  // How far short of a target time (time.end, a snapshot time) the simulated time may fall and
  // still count as there. The time is a running sum of the steps, so after N fixed steps it
  // lies up to about N^2 * 1e-16 steps from N dt (2e-11 relative after 1e6 steps of 1.3e-5 s):
  // a fixed relative tolerance would take one more step at time.end = N dt. A thousandth of
  // the time step (the next one's; the same value in a restarted run) covers that, and is
  // far below any time a user resolves.
  double time_slack(double target) const { return std::max(1e-12 * target, 1e-3 * sim_->dt()); }
  // The first multiple of output.snapshot_every after the present time (with its slack).
  // Computed, not counted up: a snapshot_every far below the step would take that many
  // additions a step (a hang below the times' round-off); then every step writes one.
  double next_snapshot_time() const {
    const double every = cfg_.snapshot_every;
    if (!(every > 0)) return 0;
    return (std::floor((sim_->time() + time_slack(every)) / every) + 1.0) * every;
  }
  double particle_steps_per_s() const {
    return step_seconds_ > 0 ? double(particle_steps_) / step_seconds_ : 0;
  }
  // A restart numbers its snapshots on from the list's entries up to the checkpoint's time:
  // the list must be the run's (snap_000000, snap_000001, ... in time order), and no snapshot
  // it leaves out may be of a time the run has passed (a damaged or edited snapshots.pvd),
  // or the continued run would write over it. Snapshots after the checkpoint's time are the
  // ones the continued run writes again. Returns the snapshot files of an abandoned part of
  // the run (set_aside_abandoned_snapshots).
  std::vector<fs::path> check_snapshot_list() const {
    const std::string pvd = out_ + "/snapshots.pvd";
    const auto& e = pvd_->entries();
    for (std::size_t k = 0; k < e.size(); ++k) {
      const std::string expected = fmt::format("snapshots/snap_{:06d}.vtu", k);
      if (e[k].second != expected || (k > 0 && !(e[k].first > e[k - 1].first)))
        throw CaseError(fmt::format("{}: entry {} is '{}' at t = {} s, where the run's list has {} after "
                                    "t = {} s: the list is damaged or edited, and the restart would number "
                                    "its snapshots wrongly; restore snapshots.pvd (it lists the run's "
                                    "snapshots/snap_NNNNNN.vtu files with their times, in order)",
                                    pvd, k + 1, e[k].second, e[k].first, expected,
                                    k > 0 ? e[k - 1].first : 0.0));
    }
    std::size_t kept = 0;
    while (kept < e.size() && e[kept].first <= sim_->time()) ++kept;
    const double slack = time_slack(std::max(sim_->time(), 1e-300));
    const double last_kept = kept > 0 ? e[kept - 1].first : -std::numeric_limits<double>::infinity();
    std::error_code ec;
    std::vector<fs::path> abandoned;
    for (const auto& f : fs::directory_iterator(out_ + "/snapshots", ec)) {
      const std::optional<unsigned> k = snapshot_number(f);
      if (!k || *k < kept) continue;
      const std::string name = f.path().filename().string();
      double t = 0;
      try {
        t = read_vtu(f.path().string()).time;
      } catch (const std::exception&) {
        continue;  // (not a snapshot the run wrote whole: the continued run's replaces it)
      }
      // Between the list's last kept snapshot and the checkpoint: one the list should hold
      // (a list cut or edited). At or before that snapshot: one of an abandoned later part
      // of the run (a restart from an older checkpoint at another snapshot_every numbered
      // its snapshots otherwise), set aside. After the checkpoint: the continued run writes
      // it again.
      if (t > last_kept + slack && t < sim_->time() - slack)
        throw CaseError(fmt::format("{}: snapshots/{} holds t = {} s, before the checkpoint's t = {} s, but the "
                                    "list does not have it (it has {} snapshot{} up to then): the list is "
                                    "damaged or edited, and the restart would write over that snapshot; "
                                    "restore snapshots.pvd, or move the file away",
                                    pvd, name, t, sim_->time(), kept, kept == 1 ? "" : "s"));
      if (t <= last_kept + slack) abandoned.push_back(f.path());
    }
    // (listed but gone, a file removed by hand: the run goes on without it, and says so, as the
    // analyze commands would stop at it)
    std::size_t missing = 0;
    std::string first_missing;
    for (std::size_t k = 0; k < kept; ++k)
      if (!fs::exists(fs::path(out_) / e[k].second, ec) && missing++ == 0) first_missing = e[k].second;
    if (missing > 0)
      warn(fmt::format("{} lists {} snapshot{} before the checkpoint whose file{} missing (the first: {}): {} "
                       "stay{} missing, and pfsph analyze of the run stops at {}; restore {}, or analyze a --from "
                       "after {}",
                       pvd, missing, missing == 1 ? "" : "s", missing == 1 ? " is" : "s are", first_missing,
                       missing == 1 ? "it" : "they", missing == 1 ? "s" : "", missing == 1 ? "it" : "them",
                       missing == 1 ? "it" : "them", missing == 1 ? "it" : "them"));
    return abandoned;
  }
  // Moves the snapshot files of an abandoned part of the run to snapshots/superseded/.
  void set_aside_abandoned_snapshots(const std::vector<fs::path>& abandoned) const {
    if (abandoned.empty()) return;
    const fs::path to = fs::path(out_) / "snapshots" / "superseded";
    fs::create_directories(to);
    for (const auto& f : abandoned) fs::rename(f, to / f.filename());
    std::fprintf(stderr, "pfsph: %zu snapshot file%s of an abandoned part of the run (not in snapshots.pvd, of "
                 "times it lists) moved to %s\n",
                 abandoned.size(), abandoned.size() == 1 ? "" : "s", to.c_str());
  }
  // Moves snapshots/snap_K.vtu with K at or above the list's count to snapshots/superseded/
  // (replacing an older one there of that name); returns how many.
  std::size_t set_aside_superseded_snapshots() const {
    const fs::path dir = fs::path(out_) / "snapshots";
    std::vector<fs::path> stale;
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(dir, ec)) {
      if (const std::optional<unsigned> k = snapshot_number(f); k && *k >= snapshot_index_) stale.push_back(f.path());
    }
    if (stale.empty()) return 0;
    fs::create_directories(dir / "superseded");
    for (const auto& f : stale) fs::rename(f, dir / "superseded" / f.filename());
    return stale.size();
  }
  void write_series() {
    const std::vector<double> row = series_row(*sim_);  // (collective)
    if (root_) series_->row(row);
    series_last_step_ = sim_->step_count();
  }
  void write_snapshot() {
    const std::string name = fmt::format("snapshots/snap_{:06d}.vtu", snapshot_index_);
    // Solids do not move: with output.solids_every_snapshot = false only the first has them
    // all; later ones keep the porous solids, whose water content changes.
    SolidSelection solids;
    if (!cfg_.write_solids_every_snapshot && snapshot_index_ > 0) {
      solids.all = false;
      for (const SolidMaterial& m : cfg_.materials) solids.materials.push_back(m.porous ? 1 : 0);
    }
    ++snapshot_index_;
    write_vtu(out_ + "/" + name, sim_->particles(), sim_->time(), sim_->step_count(),
              water_fields(*sim_, sim_->particles()), solids, sim_->comm(), labels_);  // (collective)
    if (root_) pvd_->add(sim_->time(), name);
    last_snapshot_step_ = sim_->step_count();
  }
  void write_checkpoint(bool finished = false) {
    CheckpointMeta m;
    m.engine_state = sim_->engine_state();
    m.richards_state = sim_->richards_state();
    m.time = sim_->time();
    m.dt = sim_->dt();
    m.step = sim_->step_count();
    m.next_id = sim_->next_id();
    // What a restart may not change, as this run had it: a restart compares the run's
    // case.toml with it (an edited file would reinterpret the particles).
    // (invalid UTF-8 in a path: U+FFFD, as in the restart's comparison below)
    nlohmann::json fixed = restart_fixed_part(cfg_);
    fixed[kFinishedKey] = finished;  // (not part of the case: taken out before the comparison)
    fixed[kCaseKey] = case_record(cfg_);  // (the whole case: see check_case_unedited)
    fixed[kCaseFormatKey] = kCaseRecordFormat;
    m.extra_json = fixed.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    // (the rows up to this step on the disk before the checkpoint that continues after them:
    // after a power loss the checkpoint is not newer than the rows)
    if (root_ && series_) series_->sync();
    // (a pure read of the state, on several ranks too: the engine state holds each rank's
    // neighbour structure, so this run goes on as without the checkpoint, and a restart on
    // as many ranks continues it bit for bit)
    save_checkpoint(out_, sim_->particles(), m, sim_->comm());  // (collective, after engine_state's)
    last_checkpoint_step_ = sim_->step_count();
    last_checkpoint_finished_ = finished;
  }
  void print_progress(bool tty, std::uint64_t step0, Clock::time_point t_start) {
    const double wall = seconds_since(t_start);
    const double sps = double(sim_->step_count() - step0) / std::max(wall, 1e-9);
    double eta = -1;  // (< 0: no limit known)
    // (at the end a step may pass time.end: 0 s left, not "unknown", which took the steps limit's
    // ETA, hours for a large time.max_steps)
    if (cfg_.t_end > 0 && sim_->dt() > 0 && sps > 0)
      eta = std::max(0.0, (cfg_.t_end - sim_->time()) / sim_->dt() / sps);
    // (the run stops at whichever of time.end and time.max_steps comes first)
    if (cfg_.max_steps && sps > 0) {
      const std::uint64_t step = sim_->step_count();
      const double by_steps = step < cfg_.max_steps ? double(cfg_.max_steps - step) / sps : 0.0;
      eta = eta < 0 ? by_steps : std::min(eta, by_steps);
    }
    const std::string line = fmt::format(
        "t = {:.4e} s  step {}  fluid {}  dt {:.3e} s  {:.1f} steps/s  {:.3g} particle-steps/s  ETA {}",
        sim_->time(), sim_->step_count(), sim_->total_fluid_particles(), sim_->dt(), sps, particle_steps_per_s(),
        human_seconds(eta));
    if (tty)
      std::fprintf(stderr, "\r%s\033[K", line.c_str());
    else
      std::fprintf(stderr, "%s\n", line.c_str());
  }
  // An output that could not be written (disk full, permissions), caught: one process stops
  // with exit 5 and this reason; on several ranks the root alone meets it, so run.json is
  // marked and the exception goes on to run_case, which ends them all. Call in a catch block.
  std::string output_failure(const std::exception& e) {
    const std::string why = fmt::format("an output could not be written: {}", e.what());
    if (sim_->comm().parallel()) {
      mark_run_failed(why);
      throw;
    }
    return why;
  }
  void mark_run_failed(const std::string& why) noexcept {
    try {
      // (the run.json of the start, or before it was written a short one: no collective here)
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(read_file(out_ + "/run.json"));
      } catch (const std::exception&) {
        j = {{"pfsph_version", PFSPH_VERSION}, {"case", case_to_json(cfg_)}, {"warnings", cfg_.warnings}};
      }
      j["status"] = "failed";
      j["reason"] = why;
      j["step"] = sim_->step_count();  // (where it stopped: the same on every rank)
      j["time"] = sim_->time();
      add_process_record(j, 2);  // (run_case ends every rank with exit 2)
      if (j.contains("warnings") && j["warnings"].is_array()) {  // (and those printed since the record)
        std::vector<std::string> recorded;
        for (const auto& w : j["warnings"])
          if (w.is_string()) recorded.push_back(w.get<std::string>());
        j["warnings"] = merged_warnings({recorded, warnings_said()});
      }
      write_file_atomic(out_ + "/run.json", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    } catch (...) {
    }
  }
  // run.json (a collective; the root writes it): `exit_code` none while the run goes on.
  void write_run_json(const std::string& status, const std::string& reason, std::optional<int> exit_code) {
    const Communicator& comm = sim_->comm();
    const Diagnostics d = sim_->diagnostics();  // (collective, like the sums below)
    const double memory = double(comm.sum(std::uint64_t(sim_->memory_bytes())));
    const std::uint64_t my_peak = peak_rss_bytes();
    const std::uint64_t peak_rss = comm.sum(my_peak);
    std::vector<double> rank_peaks(std::size_t(comm.size()), 0.0);  // (each rank's, for the slabs' memory)
    rank_peaks[std::size_t(comm.rank())] = double(my_peak);
    rank_peaks = comm.sum(rank_peaks);
    const double step_seconds = comm.max(step_seconds_);
    // Each rank's step-loop and stage seconds and particles now (several ranks: how evenly
    // the slabs share the work; time waiting for a slower rank lands in the stage whose
    // messages wait). Rows of 9: step, the 6 stages, fluid, solid.
    const StageSeconds& mine = sim_->stage_seconds();
    const std::size_t nf_mine = sim_->particles().count(Kind::fluid);
    std::vector<double> per_rank(9 * std::size_t(comm.size()), 0.0);
    {
      double* r = &per_rank[9 * std::size_t(comm.rank())];
      const double row[9] = {step_seconds_, mine.neighbours, mine.density, mine.forces, mine.richards,
                             mine.flows, mine.other, double(nf_mine), double(sim_->particles().n_local - nf_mine)};
      std::copy(row, row + 9, r);
    }
    per_rank = comm.sum(per_rank);
    const InflowOutflow& flows = sim_->flows();
    // (collectives: before the root goes on alone)
    const WaterBalance water = cfg_.matrix_sources.empty() ? WaterBalance{} : sim_->water_balance();
    const std::vector<double> source_limited = cfg_.matrix_sources.empty() ? std::vector<double>{}
                                                                           : sim_->matrix_source_limited();
    if (!root_) return;
    nlohmann::json j;
    j["pfsph_version"] = PFSPH_VERSION;
    j["status"] = status;
    if (!reason.empty()) j["reason"] = reason;
    j["case"] = case_to_json(cfg_);
    // (the case's, as printed at the start, and at the end what the run found)
    // (and every other warning this process printed: a restart's on its outputs, the build's)
    j["warnings"] = merged_warnings({cfg_.warnings, warnings_said(), end_warnings_});
    j["threads"] = omp_get_max_threads();  // (per rank)
    j["ranks"] = comm.size();
    if (comm.parallel()) {
      const SlabDecomposition& sl = sim_->slabs();
      j["decomposition"] = {{"axis", std::string(1, "xyz"[sl.axis])}, {"bounds", sl.bounds},
                            {"rebalances", sim_->rebalances()}};
    }
    j["time"] = sim_->time();
    j["step"] = sim_->step_count();
    add_process_record(j, exit_code);
    j["particles"] = {{"fluid", d.n_fluid}, {"solid", d.n_solid}, {"total", d.n_fluid + d.n_solid}};
    // (on several ranks the slowest rank's step seconds)
    const double rate = step_seconds > 0 ? double(particle_steps_) / step_seconds : 0.0;
    // (this process's part of the run: after a restart the steps since it, from first_step)
    j["performance"] = {{"first_step", sim_->step_count() - steps_timed_},
                        {"particle_steps_per_s", rate},
                        {"particle_steps_per_s_per_thread", rate / (omp_get_max_threads() * comm.size())},
                        {"steps", steps_timed_},
                        {"particle_steps", particle_steps_},
                        {"step_seconds", step_seconds},
                        {"particles", sim_->total_particles()},
                        {"neighbour_rebuilds", sim_->rebuilds() - rebuilds_at_start_},
                        // the skin (fraction of h) now and the largest so far: with run.skin =
                        // "auto" they follow the flow, else both are run.skin
                        {"skin", sim_->skin()},
                        {"largest_skin", sim_->largest_skin()}};
    const StageSeconds& st = sim_->stage_seconds();
    j["performance"]["stage_seconds"] = {{"neighbours", st.neighbours}, {"density", st.density},
                                         {"forces", st.forces},         {"richards", st.richards},
                                         {"flows", st.flows},           {"other", st.other}};
    if (comm.parallel()) {  // (stage_seconds above: the root's)
      j["performance"]["per_rank"] = nlohmann::json::array();
      for (int r = 0; r < comm.size(); ++r) {
        const double* q = &per_rank[9 * std::size_t(r)];
        j["performance"]["per_rank"].push_back(
            {{"rank", r},
             {"step_seconds", q[0]},
             {"stage_seconds", {{"neighbours", q[1]}, {"density", q[2]}, {"forces", q[3]},
                                {"richards", q[4]}, {"flows", q[5]}, {"other", q[6]}}},
             {"fluid", std::uint64_t(q[7])},
             {"solid", std::uint64_t(q[8])}});
      }
    }
    j["inflow"] = nlohmann::json::array();
    for (const auto& r : flows.source_reports(sim_->time()))
      j["inflow"].push_back({{"name", r.name},
                             {"requested_volume", r.requested_volume},
                             {"injected_volume", r.injected_volume},
                             {"deficit_volume", r.requested_volume - r.injected_volume},
                             {"buffered_volume", r.buffered_volume},
                             {"n_injected", r.n_injected},
                             {"shortfall_steps", r.shortfall_steps}});
    j["outflow"] = nlohmann::json::array();
    for (const auto& r : flows.sink_reports())
      j["outflow"].push_back(
          {{"name", r.name}, {"n_removed", r.n_removed}, {"removed_volume", r.removed_volume}});
    j["escaped"] = flows.escaped();
    if (!cfg_.matrix_sources.empty()) {
      // [[matrix_source]]: the particles each acts on, the water it requested (the integral
      // of its rate) and gave (< 0: took), and the particle updates its floor limited.
      j["matrix_source"] = nlohmann::json::array();
      for (std::size_t k = 0; k < cfg_.matrix_sources.size(); ++k) {
        const double requested = water.source_requested_by_source[k], applied = water.source_in_by_source[k];
        j["matrix_source"].push_back({{"name", cfg_.matrix_sources[k].name},
                                      {"particles", std::uint64_t(sim_->matrix_source_particles()[k])},
                                      {"requested_volume", requested},
                                      {"applied_volume", applied},
                                      {"deficit_volume", requested - applied},
                                      {"limited_updates", std::uint64_t(source_limited[k])}});
      }
    }
    const double n = double(std::max<std::size_t>(1, sim_->total_particles()));
    j["memory"] = {{"bytes_per_particle", memory / n},
                   {"peak_rss_bytes", peak_rss},  // (all ranks together)
                   {"peak_rss_bytes_per_particle", double(peak_rss) / n}};
    if (comm.parallel()) {
      std::vector<std::uint64_t> peaks;  // (bytes: whole numbers, summed as doubles exactly below 2^53)
      for (const double b : rank_peaks) peaks.push_back(std::uint64_t(b));
      j["memory"]["peak_rss_bytes_per_rank"] = peaks;
    }
    write_file_atomic(out_ + "/run.json", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    record_ = std::move(j);
    record_written_ = Clock::now();
  }

  // Who writes the record, when, and for how long the process has run: run.json's pid,
  // host, started_at and updated_at (UTC), wall_seconds (since the process started, the
  // clock --max-wall-time counts), wall_seconds_total and legs (with the earlier processes'),
  // and exit_code (null while the run goes on).
  void add_process_record(nlohmann::json& j, std::optional<int> exit_code) const {
    const double wall = seconds_since(opt_.start);
    j["wall_seconds"] = wall;
    j["wall_seconds_total"] = earlier_wall_seconds_ + wall;
    j["legs"] = earlier_legs_ + 1;
    j["exit_code"] = exit_code ? nlohmann::json(*exit_code) : nlohmann::json();
    j["pid"] = std::int64_t(getpid());
    j["host"] = host_name();
    j["started_at"] = utc_iso8601(started_at_);
    j["updated_at"] = utc_iso8601(std::chrono::system_clock::now());
  }

  // Between checkpoints, at most every kRecordRefreshSeconds: the root rewrites run.json's
  // step, time, wall time and updated_at in the record "running" it last wrote (no
  // collective). A write that fails here is left to the next checkpoint's and the end's,
  // which stop the run over it.
  void refresh_running_record() {
    if (!root_ || record_.is_null() || seconds_since(record_written_) < kRecordRefreshSeconds) return;
    record_["step"] = sim_->step_count();
    record_["time"] = sim_->time();
    add_process_record(record_, std::nullopt);
    record_written_ = Clock::now();
    try {
      write_file_atomic(out_ + "/run.json",
                        record_.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    } catch (const std::exception&) {
    }
  }

  // The wall-clock time of a steady-clock time point of this process (its start).
  static std::chrono::system_clock::time_point wall_clock_at(Clock::time_point t) {
    return std::chrono::system_clock::now() -
           std::chrono::duration_cast<std::chrono::system_clock::duration>(Clock::now() - t);
  }

  RunOptions opt_;
  bool root_ = true;  // the rank that writes (one rank: always)
  std::vector<SnapshotLabel> labels_;  // the root's: what each snapshot says of its run (snapshot_labels)
  CaseConfig cfg_;
  std::string out_;
  std::unique_ptr<Simulation> sim_;
  std::unique_ptr<SeriesWriter> series_;
  std::unique_ptr<PvdCollection> pvd_;
  double next_snapshot_ = 0;
  std::size_t snapshot_index_ = 0;
  std::uint64_t last_snapshot_step_ = ~0ull, series_last_step_ = ~0ull, last_checkpoint_step_ = ~0ull;
  double step_seconds_ = 0;
  std::uint64_t steps_timed_ = 0;
  std::uint64_t particle_steps_ = 0;  // sum over the timed steps of the particles stepped
  bool from_fallback_ = false;
  std::function<void()> on_start_refused_;  // (on_start_refused)
  bool from_finished_ = false;            // (restarted_from_finished)
  std::string previous_status_;           // (restarted_from_finished)
  bool out_of_fluid_ = false;             // time.stop_when_no_fluid and none left: the run is done
  std::uint64_t series_every_before_ = 0;  // (series_every_before)
  std::uint64_t rebuilds_at_start_ = 0;    // the run's neighbour rebuilds when this process took it up
  bool last_checkpoint_finished_ = false;  // the last checkpoint written was a finished run's end
  std::vector<std::string> end_warnings_;        // what the run found (inflow shortfall, escapes)
  std::chrono::system_clock::time_point started_at_;  // (the process's start, run.json's started_at)
  double earlier_wall_seconds_ = 0;                   // (earlier_legs)
  std::uint64_t earlier_legs_ = 0;                    // (earlier_legs)
  nlohmann::json record_;                             // the root's run.json as last written
  Clock::time_point record_written_ = Clock::now();
};

// The resolved case values a restart cannot change: the checkpoint holds particles built from
// them, so a changed body, domain or spacing would be ignored, or would reinterpret the
// particles (dx sets their mass); the sources' random state continues from the checkpoint
// (run.seed), and an inlet's mode or the set of sources and sinks shapes its saved state.
// Everything else (fluid and material parameters, time, output, physics options) may change.
nlohmann::json restart_fixed_part(const CaseConfig& cfg) {
  nlohmann::json j = case_to_json(cfg), f;
  for (const char* k : {"dx", "h", "rho0"}) f[std::string("particles.") + k] = j["particles"][k];
  f["domain.lo"] = j["domain"]["lo"];
  f["domain.hi"] = j["domain"]["hi"];
  f["domain.periodic"] = j["domain"]["periodic"];
  for (auto b : j["body"]) {
    // A held head's schedule may change (its particles are held in a group either way), but
    // not appear or go: the checkpoint's particles say whether they follow one.
    if (b.contains("psi_schedule")) {
      b.erase("psi");
      b.erase("psi_schedule");
      b["psi_varies"] = true;
    }
    // A particle file's path as the reader resolved it depends on where the case file lies
    // (the run's copy sits in the run directory) and on the working directory; the particles
    // come from the checkpoint, so only the path as written is compared.
    b.erase("resolved");
    b.erase("source_line");  // (a comment or key added above the body moves it, nothing else)
    f["body." + b["name"].get<std::string>()] = b;
  }
  f["run.seed"] = j["run"]["seed"];
  f["physics.navier_stokes"] = j["physics"]["navier_stokes"];
  bool porous = false;
  for (const auto& m : j["material"]) {
    f["material." + m["name"].get<std::string>() + ".porous"] = m["porous"];
    porous = porous || m["porous"] == true;
    // (what a porous particle's stored water means: its head and content are read from it)
    for (const char* k : {"theta_s", "theta_r", "S_s", "vg_alpha", "vg_n"})
      if (m.contains(k)) f["material." + m["name"].get<std::string>() + "." + k] = m[k];
  }
  // (gravity too, with a porous material: rho0 |g| S_s is part of the stored water)
  if (porous) f["gravity.g"] = j["gravity"]["g"];
  for (const auto& in : j["inflow"]) {
    f["inflow." + in["name"].get<std::string>() + ".mode"] = in.value("mode", nlohmann::json());
    f["inflow." + in["name"].get<std::string>() + ".within"] = in.value("within", nlohmann::json());
  }
  for (const auto& o : j["outflow"]) f["outflow." + o["name"].get<std::string>()] = true;
  // (the checkpoint's Richards state holds each source's water by its place in the file: the
  // sources stay, in their order; their rate and box may change)
  if (j.contains("matrix_source"))
    for (std::size_t k = 0; k < j["matrix_source"].size(); ++k)
      f["matrix_source." + j["matrix_source"][k]["name"].get<std::string>()] = k;
  // (and each held body's water by its group, its place among the held bodies, which the
  // checkpoint's particles carry: the bodies compare by name, so without it a case.toml
  // listing two held bodies in the other order passed, each body's share booked to the other)
  for (const BodySpec& b : cfg.bodies)
    if (b.water.held_group >= 0) f["held." + b.name] = b.water.held_group;
  return f;
}

// A restart's --set of time.end or time.max_steps before the checkpoint's time or step: the
// run is past it, so nothing would run, and overrides.txt and run.json would record an end
// the run had already gone beyond. Refused, the run directory left as it was.
// (Only an end moved earlier: the same end again, which the last step may have passed, or
// one the run already had, changes nothing and stays a no-op.)
void refuse_end_before_checkpoint(const std::string& dir, const std::vector<std::string>& given,
                                  const CaseConfig& before, const CaseConfig& cfg, const CheckpointMeta& m) {
  for (std::size_t i = 0; i < given.size(); ++i) {
    const std::string& o = given[i];
    const std::string key = override_key(o);
    // (a key given again, or its table: the last --set is the one in force, and the one to quote)
    if (std::any_of(given.begin() + long(i) + 1, given.end(), [&](const std::string& g) { return override_replaces(override_key(g), key); }))
      continue;
    if (key == "time.end" && cfg.t_end > 0 && cfg.t_end < m.time * (1 - 1e-12) &&
        (before.t_end <= 0 || cfg.t_end < before.t_end))
      throw CaseError(fmt::format("{}: --set {}: the checkpoint is at t = {:.9g} s, after this end: nothing would "
                                  "run, and the run's record would end earlier than the run did; expected a "
                                  "time.end after {:.9g} s",
                                  dir, o, m.time, m.time));
    if (key == "time.max_steps" && cfg.max_steps > 0 && cfg.max_steps < m.step &&
        (before.max_steps == 0 || cfg.max_steps < before.max_steps))
      throw CaseError(fmt::format("{}: --set {}: the checkpoint is at step {}, after this limit: nothing would run, "
                                  "and the run's record would end earlier than the run did; expected a "
                                  "time.max_steps above {}",
                                  dir, o, m.step, m.step));
  }
}

// Refuses --set values on a restart that change restart_fixed_part, naming the first such
// --set. The values are loaded together (time.end = 0 needs the time.max_steps beside it);
// only when together they change the fixed part, or fail to load, is each tried alone on
// top of the run's earlier overrides, to name the one at fault.
void check_restart_overrides(const std::string& dir, const std::vector<std::string>& earlier,
                             const std::vector<std::string>& added) {
  const std::string case_path = dir + "/case.toml";
  nlohmann::json before;
  try {
    before = restart_fixed_part(load_case(case_path, earlier));
  } catch (const CaseError&) {
    // The run's case as it was no longer loads (a value an older version accepted, such as
    // physics.richards_dt_safety = 2): the --set values may mend it. What they may not
    // change is judged against the checkpoint's own record of the case, after the load.
    return;
  }
  std::vector<std::string> all = earlier;
  all.insert(all.end(), added.begin(), added.end());
  std::optional<nlohmann::json> together;
  try {
    together = restart_fixed_part(load_case(case_path, all));
  } catch (const CaseError&) {
    // (named below by the --set that fails alone; values that fail only together are
    // reported by the restart's own load of all of them)
  }
  if (together && *together == before) return;
  // The key `named` names when it is among those that changed (a changed domain changes
  // bodies clipped to it too), else the first that changed.
  auto refuse = [&](const std::string& named, const nlohmann::json& after) {
    std::string what;
    const std::string set_key = named.substr(0, named.find('='));
    for (auto it = before.begin(); it != before.end(); ++it)
      if (!after.contains(it.key()) || after[it.key()] != it.value()) {
        if (what.empty() || it.key() == set_key) what = it.key();
        if (it.key() == set_key) break;
      }
    throw CaseError(fmt::format(
        "{}: --set {}: '{}' cannot change on a restart, whose checkpoint holds the particles built "
        "with it (fixed there: particles.*, domain.lo/hi/periodic, the bodies but for the points of "
        "a held body's psi schedule, which cannot be added to a constant psi nor taken away, run.seed, "
        "physics.navier_stokes, material porous and its theta_s, theta_r, S_s, vg_alpha, vg_n "
        "(and gravity.g with a porous material), "
        "inflow mode/within, the sources and sinks); "
        "start a new run instead",
        dir, named, what.empty() ? "the sources and sinks" : what));
  };
  for (const auto& o : added) {
    std::vector<std::string> one = earlier;
    one.push_back(o);
    nlohmann::json after;
    try {
      after = restart_fixed_part(load_case(case_path, one));
    } catch (const CaseError&) {
      continue;  // (valid only beside the others, as time.end = 0 before its time.max_steps)
    }
    if (after != before) refuse(o, after);
  }
  // (no one value alone: the values together)
  if (together) {
    std::string named;
    for (const auto& o : added) named += (named.empty() ? "" : " --set ") + o;
    refuse(named, *together);
  }
}

// The earlier --set lines still in force as "k=v, k2=v2": each key once, with its last value,
// in the order of those, but for the keys the restart's own --set values give anew.
std::string overrides_in_force(const std::vector<std::string>& earlier, const std::vector<std::string>& now) {
  std::vector<std::pair<std::string, std::string>> last;  // (key, line)
  for (const std::string& l : earlier) {
    const std::string key = override_key(l);
    std::erase_if(last, [&](const auto& e) { return override_replaces(key, e.first); });
    last.emplace_back(key, l);
  }
  for (const std::string& l : now)
    std::erase_if(last, [&](const auto& e) { return override_replaces(override_key(l), e.first); });
  std::string text;
  for (const auto& [key, line] : last) text += (text.empty() ? "" : ", ") + line;
  return text;
}

// What run_case's start hands the run (Run::execute): the built simulation, its directory (the
// root holding its lock), its case, and for a restart what the checkpoint says of the run.
// (the members in the order of the run_case locals they were, so they are destroyed in that
// order: the lock first)
struct RunStart {
  std::unique_ptr<Simulation> sim;
  std::string out;
  CaseConfig cfg;
  bool restarted = false;
  RunDirLock lock;  // (held by the root until the run ends)
  bool fell_back = false;  // (the root's restart read checkpoint.prev.bin)
  // (whether the checkpoint was a finished run's end; checkpoints before session 26 do not
  // say, and run.json's status stands in for it)
  std::optional<bool> finished_checkpoint;
  std::string previous_status;  // (a restart: run.json's status before it, read by the root)
  double earlier_wall_seconds = 0;  // (a restart: run.json's wall_seconds_total before it, the root's)
  std::uint64_t earlier_legs = 0;   // (a restart: run.json's legs before it, the root's)
  std::uint64_t series_every_before = 0;  // (a new run: its own, set below)
  std::optional<NewRunDirectory> new_dir;  // (a new run's directory as prepared: undo() puts it back)
};

// The fingerprints every rank's start is compared by: the resolved case, and the arguments
// that shape the run (not --threads or --quiet: nodes may differ in cores).
std::string case_fingerprint(const CaseConfig& cfg) { return fingerprint(case_record(cfg).dump()); }
std::string argument_fingerprint(const RunOptions& opt) {
  return fingerprint(fmt::format("out={}\nrestart={}\nforce={}\nmax_wall={}", opt.out_dir, opt.restart_dir,
                                 opt.force, opt.max_wall_seconds));
}

// A restart's checks of its directory that each rank makes alone (before the root locks it).
void check_restart_dir(const RunOptions& opt, const std::string& out) {
  if (!opt.out_dir.empty() || opt.force)
    throw CaseError(fmt::format("--restart {}: a restart continues in its own directory; --out and "
                                "--force belong to a new run (pfsph run CASE.toml --out DIR [--force])",
                                out));
  if (!fs::is_directory(out))
    throw CaseError(fmt::format("{}: not a pfsph run directory (no such directory)", out));
  // A restart writes the run's own files in place: one that is a FIFO or a device would block
  // the open for ever or take the run's output (a directory by a file's name fails at its write).
  for (const char* f : kRunDirectoryFiles) {
    const std::string path = out + "/" + f;
    std::error_code ec;
    if (!fs::exists(path, ec) || fs::is_directory(path, ec)) continue;
    if (const std::string why = unreadable_file_reason(path); !why.empty())
      throw CaseError(fmt::format("{}: {}; the restart writes this file of the run: move it away, or restore the "
                                  "run's own file",
                                  path, why));
  }
}

// A restart's directory: refused with --out or --force, or when it is not a run directory;
// the root locks it, settles an interrupted --force and removes stale temp files (its error
// reaches every rank).
void lock_restart_dir(const RunOptions& opt, const Communicator& comm, RunStart& r) {
  const std::string& out = r.out;
  {
    std::exception_ptr failed;
    try {
      check_restart_dir(opt, out);
    } catch (const std::bad_alloc&) {
      throw;
    } catch (...) {
      failed = std::current_exception();
    }
    pass_start_gate(comm, failed);  // (before the root locks: no rank waits for one that stopped)
  }
  std::string lock_error;
  if (comm.root()) {
    try {
      r.lock = RunDirLock(out);
      settle_interrupted_replacement(out);
      remove_stale_temp_files(out);
    } catch (const std::exception& e) {
      lock_error = e.what();
    }
  }
  lock_error = comm.broadcast(lock_error);
  if (!lock_error.empty()) throw CaseError(lock_error);
}

// The restart's case: the run's case.toml with its overrides.txt (`earlier`) and this restart's
// --set values (refused where they change what the checkpoint fixes); returns the case before
// those values, if it still loads (r.series_every_before: its row interval).
std::optional<CaseConfig> load_restart_case(const RunOptions& opt, std::vector<std::string> overrides,
                                            RunStart& r) {
  const std::string& out = r.out;
  check_restart_overrides(out, overrides, opt.overrides);
  bool series_every_known = false;
  std::optional<CaseConfig> before;  // (the case before this restart's --set values, if it loads)
  std::string earlier_error;         // (why it does not)
  try {  // (the rows' interval before this restart's --set values; the new one if that no longer loads)
    before = load_case(out + "/case.toml", overrides);
    r.series_every_before = before->series_every;
    series_every_known = true;
  } catch (const CaseError& e) {
    earlier_error = e.what();
  }
  const std::size_t earlier_count = overrides.size();
  for (const auto& o : opt.overrides) overrides.push_back(o);
  try {
    r.cfg = load_case(out + "/case.toml", overrides, earlier_count);  // (warned of: this restart's --set only)
  } catch (const CaseError& e) {
    // (the same error as the run's recorded values alone give: theirs, not this restart's
    // --set, as the message's "--set" would have it)
    if (earlier_error != e.what()) throw;
    throw CaseError(fmt::format("{}/overrides.txt (the run's --set values, with {}/case.toml) no longer loads: "
                                "{}; the file was edited or damaged: restore it",
                                out, out, e.what()));
  }
  if (!series_every_known) r.series_every_before = r.cfg.series_every;
  return before;
}

// Why a restart has no checkpoint to continue from (neither checkpoint file is there), thrown
// with what run.json says of the run and how to start it again.
[[noreturn]] void refuse_missing_checkpoint(const std::string& out, const CaseConfig& cfg) {
  const std::string st = previous_status(out);
  long long reached = -1;  // (run.json's step, when readable)
  std::string why;         // (and its reason)
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(out + "/run.json"));
    if (j.contains("step") && j["step"].is_number()) reached = j["step"].get<long long>();
    if (j.contains("reason") && j["reason"].is_string()) why = j["reason"].get<std::string>();
  } catch (const std::exception&) {
  }
  const std::string again = fmt::format("start it again with pfsph run CASE.toml --out {} --force and "
                                        "the --set values of {}/overrides.txt", out, out);
  if (st == "failed" && why.find("an output could not be written") != std::string::npos)
    // (an output that failed, the checkpoints too: a full disk)
    throw CaseError(fmt::format(
        "{}: no checkpoint to continue from: the run failed (run.json's reason) before one could be "
        "written; {}",
        out, again));
  if (cfg.checkpoint_every > 0 && reached >= (long long)cfg.checkpoint_every)
    throw CaseError(fmt::format(
        "{}: no checkpoint to continue from: its checkpoint files (checkpoint.bin, "
        "checkpoint.prev.bin) are missing, though the run{} reached step {} (output.checkpoint_every "
        "= {}): they were deleted or moved; restore them, or {}",
        out, st.empty() ? "" : " (" + st + ")", reached, cfg.checkpoint_every, again));
  // (no run.json at all: the process ended during its start, killed or by a second signal)
  if (!fs::exists(out + "/run.json"))
    throw CaseError(fmt::format("{}: no checkpoint to continue from: the run ended during its start, "
                                "before it wrote anything (no run.json: killed, or stopped by a second "
                                "signal); {}",
                                out, again));
  throw CaseError(fmt::format(
      "{}: no checkpoint to continue from: the run{} ended before its first one ({}); {} ({})", out,
      st.empty() ? "" : " (" + st + ")",
      cfg.checkpoint_every ? fmt::format("output.checkpoint_every = {} steps", cfg.checkpoint_every)
                           : std::string("output.checkpoint_every = 0: only at the end"),
      again,
      cfg.checkpoint_every ? "a smaller output.checkpoint_every keeps more of a run that may stop early"
                           : "output.checkpoint_every = N writes one every N steps"));
}

// The checkpoint a restart continues from: the root verifies it (or falls back to the
// previous one) and names the file; every rank then opens that file (its error on every rank).
std::optional<CheckpointFile> open_checkpoint(const std::string& out, const CaseConfig& cfg,
                                              const Communicator& comm) {
  // The root verifies the checkpoint (or falls back to the previous one) and names the
  // file; every rank then reads its own share of it (Simulation(cfg, file, comm)).
  std::optional<CheckpointFile> file;
  std::string chosen;
  if (comm.root()) {
    try {
      if (!fs::exists(out + "/checkpoint.bin") && !fs::exists(out + "/checkpoint.prev.bin"))
        refuse_missing_checkpoint(out, cfg);
      file.emplace(CheckpointFile::open(out));
      chosen = "+" + file->path();
    } catch (const std::exception& e) {
      chosen = std::string("-") + e.what();
    }
  }
  chosen = comm.broadcast(chosen);
  if (chosen.empty() || chosen[0] != '+') throw std::runtime_error(chosen.empty() ? "checkpoint" : chosen.substr(1));
  // (a gate: a rank whose node cannot see the file the root chose ends every rank, named, where
  // it left the others waiting for it in the read's collectives)
  std::exception_ptr failed;
  try {
    if (!file) file.emplace(chosen.substr(1), /*verify=*/false);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (...) {
    failed = std::current_exception();
  }
  pass_start_gate(comm, failed);
  return file;
}

// Refuses a restart whose case (case.toml with overrides.txt and the --set values) no longer
// gives the checkpoint's record of it (m.extra_json, not empty): the fixed part that built its
// particles, then the whole case (check_case_unedited). Returns whether the record marks the
// checkpoint as a finished run's end (none: it does not say).
std::optional<bool> check_checkpoint_record(const std::string& out, const CaseConfig& cfg,
                                            const CheckpointFile& file) {
  const CheckpointMeta& m = file.meta();
  std::optional<bool> finished_checkpoint;
  // The run's case.toml (with its earlier overrides) must still be what built the
  // checkpoint's particles.
  nlohmann::json then;
  try {
    then = nlohmann::json::parse(m.extra_json);
  } catch (const std::exception&) {
    throw std::runtime_error(fmt::format("{}: the checkpoint's record of the case is unreadable", out));
  }
  if (then.contains(kFinishedKey) && then[kFinishedKey].is_boolean()) finished_checkpoint = then[kFinishedKey].get<bool>();
  then.erase(kFinishedKey);
  // (the whole case is judged after the fixed part: a fixed key's edit cannot be a --set)
  std::optional<nlohmann::json> recorded_case;
  if (then.contains(kCaseKey)) {
    recorded_case = then[kCaseKey];
    then.erase(kCaseKey);
  }
  // (a record of this engine's format: an optional key given or taken away is an edit)
  const bool same_format = then.contains(kCaseFormatKey) && then[kCaseFormatKey] == kCaseRecordFormat;
  then.erase(kCaseFormatKey);
  for (auto& [key, value] : then.items())  // (checkpoints before session 24 record it)
    if (key.starts_with("body.") && value.is_object()) {
      value.erase("resolved");
      value.erase("source_line");  // (recorded before session 25)
    }
  nlohmann::json now = nlohmann::json::parse(
      restart_fixed_part(cfg)
          .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  // (checkpoints before session 24 do not record the porous parameters)
  for (auto it = now.begin(); it != now.end();) {
    const std::string& k = it.key();
    const bool porous_parameter =
        k.starts_with("material.") && !k.ends_with(".porous") && std::count(k.begin(), k.end(), '.') == 2;
    // (nor, before session 26, gravity with a porous material)
    // (nor, before session 39, the held bodies' groups)
    const bool recorded_later = porous_parameter || k == "gravity.g" || k.starts_with("held.");
    it = recorded_later && !then.contains(k) ? now.erase(it) : std::next(it);
  }
  if (now != then) {
    std::string what;
    for (auto it = then.begin(); it != then.end() && what.empty(); ++it)
      if (!now.contains(it.key()) || now[it.key()] != it.value()) what = it.key();
    for (auto it = now.begin(); it != now.end() && what.empty(); ++it)
      if (!then.contains(it.key())) what = it.key();
    throw CaseError(fmt::format(
        "{}/case.toml: '{}' differs from the case that wrote the checkpoint, whose particles "
        "were built with it; restore the file (or overrides.txt), or start a new run (or {} "
        "comes from another run)",
        out, what, file.path()));
  }
  if (recorded_case) check_case_unedited(out, *recorded_case, m.time, same_format);
  return finished_checkpoint;
}

// The restart's simulation, read from the checkpoint (every rank its share); an error that is
// not the case's names the file.
std::unique_ptr<Simulation> restore_simulation(const CaseConfig& cfg, const CheckpointFile& file,
                                               const Communicator& comm) {
  try {
    auto sim = std::make_unique<Simulation>(cfg, file, comm);
    sim->restore_richards_state(file.meta().richards_state);
    return sim;
  } catch (const CaseError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    // (its checksum held, so a file of another build or edited: the message names it)
    throw std::runtime_error(fmt::format("{}: {}", file.path(), e.what()));
  }
}

// A restart's warning that run.json is missing or cannot be read (the run writes a new one in
// its place, without the earlier legs' record); "" when it reads as a run's record.
std::string unreadable_record_warning(const std::string& out) {
  const std::string path = out + "/run.json";
  std::string why;
  if (!fs::exists(path)) {
    why = "is missing";
  } else {
    try {
      const std::string text = read_file(path);
      if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
        why = "is empty";
      } else {
        const nlohmann::json j = nlohmann::json::parse(text);
        if (!j.is_object() || !j.contains("status") || !j["status"].is_string())
          why = "is not a run's record (no \"status\")";
      }
    } catch (const nlohmann::json::exception&) {
      why = "could not be read (not JSON: damaged or edited)";
    } catch (const std::exception& e) {
      why = fmt::format("could not be read ({})", e.what());
    }
  }
  if (why.empty()) return "";
  return fmt::format("{} {}: this restart writes a new one in its place (the earlier record, as its status, "
                     "wall time and warnings, is not kept; a copy of the file, if you have one, keeps it)",
                     path, why);
}

// The wall seconds and processes (legs) of the run in `out` before a restart, from its
// run.json: wall_seconds_total and legs, or for a record written before they were its
// wall_seconds and 1; none readable (the warning of unreadable_record_warning): 0 and 0.
std::pair<double, std::uint64_t> earlier_legs_of(const std::string& out) {
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(out + "/run.json"));
    if (!j.is_object()) return {0.0, 0};
    const auto number = [&](const char* key) -> std::optional<double> {
      if (j.contains(key) && j[key].is_number() && std::isfinite(j[key].get<double>()) && j[key].get<double>() >= 0)
        return j[key].get<double>();
      return std::nullopt;
    };
    const double wall = number("wall_seconds_total").value_or(number("wall_seconds").value_or(0.0));
    const std::uint64_t legs = j.contains("legs") && j["legs"].is_number_unsigned() ? j["legs"].get<std::uint64_t>() : 1;
    return {wall, legs};
  } catch (const std::exception&) {
    return {0.0, 0};
  }
}

// A restart on another number of ranks than wrote its checkpoint: what then holds ("" on as
// many). Its first step cuts the slabs anew and rebuilds, and sums then come in another
// order: the run goes on correctly, but matches neither rank count's uninterrupted run bit
// for bit.
std::string other_ranks_note(const std::string& engine_state, int ranks) {
  const int written = Simulation::ranks_of_engine_state(engine_state);
  if (written == 0 || written == ranks) return "";
  auto count = [](int n) { return n == 1 ? std::string("one process") : fmt::format("{} ranks", n); };
  return fmt::format("the checkpoint was written on {} and this restart runs on {}: the run goes on "
                     "correctly, but agrees with an uninterrupted run to round-off (with the Richards stage "
                     "to float precision) and drifts apart where the flow amplifies differences, not bit "
                     "for bit as a restart on {} does",
                     count(written), count(ranks), count(written));
}

// Prepares a restart (pfsph run --restart DIR): the directory locked, the case loaded, the
// checkpoint chosen and checked against the case, the simulation read from it; says so.
void prepare_restart(const RunOptions& opt, const Communicator& comm, RunStart& r) {
  r.out = opt.restart_dir;
  r.restarted = true;
  const std::string& out = r.out;
  lock_restart_dir(opt, comm, r);
  // The case as each rank reads it (a gate: every rank read one, and the same one)
  std::vector<std::string> earlier_overrides;
  std::optional<CaseConfig> before;
  {
    std::exception_ptr failed;
    try {
      if (!fs::exists(out + "/case.toml"))
        throw CaseError(fmt::format("{}: not a pfsph run directory (no case.toml)", out));
      earlier_overrides = read_overrides(out);
      before = load_restart_case(opt, earlier_overrides, r);
    } catch (const std::bad_alloc&) {
      throw;
    } catch (...) {
      failed = std::current_exception();
    }
    pass_start_gate(comm, failed, failed ? "" : case_fingerprint(r.cfg), argument_fingerprint(opt));
  }
  const std::optional<CheckpointFile> file = open_checkpoint(out, r.cfg, comm);
  // (the root's reading on every rank: where the ranks' readings differed, their loops would not
  // stay in step)
  r.previous_status = comm.broadcast(comm.root() ? previous_status(out) : std::string());
  // (a case file without [case] name was named after its file when the run started: the run's
  // copy, case.toml, would make it "case"; run.json has the run's name, for the snapshots'
  // CASE_NAME and run.json's own record)
  if (!r.cfg.name_given)
    if (std::string n = comm.broadcast(comm.root() ? recorded_case_name(out) : std::string()); !n.empty())
      r.cfg.name = std::move(n);
  if (comm.root()) std::tie(r.earlier_wall_seconds, r.earlier_legs) = earlier_legs_of(out);
  // (a run.json that is gone or cannot be read is rewritten by the run: said, not silently)
  if (std::string w = comm.broadcast(comm.root() ? unreadable_record_warning(out) : std::string()); !w.empty())
    r.cfg.warnings.push_back(std::move(w));
  r.fell_back = comm.root() && fs::path(file->path()).filename() == "checkpoint.prev.bin";
  const CheckpointMeta& m = file->meta();
  if (before) refuse_end_before_checkpoint(out, opt.overrides, *before, r.cfg, m);
  if (!m.extra_json.empty())  // (checkpoints before session 23 hold none)
    r.finished_checkpoint = check_checkpoint_record(out, r.cfg, *file);
  r.sim = restore_simulation(r.cfg, *file, comm);
  // (a restart may change a source's rate or box: rain above its box's K_s is said again)
  for (std::string& w : r.sim->matrix_source_warnings()) r.cfg.warnings.push_back(std::move(w));
  if (!opt.quiet && comm.root()) {
    std::fprintf(stderr, "pfsph: restarting %s at t = %.6g s, step %llu\n", out.c_str(), m.time,
                 (unsigned long long)m.step);
    if (const std::string note = other_ranks_note(m.engine_state, comm.size()); !note.empty())
      std::fprintf(stderr, "pfsph: note: %s\n", note.c_str());
    // (what earlier legs set stays in force, a failed leg's too: said, each key's last value)
    if (const std::string in_force = overrides_in_force(earlier_overrides, opt.overrides); !in_force.empty())
      std::fprintf(stderr, "pfsph: in force from earlier --set values (%s/overrides.txt): %s\n", out.c_str(),
                   in_force.c_str());
  }
  // (warnings are not progress: --quiet keeps them; run.json lists them too)
  if (comm.root())
    for (const auto& w : r.cfg.warnings) warn(w);
}

// A new run's case, loaded and checked, and its directory (--out, or out/<case name>), refused
// when it holds an earlier run without --force.
void load_new_case(const RunOptions& opt, const Communicator& comm, RunStart& r) {
  std::exception_ptr failed;
  try {
    r.cfg = load_case(opt.case_path, opt.overrides);
    throw_initial_state_error(r.cfg);
    add_run_warnings(r.cfg);
    r.series_every_before = r.cfg.series_every;
    r.out = opt.out_dir.empty() ? "out/" + r.cfg.name : opt.out_dir;
    // (a folder named run.json is no earlier run: NewRunDirectory::prepare refuses it, naming it)
    if (fs::exists(r.out + "/run.json") && !fs::is_directory(r.out + "/run.json") && !opt.force)
      throw CaseError(earlier_run_refusal(r.out));
  } catch (const std::bad_alloc&) {
    throw;
  } catch (...) {
    failed = std::current_exception();
  }
  // (a gate: every rank read the case, the same one, and has looked before the root writes)
  pass_start_gate(comm, failed, failed ? "" : case_fingerprint(r.cfg), argument_fingerprint(opt));
}

// The signal guard of a --force run's build: a signal while the case was built puts the
// earlier run back (the directory as it was) and ends the process by that signal, as before
// anything ran; returns 0 when none came (the same on every rank: a collective).
int end_if_signalled_in_build(const Communicator& comm, const std::string& out, const NewRunDirectory& dir) {
  int sig = g_signal.load();
  if (comm.parallel()) sig = int(comm.max(double(sig)));  // (every rank alike)
  if (!sig) return 0;
  if (comm.root()) dir.undo();
  if (comm.root())
    std::fprintf(stderr, "pfsph: %s while the case was built: the earlier run in %s is put back as it "
                 "was (--force replaced nothing)\n",
                 signal_name(sig), out.c_str());
  std::signal(sig, SIG_DFL);  // (ended by the signal, as before anything ran)
  std::raise(sig);
  return 128 + sig;
}

// Prepares a new run (pfsph run CASE.toml): the case loaded, the directory prepared by the
// root (NewRunDirectory: created, locked, the case copied in, an earlier run set aside under
// --force) and put back if the build fails or a --force run's build is signalled; then the
// case built. Returns the exit code of a run so ended by a signal, none to go on.
std::optional<int> prepare_new_run(const RunOptions& opt, const Communicator& comm, RunStart& r) {
  load_new_case(opt, comm, r);
  const std::string& out = r.out;
  NewRunDirectory& dir = r.new_dir.emplace(out);
  // The root writes; a failure (a path that cannot be a directory) must reach every
  // rank, or the others would wait for it in the build's collectives.
  std::string write_error;
  if (comm.root()) write_error = dir.prepare(opt.case_path, opt.overrides, opt.force, r.lock);
  write_error = comm.broadcast(write_error);
  if (!write_error.empty()) throw std::runtime_error(write_error);
  if (comm.root())  // (warnings are not progress: --quiet keeps them; run.json lists them too)
    for (const auto& w : r.cfg.warnings) warn(w);
  if (!opt.quiet && comm.root()) std::fprintf(stderr, "pfsph: building case %s\n", opt.case_path.c_str());
  // Bad input the build finds (overlapping or empty bodies, particle files) leaves no
  // output behind, like the errors load_case finds, and the directory's case.toml and
  // overrides.txt as they were; so does a signal during the build of a --force run, which
  // would otherwise replace the earlier run with one of 0 steps.
  try {
    r.sim = std::make_unique<Simulation>(r.cfg, comm);
  } catch (...) {
    if (comm.root()) dir.undo();
    throw;
  }
  if (opt.force) {  // (set_aside is the root's; --force is every rank's, for the collective)
    if (const int code = end_if_signalled_in_build(comm, out, dir)) return code;
  }
  if (dir.set_aside() && comm.root()) drop_earlier_run(out);
  // (what only the built particles show; run.json lists it with the case's warnings)
  if (std::string w = r.sim->held_heads_warning(); !w.empty()) {
    if (comm.root()) warn(w);
    r.cfg.warnings.push_back(std::move(w));
  }
  for (std::string& w : r.sim->drainage_warnings()) {
    if (comm.root()) warn(w);
    r.cfg.warnings.push_back(std::move(w));
  }
  for (std::string& w : r.sim->matrix_source_warnings()) {
    if (comm.root()) warn(w);
    r.cfg.warnings.push_back(std::move(w));
  }
  const Diagnostics d = r.sim->diagnostics();
  if (!opt.quiet && comm.root()) {
    std::string ranks;
    if (comm.parallel())
      ranks = fmt::format(" on each of {} ranks (slabs along {})", comm.size(), "xyz"[r.sim->slabs().axis]);
    std::fprintf(stderr, "pfsph: %zu fluid + %zu solid particles, dt = %.3e s, %d thread%s%s, output in %s\n",
                 d.n_fluid, d.n_solid, r.sim->dt(), omp_get_max_threads(), omp_get_max_threads() == 1 ? "" : "s",
                 ranks.c_str(), out.c_str());
  }
  return std::nullopt;
}

// The hardware threads this process may run on (its affinity mask) and the node's online ones.
int allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return std::max(1, omp_get_num_procs());
  return std::max(1, CPU_COUNT(&set));
}
int online_cpus() { return std::max(1, int(sysconf(_SC_NPROCESSORS_ONLN))); }

// This process's affinity mask as a key (the ranks of a node that share one share its cores).
std::uint64_t affinity_key() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 0;
  return std::hash<std::string>{}(std::string(reinterpret_cast<const char*>(&set), sizeof set));
}

// The threads of each rank without --threads. One process: OpenMP's default (OMP_NUM_THREADS,
// else every hardware thread it may run on). Under mpirun the ranks of a node share its
// cores (each taking them all, they fought for them): without OMP_NUM_THREADS each takes its
// share, the hardware threads its affinity mask allows divided by the ranks on the node with
// the same mask (mpirun --bind-to none, or a batch system's cpuset of the job's cores: every
// rank of the node; each bound to cores of its own: 1); at least 1. 0: OpenMP's default stands.
int default_rank_threads(int ranks_on_node, int ranks_sharing_mask) {
  if (ranks_on_node <= 1) return 0;
  if (const char* v = std::getenv("OMP_NUM_THREADS"); v && *v) return 0;
  return std::max(1, allowed_cpus() / std::max(1, ranks_sharing_mask));
}

// Several ranks: the warning, by the root, that a node's ranks run more threads than it has
// hardware threads (each thread then waits for a core: the run slows down many times).
// Not for one thread per rank: more ranks than cores is mpirun's own choice (--oversubscribe).
// Collective.
void warn_oversubscribed(const Communicator& comm, int ranks_on_node) {
  const int threads = omp_get_max_threads(), cpus = online_cpus();
  std::string mine;
  if (threads > 1 && ranks_on_node * threads > cpus)
    mine = fmt::format("{} ranks on a node x {} thread{} each = {} threads, but the node has {} hardware "
                       "threads: the ranks wait for each other's cores; give --threads {} (or fewer ranks "
                       "per node)",
                       ranks_on_node, threads, threads == 1 ? "" : "s", ranks_on_node * threads, cpus,
                       std::max(1, cpus / ranks_on_node));
  for (const std::string& w : comm.gather(mine))
    if (!w.empty()) {
      warn(w);  // (run.json lists it, as every printed warning)
      break;    // (one node's numbers say it)
    }
}

}  // namespace

int run_case(const RunOptions& opt) {
  // A closed pipe on stderr (`pfsph run ... 2>&1 | head`, a `tee` that died) must not end
  // the run: its messages are lost, the run and its files are not.
  std::signal(SIGPIPE, SIG_IGN);
  g_starting.store(true);
  install_stop_signals();
  const StartSignals start_signals;
  // Several ranks (mpirun): every rank reads the case (and the checkpoint), builds and runs;
  // the root alone writes. Bad input is found by every rank alike (exit 2 on each, the
  // root's message printed); an error one rank meets alone during the run ends them all.
  const Communicator comm = Communicator::world();
  const int ranks_on_node = comm.ranks_on_node();
  const int ranks_sharing_mask = comm.ranks_on_node_with(affinity_key());
  if (opt.threads > 0)
    omp_set_num_threads(opt.threads);
  else if (const int share = default_rank_threads(ranks_on_node, ranks_sharing_mask); share > 0)
    omp_set_num_threads(share);
  if (comm.parallel()) warn_oversubscribed(comm, ranks_on_node);
  g_root.store(comm.root());
  auto error = [&comm](const char* what) {
    if (comm.root()) std::fprintf(stderr, "pfsph: error: %s\n", what);
    return 2;
  };
  RunStart r;
  try {
    if (!opt.restart_dir.empty()) {
      try {
        prepare_restart(opt, comm, r);
      } catch (...) {
        // (a refused restart leaves the directory as it was: a lock file it made goes again)
        std::error_code ec;
        if (r.lock.created()) fs::remove(fs::path(r.out) / kRunLockFile, ec);
        throw;
      }
    } else if (const std::optional<int> code = prepare_new_run(opt, comm, r)) {
      return *code;  // (a signal during a --force run's build: the earlier run is put back)
    }
  } catch (const std::bad_alloc&) {
    const std::string msg = fmt::format("out of memory while {} {}: the case needs more memory than this "
                                        "machine gives; `pfsph check` reports its particles and memory "
                                        "(a larger particles.dx or a smaller domain needs less)",
                                        r.restarted ? "restarting" : "building",
                                        r.restarted ? opt.restart_dir : opt.case_path);
    if (!comm.parallel()) return error(msg.c_str());
    // (one rank may run out alone while the others wait for it in a collective: end them all)
    std::fprintf(stderr, "pfsph: error on rank %d: %s\n", comm.rank(), msg.c_str());
    comm.abort(2);
  } catch (const std::length_error& e) {
    // (a size one rank's share alone exceeds, as the range table's 2^32: ended alike)
    if (!comm.parallel()) return error(e.what());
    std::fprintf(stderr, "pfsph: error on rank %d: %s\n", comm.rank(), e.what());
    comm.abort(2);
  } catch (const StartRefused&) {
    return 2;  // (the root said why)
  } catch (const std::exception& e) {
    return error(e.what());
  }
  try {
    Run run(opt, r.cfg, r.out);
    if (r.fell_back) run.restarted_from_fallback();
    if (r.restarted)
      run.restarted_from_finished(r.finished_checkpoint.value_or(r.previous_status == "finished"), r.previous_status);
    run.series_every_before(r.series_every_before);
    run.earlier_legs(r.earlier_wall_seconds, r.earlier_legs);
    // (a start refused by its outputs leaves no .pfsph.lock it made, as a refusal before does;
    // a new run's directory is put back as before the run, removed if the run made it)
    run.on_start_refused([&r] {
      std::error_code ec;
      if (r.new_dir) r.new_dir->undo();
      else if (r.lock.created()) fs::remove(fs::path(r.out) / kRunLockFile, ec);
    });
    return run.execute(std::move(r.sim), r.restarted);
  } catch (const std::exception& e) {
    if (!comm.parallel()) return error(e.what());
    std::fprintf(stderr, "pfsph: error on rank %d: %s\n", comm.rank(), e.what());
    comm.abort(2);
  }
}

}  // namespace pfsph

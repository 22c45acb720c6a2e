#pragma once
// What the analyze commands read: a snapshot and the run directory it lies in (its case at the
// snapshot's time, the solids of its first snapshot), a run's snapshot series with the
// resolved case of its run.json, and the values of that case.
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "analysis/front_tracking.hpp"
#include "core/vec3.hpp"
#include "io/case_file.hpp"
#include "io/run_overrides.hpp"
#include "io/vtk.hpp"

namespace pfsph::cli {

// ---- one snapshot and its run directory ---------------------------------------------------

// The run directory a snapshot belongs to: the folder of <run>/snapshots/snap_*.vtu (or the
// snapshot's own) that holds case.toml; empty when there is none.
std::filesystem::path run_dir_of_snapshot(const std::string& snapshot);

// The files `pfsph run` writes or reads in a run directory (case.toml, overrides.txt, the
// checkpoints, ...), for check_outputs: an analysis output must not replace one (a run whose
// case.toml became a CSV can be neither analysed nor restarted).
std::vector<std::pair<std::string, std::string>> run_files(const std::filesystem::path& dir);

// The inputs of a single-snapshot analysis: the snapshot, --case, and the files of the run
// directory it lies in.
std::vector<std::pair<std::string, std::string>> snapshot_inputs(const std::string& snapshot,
                                                                 const std::string& case_path);

// The cases of a run at the times of its snapshots: <run>/case.toml with the overrides in
// force at each time (a restart's --set values apply after its time, io/run_overrides.hpp),
// or --case at every time. Loaded once per restart segment.
class RunCases {
 public:
  RunCases(const std::string& snapshot, const std::string& case_override);
  const CaseConfig& at(double t);

 private:
  std::string case_path_;
  std::vector<OverrideSegment> segments_;  // (empty with --case)
  std::vector<std::string> none_;
  std::deque<std::pair<const std::vector<std::string>*, CaseConfig>> loaded_;  // (a deque: references stay)
};

// The case a snapshot at time t belongs to (RunCases).
CaseConfig case_of_snapshot(const std::string& snapshot, const std::string& case_override, double t);

// A snapshot the analyses can read: read_vtu's checks and a type per particle.
Snapshot read_snapshot(const std::string& path);

// A snapshot read alone (not from a run's list): without TIME field data (a file pfsph run did
// not write, or one edited) its time is taken as 0 s, and this says so, naming the file;
// empty when it has its TIME.
std::string missing_time_warning(const Snapshot& s, const std::string& path);

// The per-particle `material` array where an analysis reads the solids' materials (`what`:
// what for): a snapshot without one has its solids taken as material 0, right for a case of
// one [[material]] (n_materials <= 1); with more, and solids in the snapshot, an error naming
// the file and the count.
void require_materials(const Snapshot& s, const std::string& path, std::size_t n_materials, const char* what);

// The fluid particles of a snapshot (type 0): their indices in it and their positions.
struct FluidOf {
  std::vector<std::size_t> idx;
  std::vector<Vec3> position;
};
FluidOf fluid_of(const Snapshot& s);

// The Float32 array `name` with `comps` components, checked finite at the particles `idx`
// (the ones an analysis reads; a run's snapshots hold finite values there, its
// unstable_state.vtu may not); null when the snapshot has no such array.
const SnapshotField* finite_field(const Snapshot& s, const std::string& path, const char* name, int comps,
                                  const std::vector<std::size_t>& idx);
// The 3-component array `name` at the particles `idx` (finite_field); empty without it.
std::vector<Vec3> field_vec3(const Snapshot& s, const std::string& path, const char* name,
                             const std::vector<std::size_t>& idx);

// The first snapshot of the run a snapshot belongs to (RUN/snapshots.pvd's first entry);
// empty when there is no such run or list.
std::string first_snapshot_of(const std::string& snap_path);

// Whether material m of cfg is an impermeable one (the solids a run with
// output.solids_every_snapshot = false writes only in its first snapshot).
bool impermeable(const CaseConfig& cfg, std::uint16_t m);

// Whether a body of cfg may hold impermeable solids: a solid body of such a material, a file
// body whose types map a label to one, or one that names its types in the file (by material
// name) in a case that has one.
bool may_hold_impermeable(const CaseConfig& cfg);

// With output.solids_every_snapshot = false a run writes its solids (which do not move) only
// in its first snapshot, later ones keep just the porous solids: a later snapshot of a case
// with solid bodies takes them from the run's first snapshot (RUN/snapshots.pvd), so that the
// wall forces and the near-wall warning are not silently lost. Returns a warning when they
// are missing and cannot be found there; empty otherwise. The merged snapshot holds this
// one's fluid, then the first one's solids, with their ids and the point arrays (velocity,
// ...) that both snapshots have; an array only one of them has is left out.
// With `cache` (a series of one run's snapshots) the first snapshot is read once and its
// "solids: N from the run's first snapshot" line printed once.
struct FirstSnapshotCache {
  std::string path;
  std::optional<Snapshot> first;
  bool said = false;
};
std::string add_first_snapshot_solids(Snapshot& s, const std::string& snap_path, const CaseConfig& cfg,
                                      FirstSnapshotCache* cache = nullptr);

// ---- the snapshot series of a run directory (analyze front, sliding, contact-angle over a run,
// infiltration, head-profile) -----------------------------------------------------------------

// A run's snapshot list (RUN_DIR/snapshots.pvd, or a .pvd given directly) and its resolved case
// from run.json ("case"), when present.
struct RunSeries {
  std::string dir, pvd, json_path;                        // json_path: RUN/run.json
  std::vector<std::pair<double, std::string>> snapshots;  // (time, path)
  nlohmann::json cas;                                     // null without run.json
  // The files read, for check_outputs.
  std::vector<std::pair<std::string, std::string>> inputs() const;
};

RunSeries load_run_series(const std::string& run);
// Snapshot k of r (read_snapshot), its TIME checked against the list's timestep: a snapshot
// without TIME takes the list's; one whose TIME differs (a .pvd edited, or a snapshot
// replaced by another one) is an error naming the .pvd, the file and both times.
Snapshot read_listed_snapshot(const RunSeries& r, std::size_t k);
// "the run's N snapshots span t = a .. b s", for messages.
std::string run_times_text(const RunSeries& r);
// Throws, naming `run_arg` (the argument as given), the window and the run's times, when no
// snapshot of r lies in [t_from, t_to] (--from, --to).
void require_snapshots_in_window(const RunSeries& r, const std::string& run_arg, double t_from, double t_to);
// A run directory whose run.json holds the resolved case (the matrix analyses need it).
RunSeries load_run_with_case(const std::string& dir);

// The run.json readers: a key that is absent gives the default; one of the wrong type is an
// error naming run.json and the key (never a JSON library message).
[[noreturn]] void bad_key(const RunSeries& r, const std::string& key, const char* expected);
// run.json's case.a.b, or null when run.json or the key is absent.
nlohmann::json case_key(const RunSeries& r, const char* a, const char* b);
// case.a.b as a number (> 0 with `positive`), or `fallback` when absent.
double case_number(const RunSeries& r, const char* a, const char* b, double fallback, bool positive = false);
// v as three numbers (ok: whether it is an array of three numbers).
Vec3 vec3_of(const nlohmann::json& v, bool& ok);
Vec3 case_vec3(const RunSeries& r, const char* a, const char* b, Vec3 fallback);
// domain.periodic per axis (none when absent).
std::array<bool, 3> case_periodic(const RunSeries& r);
// domain.lo or .hi, which a periodic axis needs.
Vec3 case_domain(const RunSeries& r, const char* b);
// Gravity of a run at time t: gravity.g, or with a gravity.g_schedule (time-dependent g,
// docs/case-format.md) its piecewise-linear value at t (the end values outside the points).
Vec3 case_gravity_at(const RunSeries& r, double t);
// A scalar of run.json's case at time t: its "<key>_schedule" when it has one (time-dependent
// values, docs/case-format.md), else its value.
double case_number_at(const RunSeries& r, const char* a, const char* b, double t, double fallback);
// The case in force at time t, where a restart changed values: a copy of r (without its
// snapshot list) holding case.toml with the overrides of that time.
RunSeries case_at(const RunSeries& r, double t);

// The gravity a run's default axis follows: at the last snapshot's time (a gravity.g_schedule,
// e.g. g switched on after a start at g = 0: static g alone would be 0), or, when it is 0
// there, the first nonzero point of the schedule; 0 when the run has none.
Vec3 run_gravity(const RunSeries& run);

// `text` (an axis with a sign), or else the axis of gravity's largest component pointing along
// gravity (down) or against it (up); an error without gravity (run_gravity).
AxisDirection axis_or_gravity(const std::string& text, const RunSeries& run, bool up);

// The warning for a given --axis `text` that points the wrong way under the run's gravity
// (run_gravity): against gravity for a down axis (up = false), along it for an up axis (the
// axis's unit vector . g > 0), or perpendicular to it; `meant` says what the axis should be,
// the consequences what the results then are. Empty when there is no such thing, no --axis
// or no gravity. (A warning, not an error: a run may really be measured so.)
std::string axis_gravity_warning(const std::string& text, const RunSeries& run, bool up, const char* meant,
                                 const char* consequence_against, const char* consequence_across);

// A time option's value t (`--at`) against the times of a run (its snapshots', its series
// rows; `what` names them): an error naming the option, `what` and their range when t lies
// outside [first, last] by more than half the interval next to that end (with one time: by
// more than 1e-9 of it); else t, moved onto [first, last].
double clamp_to_times(const char* option, double t, std::vector<double> times, const std::string& what);

// Porous flags of a snapshot's particles from the run's materials (run.json: material[k].porous).
// A snapshot without a `material` array: require_materials.
std::vector<std::uint8_t> porous_flags(const Snapshot& s, const RunSeries& run, const std::string& path);

}  // namespace pfsph::cli

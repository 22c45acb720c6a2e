// What the analyze commands read (run_inputs.hpp).
#include "analyze/run_inputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <stdexcept>

#include "analyze/outputs.hpp"
#include "io/atomic_file.hpp"
#include "io/run_files.hpp"
#include "cli_checks.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

// The run directory a snapshot belongs to: the folder of <run>/snapshots/snap_*.vtu (or the
// snapshot's own) that holds case.toml; empty when there is none.
fs::path run_dir_of_snapshot(const std::string& snapshot) {
  fs::path dir = fs::absolute(fs::path(snapshot)).parent_path();  // (a bare name: this folder)
  for (int up = 0; up < 2; ++up, dir = dir.parent_path())
    if (fs::exists(dir / "case.toml")) return dir;
  return {};
}

// The files `pfsph run` writes or reads in a run directory (case.toml, overrides.txt, the
// checkpoints, ...), for check_outputs: an analysis output must not replace one (a run whose
// case.toml became a CSV can be neither analysed nor restarted).
std::vector<std::pair<std::string, std::string>> run_files(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> v;
  if (dir.empty()) return v;
  for (const char* name : kRunDirectoryFiles) v.emplace_back("run's file", (dir / name).string());
  v.emplace_back("run's file", (dir / kRunLockFile).string());
  return v;
}

// The inputs of a single-snapshot analysis: the snapshot, --case, and the files of the run
// directory it lies in.
std::vector<std::pair<std::string, std::string>> snapshot_inputs(const std::string& snapshot,
                                                                 const std::string& case_path) {
  auto v = run_files(run_dir_of_snapshot(snapshot));
  v.emplace_back("snapshot", snapshot);
  v.emplace_back("--case", case_path);
  return v;
}

// The cases of a run at the times of its snapshots: <run>/case.toml with the overrides in
// force at each time (a restart's --set values apply after its time, io/run_overrides.hpp),
// or --case at every time. Loaded once per restart segment.
RunCases::RunCases(const std::string& snapshot, const std::string& case_override) {
  if (!case_override.empty()) {
    case_path_ = case_override;
    return;
  }
  const fs::path dir = run_dir_of_snapshot(snapshot);
  if (dir.empty())
    throw std::runtime_error(fmt::format(
        "{}: cannot find the run's case.toml next to the snapshot or one folder up; pass --case FILE", snapshot));
  case_path_ = (dir / "case.toml").string();
  segments_ = read_override_segments((dir / "overrides.txt").string(), /*required=*/false);
}
const CaseConfig& RunCases::at(double t) {
  const std::vector<std::string>* lines = segments_.empty() ? &none_ : &overrides_at(segments_, t);
  for (const auto& [key, cfg] : loaded_)
    if (key == lines) return cfg;
  loaded_.emplace_back(lines, load_case(case_path_, *lines));
  return loaded_.back().second;
}

// The case a snapshot at time t belongs to (RunCases).
CaseConfig case_of_snapshot(const std::string& snapshot, const std::string& case_override, double t) {
  return RunCases(snapshot, case_override).at(t);
}

// A snapshot the analyses can read: read_vtu's checks and a type per particle.
Snapshot read_snapshot(const std::string& path) {
  Snapshot s = read_vtu(path);
  if (s.type.size() != s.position.size()) throw std::runtime_error(path + ": no per-particle 'type' array");
  return s;
}

std::string missing_time_warning(const Snapshot& s, const std::string& path) {
  if (s.has_time) return "";
  return fmt::format("{}: no TIME field data (the snapshot's time, which pfsph run writes): its time is taken as "
                     "0 s, and the case's scheduled values at t = 0",
                     path);
}

void require_materials(const Snapshot& s, const std::string& path, std::size_t n_materials, const char* what) {
  if (s.material.size() == s.position.size() || n_materials <= 1) return;
  const std::size_t n_solid = s.type.size() - std::size_t(std::count(s.type.begin(), s.type.end(), 0));
  if (n_solid == 0) return;
  throw std::runtime_error(fmt::format("{}: no per-particle 'material' array, and the case has {} [[material]]: "
                                       "expected one (UInt16, as pfsph run writes it) to tell its {} solid "
                                       "particles' materials apart ({})",
                                       path, n_materials, n_solid, what));
}

FluidOf fluid_of(const Snapshot& s) {
  FluidOf f;
  for (std::size_t i = 0; i < s.position.size(); ++i)
    if (s.type[i] == 0) {
      f.idx.push_back(i);
      f.position.push_back(s.position[i]);
    }
  return f;
}

// The Float32 array `name` with `comps` components, checked finite at the particles `idx`
// (the ones an analysis reads; a run's snapshots hold finite values there, its
// unstable_state.vtu may not); null when the snapshot has no such array.
const SnapshotField* finite_field(const Snapshot& s, const std::string& path, const char* name, int comps,
                                  const std::vector<std::size_t>& idx) {
  const auto it = s.fields.find(name);
  if (it == s.fields.end() || it->second.components != comps) return nullptr;
  for (std::size_t i : idx)
    for (int c = 0; c < comps; ++c)
      if (!std::isfinite(it->second.values[comps * i + c]))
        throw std::runtime_error(fmt::format("{}: array '{}' holds {} at particle {}: the state of a run "
                                             "that became unstable?",
                                             path, name, it->second.values[comps * i + c], i));
  return &it->second;
}

std::vector<Vec3> field_vec3(const Snapshot& s, const std::string& path, const char* name,
                             const std::vector<std::size_t>& idx) {
  std::vector<Vec3> out;
  const SnapshotField* f = finite_field(s, path, name, 3, idx);
  if (!f) return out;
  for (std::size_t i : idx) {
    const float* v = &f->values[3 * i];
    out.push_back({v[0], v[1], v[2]});
  }
  return out;
}

// The first snapshot of the run a snapshot belongs to (RUN/snapshots.pvd's first entry);
// empty when there is no such run or list.
std::string first_snapshot_of(const std::string& snap_path) {
  const fs::path dir = run_dir_of_snapshot(snap_path);
  if (dir.empty() || !fs::exists(dir / "snapshots.pvd")) return "";
  const PvdCollection pvd = PvdCollection::load((dir / "snapshots.pvd").string());
  return pvd.entries().empty() ? "" : (dir / pvd.entries().front().second).string();
}

bool impermeable(const CaseConfig& cfg, std::uint16_t m) { return m < cfg.materials.size() && !cfg.materials[m].porous; }

bool may_hold_impermeable(const CaseConfig& cfg) {
  bool any = false;
  for (std::size_t m = 0; m < cfg.materials.size(); ++m) any = any || !cfg.materials[m].porous;
  for (const BodySpec& b : cfg.bodies) {
    if (b.kind == "solid" && impermeable(cfg, b.material_index)) return true;
    if (b.shape != "file" || b.file.kind_given) continue;
    if (b.file.types.empty() && any) return true;
    for (const auto& [label, role] : b.file.types)
      for (const SolidMaterial& m : cfg.materials)
        if (m.name == role && !m.porous) return true;
  }
  return false;
}

// With output.solids_every_snapshot = false a run writes its solids (which do not move) only
// in its first snapshot, later ones keep just the porous solids: a later snapshot of a case
// with solid bodies takes them from the run's first snapshot (RUN/snapshots.pvd), so that the
// wall forces and the near-wall warning are not silently lost. Returns a warning when they
// are missing and cannot be found there; empty otherwise.
std::string add_first_snapshot_solids(Snapshot& s, const std::string& snap_path, const CaseConfig& cfg,
                                      FirstSnapshotCache* cache) {
  std::size_t n_solid = 0;
  for (std::uint8_t t : s.type) n_solid += t != 0;
  if (!may_hold_impermeable(cfg) || (cfg.write_solids_every_snapshot && n_solid > 0)) return "";
  const std::string first = first_snapshot_of(snap_path);
  std::error_code ec;
  if (!first.empty() && !fs::equivalent(first, snap_path, ec)) {
    std::optional<Snapshot> own;
    if (cache && !(cache->first && cache->path == first)) {
      cache->first = read_snapshot(first);
      cache->path = first;
    }
    if (!cache) own = read_snapshot(first);
    const Snapshot& f = cache ? *cache->first : *own;
    std::size_t f_solid = 0;
    for (std::uint8_t t : f.type) f_solid += t != 0;
    if (f_solid > n_solid) {
      // (this snapshot's fluid, the first one's solids: the porous ones are in both)
      // (the ids and the point arrays both snapshots have, e.g. velocity for pfsph export,
      // are merged alike; an array only one of them has is left out)
      Snapshot m;
      m.time = s.time;
      m.step = s.step;
      m.has_time = s.has_time;
      const bool ids = s.id.size() == s.position.size() && f.id.size() == f.position.size();
      for (const auto& [name, field] : s.fields) {
        const auto it = f.fields.find(name);
        if (it != f.fields.end() && it->second.components == field.components)
          m.fields[name] = SnapshotField{name, field.components, {}};
      }
      for (int from = 0; from < 2; ++from) {
        const Snapshot& src = from == 0 ? s : f;
        for (std::size_t i = 0; i < src.position.size(); ++i) {
          if ((src.type[i] == 0) != (from == 0)) continue;
          m.position.push_back(src.position[i]);
          m.type.push_back(src.type[i]);
          m.material.push_back(src.material.empty() ? 0 : src.material[i]);
          if (ids) m.id.push_back(src.id[i]);
          for (auto& [name, field] : m.fields) {
            const SnapshotField& from_field = src.fields.at(name);
            const std::size_t c = std::size_t(field.components);
            field.values.insert(field.values.end(), from_field.values.begin() + c * i,
                                from_field.values.begin() + c * (i + 1));
          }
        }
      }
      s = std::move(m);
      if (!cache || !cache->said)
        say("solids: %zu from the run's first snapshot %s (output.solids_every_snapshot = false)\n", f_solid,
                    first.c_str());
      if (cache) cache->said = true;
      return "";
    }
  }
  if (n_solid > 0) return "";
  return fmt::format("{} holds no solid particles, but the case has solid bodies (output.solids_every_snapshot = "
                     "false writes them only in a run's first snapshot{}): P_virial leaves out the wall forces "
                     "and the droplet is not checked for touching a wall",
                     snap_path, first.empty() ? ", and no RUN/snapshots.pvd names one" : ", which has none either");
}

// ---- analyze front / sliding: the snapshot series of a run directory ----------------------

// A run's snapshot list (RUN_DIR/snapshots.pvd, or a .pvd given directly) and its resolved case
// from run.json ("case"), when present.
// The files read, for check_outputs.
std::vector<std::pair<std::string, std::string>> RunSeries::inputs() const {
  std::vector<std::pair<std::string, std::string>> v = {
      {"run's", pvd}, {"run's", json_path}, {"run's", (fs::path(dir) / "series.csv").string()}};
  for (auto& f : run_files(fs::path(dir).empty() ? fs::path(".") : fs::path(dir))) v.push_back(std::move(f));
  for (const auto& sn : snapshots) v.emplace_back("snapshot", sn.second);
  return v;
}

RunSeries load_run_series(const std::string& run) {
  RunSeries r;
  fs::path pvd = run;
  if (fs::is_directory(pvd)) pvd /= "snapshots.pvd";
  if (!fs::exists(pvd))
    throw std::runtime_error(fmt::format("{}: no snapshots.pvd (give a run directory or a .pvd file)", run));
  // (a snapshot where the command reads a run's history: said so, not a .pvd parse error)
  if (!fs::is_directory(run) && pvd.extension() != ".pvd")
    throw std::runtime_error(fmt::format("{}: expected a run directory or its snapshots.pvd (this command reads "
                                         "the run's snapshots over time), got a {} file",
                                         run, pvd.extension().empty() ? "non-.pvd" : pvd.extension().string()));
  r.dir = pvd.parent_path().string();
  r.pvd = pvd.string();
  const PvdCollection pvd_list = PvdCollection::load(pvd.string());
  std::map<std::string, double> listed;  // file -> its timestep (a file listed twice would count twice)
  for (const auto& [t, file] : pvd_list.entries()) {
    if (!std::isfinite(t))
      throw std::runtime_error(fmt::format("{}: the timestep of {} is {}, not a finite time", pvd.string(), file, t));
    if (const auto [it, fresh] = listed.emplace(file, t); !fresh)
      throw std::runtime_error(fmt::format("{}: lists {} twice (at t = {:.6g} s and t = {:.6g} s): expected each "
                                           "snapshot once, as pfsph run writes the list",
                                           pvd.string(), file, it->second, t));
    // (a run writes its list in time order and a restart refuses one out of order; an edited
    // or damaged list would give the windows and rates of other snapshots)
    if (!r.snapshots.empty() && t < r.snapshots.back().first)
      throw std::runtime_error(fmt::format("{}: lists {} at t = {:.6g} s after {} at t = {:.6g} s: expected the "
                                           "snapshots in time order, as pfsph run writes the list (this one is "
                                           "edited or damaged)",
                                           pvd.string(), file, t, fs::path(r.snapshots.back().second).filename().string(),
                                           r.snapshots.back().first));
    r.snapshots.emplace_back(t, (pvd.parent_path() / file).string());
  }
  if (r.snapshots.empty()) throw std::runtime_error(pvd.string() + ": lists no snapshots");
  const fs::path rj = pvd.parent_path() / "run.json";
  r.json_path = rj.string();
  if (fs::exists(rj)) {
    require_regular_file(rj.string());  // (a FIFO would block the open below for ever)
    std::ifstream f(rj);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(f);
    } catch (const std::exception& e) {
      // (the parser's text without its "[json.exception.parse_error.101] " tag)
      const std::string what = e.what(), tag_end = "] ";
      const std::size_t k = what.find(tag_end);
      throw std::runtime_error(fmt::format("{}: not JSON: {}", rj.string(),
                                           k == std::string::npos ? what : what.substr(k + tag_end.size())));
    }
    if (!j.is_object()) throw std::runtime_error(rj.string() + ": expected a JSON object");
    r.cas = j.value("case", nlohmann::json());
    if (!r.cas.is_null() && !r.cas.is_object()) throw std::runtime_error(rj.string() + ": case: expected an object");
  }
  return r;
}

// Snapshot k of the list, its TIME against the list's timestep (run_inputs.hpp). The other
// inconsistencies of a .pvd (a timestep that is no finite time, a file listed twice) are
// refused too: which of the two times is the snapshot's cannot be told, and the window
// (--from/--to, the list's times) and the rates (the snapshots' own) would disagree.
Snapshot read_listed_snapshot(const RunSeries& r, std::size_t k) {
  const auto& [t_listed, path] = r.snapshots.at(k);
  Snapshot s = read_snapshot(path);
  if (!s.has_time) {
    s.time = t_listed;  // (a file without TIME: the list's time)
    return s;
  }
  // (within 1e-6 of it: a list saved again with fewer digits is still the run's)
  const double tol = 1e-6 * std::max(std::abs(t_listed), std::abs(s.time)) + 1e-15;
  if (!(std::abs(s.time - t_listed) <= tol))
    throw std::runtime_error(fmt::format("{}: lists {} at t = {} s (its timestep), but the snapshot's TIME is {} s: "
                                         "expected the same time (the .pvd edited, or the snapshot replaced by "
                                         "another)",
                                         r.pvd, path, t_listed, s.time));
  return s;
}

// A run directory whose run.json holds the resolved case (the matrix analyses need it).
RunSeries load_run_with_case(const std::string& dir) {
  RunSeries run = load_run_series(dir);
  if (!run.cas.is_object())
    throw std::runtime_error(run.dir + ": no run.json (the analysis needs the run's resolved case)");
  return run;
}

// The run.json readers: a key that is absent gives the default; one of the wrong type is an
// error naming run.json and the key (never a JSON library message).
[[noreturn]] void bad_key(const RunSeries& r, const std::string& key, const char* expected) {
  throw std::runtime_error(fmt::format("{}: case.{}: expected {}", r.json_path, key, expected));
}

// run.json's case.a.b, or null when run.json or the key is absent.
nlohmann::json case_key(const RunSeries& r, const char* a, const char* b) {
  if (!r.cas.is_object() || !r.cas.contains(a)) return nullptr;
  const nlohmann::json& t = r.cas[a];
  if (!t.is_object()) bad_key(r, a, "an object");
  return t.contains(b) ? t[b] : nullptr;
}

// case.a.b as a number (> 0 with `positive`), or `fallback` when absent.
double case_number(const RunSeries& r, const char* a, const char* b, double fallback, bool positive) {
  const nlohmann::json v = case_key(r, a, b);
  if (v.is_null()) return fallback;
  if (!v.is_number() || (positive && !(v.get<double>() > 0)))
    bad_key(r, fmt::format("{}.{}", a, b), positive ? "a number > 0" : "a number");
  return v.get<double>();
}

Vec3 vec3_of(const nlohmann::json& v, bool& ok) {
  ok = v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() && v[2].is_number();
  return ok ? Vec3{v[0].get<double>(), v[1].get<double>(), v[2].get<double>()} : Vec3{};
}

Vec3 case_vec3(const RunSeries& r, const char* a, const char* b, Vec3 fallback) {
  const nlohmann::json v = case_key(r, a, b);
  if (v.is_null()) return fallback;
  bool ok = false;
  const Vec3 e = vec3_of(v, ok);
  if (!ok) bad_key(r, fmt::format("{}.{}", a, b), "an array of three numbers");
  return e;
}

// domain.periodic per axis (none when absent).
std::array<bool, 3> case_periodic(const RunSeries& r) {
  const nlohmann::json v = case_key(r, "domain", "periodic");
  if (v.is_null()) return {false, false, false};
  if (!(v.is_array() && v.size() == 3 && v[0].is_boolean() && v[1].is_boolean() && v[2].is_boolean()))
    bad_key(r, "domain.periodic", "an array of three booleans");
  return {v[0].get<bool>(), v[1].get<bool>(), v[2].get<bool>()};
}

// domain.lo or .hi, which a periodic axis needs.
Vec3 case_domain(const RunSeries& r, const char* b) {
  if (case_key(r, "domain", b).is_null()) bad_key(r, std::string("domain.") + b, "an array of three numbers (a periodic axis needs the domain)");
  return case_vec3(r, "domain", b, {});
}

// Gravity of a run at time t: gravity.g, or with a gravity.g_schedule (time-dependent g,
// docs/case-format.md) its piecewise-linear value at t (the end values outside the points).
Vec3 case_gravity_at(const RunSeries& r, double t) {
  const Vec3 g0 = case_vec3(r, "gravity", "g", Vec3{0, -9.81, 0});
  const nlohmann::json pts = case_key(r, "gravity", "g_schedule");
  if (pts.is_null()) return g0;
  if (!pts.is_array()) bad_key(r, "gravity.g_schedule", "an array of [time, [gx, gy, gz]] points");
  if (pts.empty()) return g0;
  auto point = [&](std::size_t k, double& tk) {
    bool ok = pts[k].is_array() && pts[k].size() == 2 && pts[k][0].is_number();
    const Vec3 g = ok ? vec3_of(pts[k][1], ok) : Vec3{};
    if (!ok) bad_key(r, "gravity.g_schedule", "an array of [time, [gx, gy, gz]] points");
    tk = pts[k][0].get<double>();
    return g;
  };
  double t0, t1;
  Vec3 a = point(0, t0);
  if (t <= t0) return a;
  for (std::size_t k = 1; k < pts.size(); ++k) {
    const Vec3 b = point(k, t1);
    if (t <= t1) return a + ((t - t0) / (t1 - t0)) * (b - a);
    a = b;
    t0 = t1;
  }
  return a;
}

// A scalar of run.json's case at time t: its "<key>_schedule" when it has one (time-dependent
// values, docs/case-format.md), else its value.
double case_number_at(const RunSeries& r, const char* a, const char* b, double t, double fallback) {
  const double v = case_number(r, a, b, fallback, /*positive=*/true);
  const std::string key = std::string(b) + "_schedule";
  const nlohmann::json pts = case_key(r, a, key.c_str());
  if (pts.is_null()) return v;
  const std::string name = fmt::format("{}.{}", a, key);
  if (!pts.is_array()) bad_key(r, name, "an array of [time, value] points");
  if (pts.empty()) return v;
  TimeSeries s;
  for (const auto& pt : pts) {
    if (!(pt.is_array() && pt.size() == 2 && pt[0].is_number() && pt[1].is_number()))
      bad_key(r, name, "an array of [time, value] points");
    s.emplace_back(pt[0].get<double>(), pt[1].get<double>());
  }
  return piecewise_linear(s, t);
}

// run.json's case is the one after the run's last restart. When a restart changed values
// (restart markers in overrides.txt, io/run_overrides.hpp), the case in force at time t is
// case.toml with the overrides of that time: a copy of r (without its snapshot list) holding
// that case as case_to_json gives it, the layout of run.json's "case".
RunSeries case_at(const RunSeries& r, double t) {
  RunSeries v;
  v.dir = r.dir;
  v.pvd = r.pvd;
  v.json_path = r.json_path;
  v.cas = r.cas;
  const fs::path dir = r.dir.empty() ? fs::path(".") : fs::path(r.dir);
  const fs::path toml = dir / "case.toml";
  if (!v.cas.is_object() || !fs::exists(toml)) return v;  // (no run.json: the defaults)
  const std::vector<OverrideSegment> segments =
      read_override_segments((dir / "overrides.txt").string(), /*required=*/false);
  const std::vector<std::string>& lines = overrides_at(segments, t);
  if (&lines == &segments.back().lines) return v;  // (the last segment's: run.json's case)
  try {
    v.cas = case_to_json(load_case(toml.string(), lines));
    v.json_path = toml.string() + " (with the overrides of t = " + fmt::format("{:g}", t) + " s)";
  } catch (const CaseError& e) {
    std::fprintf(stderr,
                 "pfsph: warning: %s; the values of run.json (those after the last restart) are used at "
                 "t = %.6g s too\n",
                 e.what(), t);
  }
  return v;
}

// The gravity a run's default axis follows: at the last snapshot's time (a gravity.g_schedule,
// e.g. g switched on after a start at g = 0: static g alone would be 0), or, when it is 0
// there, the first nonzero point of the schedule; 0 when the run has none.
Vec3 run_gravity(const RunSeries& run) {
  const double t_last = run.snapshots.back().first;
  const RunSeries then = case_at(run, t_last);
  Vec3 g = case_gravity_at(then, t_last);
  if (const nlohmann::json pts = case_key(then, "gravity", "g_schedule"); !(norm(g) > 0) && pts.is_array())
    for (std::size_t k = 0; k < pts.size() && !(norm(g) > 0); ++k)
      if (pts[k].is_array() && !pts[k].empty() && pts[k][0].is_number())
        g = case_gravity_at(then, pts[k][0].get<double>());
  return g;
}

// `text` (an axis with a sign), or else the axis of gravity's largest component pointing along
// gravity (down) or against it (up); an error without gravity (run_gravity).
AxisDirection axis_or_gravity(const std::string& text, const RunSeries& run, bool up) {
  if (!text.empty()) return axis_direction_option("--axis", text);
  const Vec3 g = run_gravity(run);
  int a = 0;
  for (int k = 1; k < 3; ++k) if (std::abs(g[k]) > std::abs(g[a])) a = k;
  if (!(std::abs(g[a]) > 0)) throw std::runtime_error("the run has no gravity (gravity.g and its schedule are 0): pass --axis");
  const double down = g[a] < 0 ? -1.0 : 1.0;
  return {a, up ? -down : down};
}

// A given --axis that points the wrong way under the run's gravity (run_gravity): against it
// for a down axis (up = false) or along it for an up axis, or across it. Empty: no such
// thing, no --axis or no gravity. (A warning, not an error: a run may really be measured so.)
std::string axis_gravity_warning(const std::string& text, const RunSeries& run, bool up, const char* meant,
                                 const char* consequence_against, const char* consequence_across) {
  if (text.empty()) return "";
  const Vec3 g = run_gravity(run);
  const double gn = norm(g);
  if (!(gn > 0)) return "";
  const AxisDirection a = axis_direction_option("--axis", text);
  const double along = a.sign * g[a.axis] / gn;  // the axis's unit vector . g / |g|
  const AxisDirection want = axis_or_gravity("", run, up);
  const std::string want_text = fmt::format("{}{}", want.sign > 0 ? "+" : "-", "xyz"[want.axis]);
  const std::string g_text = fmt::format("({:g}, {:g}, {:g})", g.x, g.y, g.z);
  if (std::abs(along) <= 1e-12)
    return fmt::format("--axis {}: perpendicular to the run's gravity {}, expected {} ({}, the default): {}", text,
                       g_text, meant, want_text, consequence_across);
  if (up ? along > 0 : along < 0)
    return fmt::format("--axis {}: points {} the run's gravity {}, expected {} ({}, the default): {}", text,
                       up ? "along" : "against", g_text, meant, want_text, consequence_against);
  return "";
}

// A time option's value t against the times of a run (run_inputs.hpp).
double clamp_to_times(const char* option, double t, std::vector<double> times, const std::string& what) {
  if (times.empty()) throw std::runtime_error(fmt::format("{} {:g}: {}: none", option, t, what));
  std::sort(times.begin(), times.end());
  const std::size_t n = times.size();
  const double lo = times.front(), hi = times.back();
  const double tiny = 1e-9 * std::max({1.0, std::abs(lo), std::abs(hi)});
  const double below = n > 1 ? 0.5 * (times[1] - times[0]) : 0, above = n > 1 ? 0.5 * (times[n - 1] - times[n - 2]) : 0;
  if (t < lo - below - tiny || t > hi + above + tiny)
    throw std::runtime_error(
        n == 1 ? fmt::format("{} {:g}: outside the run's time range: {} lie at {:g} s alone: expected that time",
                             option, t, what, lo)
               : fmt::format("{} {:g}: outside the run's time range: {} run from {:g} to {:g} s, and {:g} s lies "
                             "more than half an interval {} the {}: expected a time in that range",
                             option, t, what, lo, hi, t, t < lo ? "before" : "after", t < lo ? "first" : "last"));
  return std::clamp(t, lo, hi);
}

// Porous flags of a snapshot's particles from the run's materials (run.json: material[k].porous).
std::string run_times_text(const RunSeries& r) {
  return fmt::format("the run's {} snapshots span t = {:.6g} .. {:.6g} s", r.snapshots.size(),
                     r.snapshots.front().first, r.snapshots.back().first);
}

void require_snapshots_in_window(const RunSeries& r, const std::string& run_arg, double t_from, double t_to) {
  for (const auto& ts : r.snapshots)
    if (ts.first >= t_from && ts.first <= t_to) return;
  std::string window;
  if (std::isfinite(t_from)) window = fmt::format("--from {:.6g} s", t_from);
  if (std::isfinite(t_to)) window += fmt::format("{}--to {:.6g} s", window.empty() ? "" : " ", t_to);
  throw std::runtime_error(fmt::format("{}: the window ({}) holds no snapshot: {}", run_arg, window, run_times_text(r)));
}

std::vector<std::uint8_t> porous_flags(const Snapshot& s, const RunSeries& run, const std::string& path) {
  std::vector<std::uint8_t> porous_material;
  const nlohmann::json ms = run.cas.value("material", nlohmann::json::array());
  if (!ms.is_array()) bad_key(run, "material", "an array of materials");
  for (const auto& m : ms) {
    const nlohmann::json p = m.is_object() ? m.value("porous", nlohmann::json(false)) : nlohmann::json();
    if (!p.is_boolean()) bad_key(run, "material.porous", "true or false");
    porous_material.push_back(p.get<bool>() ? 1 : 0);
  }
  require_materials(s, path, porous_material.size(), "which are porous");
  std::vector<std::uint8_t> porous(s.position.size(), 0);
  for (std::size_t i = 0; i < porous.size(); ++i) {
    const std::uint16_t m = s.material.empty() ? 0 : s.material[i];
    porous[i] = s.type[i] != 0 && m < porous_material.size() && porous_material[m];
  }
  return porous;
}

}  // namespace pfsph::cli

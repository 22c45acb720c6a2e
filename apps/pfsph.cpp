// pfsph command line: run, check, analyze.
#include <CLI/CLI.hpp>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fmt/format.h>
#include <optional>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/contact_angle.hpp"
#include "core/communicator.hpp"
#include "analysis/droplet_pressure.hpp"
#include "analysis/clusters.hpp"
#include "analysis/front_tracking.hpp"
#include "analysis/head_profile.hpp"
#include "analysis/infiltration.hpp"
#include "analysis/roughness.hpp"
#include "analysis/sliding.hpp"
#include "analysis/velocity_bands.hpp"
#include "geometry/export.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/particle_files.hpp"
#include "io/run_overrides.hpp"
#include "io/series_csv.hpp"
#include "io/vtk.hpp"
#include "pfsph_version.hpp"
#include "sim/runner.hpp"

namespace fs = std::filesystem;
using namespace pfsph;

namespace {

// JSON output text: invalid UTF-8 in a string (a path of other bytes) becomes U+FFFD
// instead of an exception.
std::string json_text(const nlohmann::json& j) {
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

// Option checks with plain messages (CLI11's own number checks print the range up to
// DBL_MAX in full: "Value -1 not in range 0.000000 to 1797693...").
// The whole of s as a finite number, or nothing.
std::optional<double> whole_number_text(const std::string& s) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}
CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& s) -> std::string {
        const std::optional<double> v = whole_number_text(s);
        if (!v) return "expected a number, got '" + s + "'";
        if (*v < 0 || (*v == 0 && !allow_zero))
          return std::string("expected a number ") + (allow_zero ? ">= 0" : "> 0") + ", got " + s;
        return "";
      },
      allow_zero ? "NUMBER >= 0" : "NUMBER > 0");
}
const CLI::Validator kPositive = number_check(false);
const CLI::Validator kNonNegative = number_check(true);
// Any finite number: nan and inf are refused (the analyses' defaults are not "nan").
const CLI::Validator kFinite(
    [](std::string& s) -> std::string {
      return whole_number_text(s) ? "" : "expected a finite number, got '" + s + "'";
    },
    "NUMBER");
// A number in [lo, hi] ((lo, hi] with lo_open); `what` names the range and why.
CLI::Validator range_check(double lo, double hi, bool lo_open, const std::string& what) {
  return CLI::Validator(
      [lo, hi, lo_open, what](std::string& s) -> std::string {
        const std::optional<double> v = whole_number_text(s);
        if (!v || *v < lo || (lo_open && *v == lo) || *v > hi) return "expected a number " + what + ", got " + s;
        return "";
      },
      fmt::format("{}{}..{}]", lo_open ? "(" : "[", lo, hi));
}
// A value that must not be empty (an empty --out would fall back to out/<case name>).
const CLI::Validator kNonEmpty(
    [](std::string& s) -> std::string { return s.empty() ? "expected a non-empty value" : ""; }, "TEXT");

// A whole number in [lo, hi]; `what` names the range in the message. Attach with
// ->transform(): it hands the number on in decimal.
CLI::Validator count_check(long lo, long hi, const std::string& what) {
  return CLI::Validator(
      [lo, hi, what](std::string& s) -> std::string {
        const std::optional<double> v = whole_number_text(s);
        if (!v || *v != std::floor(*v) || *v < double(lo) || *v > double(hi) ||
            s.find_first_of("xX") != std::string::npos)
          return "expected a whole number " + what + ", got " + s;
        // Handed on in decimal: CLI11 would read "010" as octal 8 and refuse "1e0".
        s = std::to_string((long long)*v);
        return "";
      },
      fmt::format("{}..{}", lo, hi));
}
// --threads: 0 (all cores) up to 1024; beyond, the OpenMP runtime fails to start them or
// crashes inside its first parallel region.
const CLI::Validator kThreads = count_check(0, 1024, "from 0 (all cores) to 1024");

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
  for (const char* name : {"case.toml", "overrides.txt", "run.json", "series.csv", "snapshots.pvd", "checkpoint.bin",
                           "checkpoint.prev.bin", "checkpoint.damaged.bin", "unstable_state.vtu",
                           "interrupted_state.vtu", ".pfsph.lock"})
    v.emplace_back("run's file", (dir / name).string());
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
class RunCases {
 public:
  RunCases(const std::string& snapshot, const std::string& case_override) {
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
  const CaseConfig& at(double t) {
    const std::vector<std::string>* lines = segments_.empty() ? &none_ : &overrides_at(segments_, t);
    for (const auto& [key, cfg] : loaded_)
      if (key == lines) return cfg;
    loaded_.emplace_back(lines, load_case(case_path_, *lines));
    return loaded_.back().second;
  }

 private:
  std::string case_path_;
  std::vector<OverrideSegment> segments_;  // (empty with --case)
  std::vector<std::string> none_;
  std::deque<std::pair<const std::vector<std::string>*, CaseConfig>> loaded_;  // (a deque: references stay)
};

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

// The fluid particles of a snapshot (type 0): their indices in it and their positions.
struct FluidOf {
  std::vector<std::size_t> idx;
  std::vector<Vec3> position;
};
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

// Refuses an output that is an input or another output (the last write would win). Paths
// that exist and are not regular files (/dev/stdout, a FIFO) may repeat.
void check_outputs(const std::vector<std::pair<std::string, std::string>>& outputs,
                   const std::vector<std::pair<std::string, std::string>>& inputs) {
  auto same = [](const std::string& a, const std::string& b) {
    std::error_code ec;
    if (b.empty() || (fs::exists(a, ec) && !fs::is_regular_file(a, ec))) return false;
    const fs::path ca = fs::weakly_canonical(a, ec), cb = fs::weakly_canonical(b, ec);
    return !ca.empty() && ca == cb;
  };
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const auto& [opt, path] = outputs[k];
    if (path.empty()) continue;
    for (const auto& [what, in] : inputs)
      if (same(path, in))
        throw std::runtime_error(fmt::format("{} {}: the same file as the {} {}: it would be overwritten",
                                             opt, path, what, in));
    for (std::size_t m = 0; m < k; ++m)
      if (!outputs[m].second.empty() && same(path, outputs[m].second))
        throw std::runtime_error(fmt::format("{} {} and {} {} name the same file: give each output its own",
                                             outputs[m].first, outputs[m].second, opt, path));
  }
}

Particles particles_of(const Snapshot& s) {
  Particles p;
  const std::size_t n = s.position.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t mat = s.material.empty() ? 0 : s.material[i];
    p.add(s.type[i] == 0 ? Kind::fluid : Kind::solid, s.position[i].x, s.position[i].y,
          s.position[i].z, mat);
  }
  return p;
}

// A CSV field (RFC 4180): quoted, its quotes doubled, when it holds a comma, a quote or a line
// break (a snapshot path "a,b/snap.vtu").
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char ch : v) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

void write_outputs(const nlohmann::json& j, const std::string& json_path, const std::string& csv_path) {
  if (!json_path.empty()) write_file_atomic(json_path, json_text(j));
  if (!csv_path.empty()) {
    std::string head, row;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if ((!it->is_number() && !it->is_string()) || it.key() == "warning") continue;  // (the warning: JSON only)
      head += (head.empty() ? "" : ",") + it.key();
      row += (row.empty() ? "" : ",") +
             (it->is_string() ? csv_field(it->get<std::string>()) : fmt::format("{}", it->get<double>()));
    }
    write_file_atomic(csv_path, head + "\n" + row + "\n");
  }
}

// contact-angle: the case's periodic domain (a droplet straddling a periodic face is unwrapped)
// and its lattice (the outline's column bins are its cells).
void contact_angle_frame(const CaseConfig& cfg, ContactAngleOptions& o) {
  for (int a = 0; a < 3; ++a) {
    o.periodic.lo[a] = cfg.lo[a];
    o.periodic.L[a] = cfg.periodic[a] ? cfg.hi[a] - cfg.lo[a] : 0.0;
    o.lattice_site[a] = cfg.lo[a] + 0.5 * cfg.dx;
  }
}

// The fit measures against a horizontal plane y = surface_y: a note when the case's surface
// is inclined (the angle on an incline is not the one measured); empty otherwise.
std::string inclined_surface_warning(const CaseConfig& cfg) {
  for (const BodySpec& b : cfg.bodies)
    if (b.kind == "solid" && b.shape == "surface" && b.surface.inclination_deg != 0)
      return fmt::format("body '{}' is inclined by {:g} deg: the fit measures the angle against a horizontal "
                         "plane y = surface_y, not against the inclined surface",
                         b.name, b.surface.inclination_deg);
  return "";
}

// A failed fit's message with the surface height used and the option that sets it.
std::runtime_error contact_angle_failure(const std::string& where, const std::exception& e, double surface_y,
                                         bool surface_given) {
  return std::runtime_error(fmt::format(
      "{}: {} (surface y = {:.6g} m, {}; pass --surface-y Y for the surface the droplet sits on)", where,
      e.what(), surface_y, surface_given ? "from --surface-y" : "the top of all solid particles' cells"));
}

std::string add_first_snapshot_solids(Snapshot& s, const std::string& snap_path, const CaseConfig& cfg);

int analyze_contact_angle(const std::string& snap_path, const std::string& case_path, double surface_y,
                          bool surface_given, const std::string& json, const std::string& csv) {
  check_outputs({{"--json", json}, {"--csv", csv}}, snapshot_inputs(snap_path, case_path));
  Snapshot s = read_snapshot(snap_path);
  const CaseConfig cfg = case_of_snapshot(snap_path, case_path, s.time);
  // (output.solids_every_snapshot = false: the surface from the run's first snapshot, as
  // the run mode takes it; the porous solids a later one keeps need not be the top)
  if (!surface_given) add_first_snapshot_solids(s, snap_path, cfg);
  std::vector<Vec3> fluid;
  double top = -1e300;
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    if (s.type[i] == 0) fluid.push_back(s.position[i]);
    else top = std::max(top, s.position[i].y);
  }
  ContactAngleOptions o;
  o.dx = cfg.dx;
  o.h = cfg.h;
  if (surface_given) o.surface_y = surface_y;
  else if (top > -1e300) o.surface_y = top + 0.5 * cfg.dx;  // top of the solid's lattice cells
  else throw std::runtime_error(snap_path + ": no solid particles; pass --surface-y");
  contact_angle_frame(cfg, o);
  ContactAngle a;
  try {
    a = measure_contact_angle(fluid, o);
  } catch (const std::exception& e) {
    throw contact_angle_failure(snap_path, e, o.surface_y, surface_given);
  }
  const std::string warning = inclined_surface_warning(cfg);
  if (!warning.empty()) std::fprintf(stderr, "pfsph: warning: %s\n", warning.c_str());
  std::printf("snapshot: %s (t = %.6g s)\n", snap_path.c_str(), s.time);
  std::printf("surface y: %.6g m\n", o.surface_y);
  std::printf("theta_x: %.2f deg (xy-plane, %zu outline particles, R = %.4g m)\n", a.theta_x_deg,
              a.n_surface_x, a.fit_x.R);
  std::printf("theta_z: %.2f deg (zy-plane, %zu outline particles, R = %.4g m)\n", a.theta_z_deg,
              a.n_surface_z, a.fit_z.R);
  std::printf("theta_mean: %.2f deg, epsilon: %.2f deg\n", a.theta_mean_deg, a.epsilon_deg);
  std::printf("base radius: x %.4g m, z %.4g m; height %.4g m\n", a.base_radius_x, a.base_radius_z, a.height);
  nlohmann::json j = {{"snapshot", snap_path}, {"time", s.time},  {"surface_y", o.surface_y},
                      {"theta_x_deg", a.theta_x_deg}, {"theta_z_deg", a.theta_z_deg},
                      {"theta_mean_deg", a.theta_mean_deg}, {"epsilon_deg", a.epsilon_deg},
                      {"R_x", a.fit_x.R}, {"R_z", a.fit_z.R}, {"base_radius_x", a.base_radius_x},
                      {"base_radius_z", a.base_radius_z}, {"height", a.height},
                      {"n_outline_x", a.n_surface_x}, {"n_outline_z", a.n_surface_z}};
  if (!warning.empty()) j["warning"] = warning;
  write_outputs(j, json, csv);
  return 0;
}

struct BandsCli {
  std::string snapshot, axis = "y", side = "below", json, csv;
  double plane = 0;
  std::vector<double> edges;
};

int analyze_velocity_bands(const BandsCli& c) {
  check_outputs({{"--json", c.json}, {"--csv", c.csv}}, snapshot_inputs(c.snapshot, ""));
  const Snapshot s = read_snapshot(c.snapshot);
  auto [idx, r] = fluid_of(s);
  const SnapshotField* vel = finite_field(s, c.snapshot, "velocity", 3, idx);
  if (!vel) throw std::runtime_error(c.snapshot + ": no 3-component 'velocity' array");
  std::vector<Vec3> v;
  for (std::size_t i : idx) {
    const float* u = &vel->values[3 * i];
    v.push_back({u[0], u[1], u[2]});
  }
  VelocityBandsOptions o;
  o.axis = c.axis[0] - 'x';
  o.plane = c.plane;
  o.side = c.side == "below" ? -1 : 1;
  o.edges = c.edges;
  std::vector<VelocityBand> bands;
  try {
    bands = velocity_bands(r, v, o);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(fmt::format("analyze velocity-bands: --edges: {}", e.what()));
  }
  double fastest = 0;
  for (const Vec3& u : v) fastest = std::max(fastest, norm(u));
  std::printf("snapshot: %s (t = %.6g s), %zu fluid particles, fastest %.4g m/s\n", c.snapshot.c_str(), s.time,
              r.size(), fastest);
  std::printf("bands %s the plane %s = %.6g m; v_away: mean velocity away from the plane; v_across: mean speed along it\n",
              c.side.c_str(), c.axis.c_str(), c.plane);
  std::printf("%12s %12s %9s %12s %12s %12s\n", "near_m", "far_m", "n", "v_away", "v_across", "speed_max");
  nlohmann::json jb = nlohmann::json::array();
  std::string table = "near_m,far_m,n,v_away,v_across,speed_max\n";
  for (const VelocityBand& b : bands) {
    std::printf("%12.5g %12.5g %9zu %12.5g %12.5g %12.5g\n", b.near, b.far, b.n, b.v_away, b.v_across, b.speed_max);
    jb.push_back({{"near_m", b.near}, {"far_m", b.far}, {"n", b.n}, {"v_away", b.v_away},
                  {"v_across", b.v_across}, {"speed_max", b.speed_max}});
    table += fmt::format("{},{},{},{},{},{}\n", b.near, b.far, b.n, b.v_away, b.v_across,
                         b.speed_max);
  }
  if (!c.json.empty()) {
    const nlohmann::json j = {{"snapshot", c.snapshot}, {"time", s.time}, {"axis", c.axis}, {"plane", c.plane},
                              {"side", c.side}, {"n_fluid", r.size()}, {"speed_max", fastest}, {"bands", jb}};
    write_file_atomic(c.json, json_text(j));
  }
  if (!c.csv.empty()) write_file_atomic(c.csv, table);
  return 0;
}

// With output.solids_every_snapshot = false a run writes its solids (which do not move) only
// in its first snapshot, later ones keep just the porous solids: a later snapshot of a case
// with solid bodies takes them from the run's first snapshot (RUN/snapshots.pvd), so that the
// wall forces and the near-wall warning are not silently lost. Returns a warning when they
// are missing and cannot be found there; empty otherwise.
std::string add_first_snapshot_solids(Snapshot& s, const std::string& snap_path, const CaseConfig& cfg) {
  bool solid_bodies = false;
  for (const BodySpec& b : cfg.bodies) solid_bodies = solid_bodies || b.kind == "solid";
  std::size_t n_solid = 0;
  for (std::uint8_t t : s.type) n_solid += t != 0;
  if (!solid_bodies || (cfg.write_solids_every_snapshot && n_solid > 0)) return "";
  const fs::path dir = run_dir_of_snapshot(snap_path);
  std::string first;
  if (!dir.empty() && fs::exists(dir / "snapshots.pvd")) {
    const PvdCollection pvd = PvdCollection::load((dir / "snapshots.pvd").string());
    if (!pvd.entries().empty()) first = (dir / pvd.entries().front().second).string();
  }
  std::error_code ec;
  if (!first.empty() && !fs::equivalent(first, snap_path, ec)) {
    const Snapshot f = read_snapshot(first);
    std::size_t f_solid = 0;
    for (std::uint8_t t : f.type) f_solid += t != 0;
    if (f_solid > n_solid) {
      // (this snapshot's fluid, the first one's solids: the porous ones are in both)
      Snapshot m;
      m.time = s.time;
      m.step = s.step;
      for (int from = 0; from < 2; ++from) {
        const Snapshot& src = from == 0 ? s : f;
        for (std::size_t i = 0; i < src.position.size(); ++i) {
          if ((src.type[i] == 0) != (from == 0)) continue;
          m.position.push_back(src.position[i]);
          m.type.push_back(src.type[i]);
          m.material.push_back(src.material.empty() ? 0 : src.material[i]);
        }
      }
      s = std::move(m);
      std::printf("solids: %zu from the run's first snapshot %s (output.solids_every_snapshot = false)\n", f_solid,
                  first.c_str());
      return "";
    }
  }
  if (n_solid > 0) return "";
  return fmt::format("{} holds no solid particles, but the case has solid bodies (output.solids_every_snapshot = "
                     "false writes them only in a run's first snapshot{}): P_virial leaves out the wall forces "
                     "and the droplet is not checked for touching a wall",
                     snap_path, first.empty() ? ", and no RUN/snapshots.pvd names one" : ", which has none either");
}

int analyze_droplet_pressure(const std::string& snap_path, const std::string& case_path, double fraction,
                             double core_radius, const std::string& json, const std::string& csv) {
  check_outputs({{"--json", json}, {"--csv", csv}}, snapshot_inputs(snap_path, case_path));
  Snapshot s = read_snapshot(snap_path);
  CaseConfig cfg = case_of_snapshot(snap_path, case_path, s.time);  // (the overrides in force at its time)
  evaluate_schedules(cfg, s.time);  // (s_ff, c at the snapshot's time)
  std::vector<std::string> warnings;
  if (const std::string w = add_first_snapshot_solids(s, snap_path, cfg); !w.empty()) warnings.push_back(w);
  for (std::size_t i = 0; i < s.material.size(); ++i)
    if (s.type[i] != 0 && s.material[i] >= cfg.materials.size())
      throw std::runtime_error(fmt::format("{}: particle {} has material index {}, but the case has {} [[material]]",
                                           snap_path, i, s.material[i], cfg.materials.size()));
  DropletPressureOptions o;
  o.core_fraction = fraction;
  o.core_radius = core_radius;
  DropletPressure d;
  try {
    d = measure_droplet_pressure(particles_of(s), cfg, o);
  } catch (const std::exception& e) {
    throw std::runtime_error(snap_path + ": " + e.what());
  }
  std::printf("snapshot: %s (t = %.6g s)\n", snap_path.c_str(), s.time);
  std::printf("droplet: %zu fluid particles (the largest cluster; %zu other fluid particles left out), centre "
              "(%.6g, %.6g, %.6g) m\n",
              d.n_fluid, d.n_left_out, d.centre[0], d.centre[1], d.centre[2]);
  std::printf("R_eq (from the radius of gyration): %.5g m; volume-equivalent radius: %.5g m\n", d.R_eq, d.R_volume);
  std::printf("virial sphere r_v: %.5g m (%zu particles)\n", d.r_v, d.n_core);
  std::printf("P_virial (Eq. 4.15): %.2f Pa; mean EOS pressure: %.1f Pa; mean density %.1f kg/m^3\n",
              d.P_virial, d.P_eos_mean, d.rho_mean_core);
  std::printf("sigma = R_eq P/2 (single droplet): %.4g N/m\n", d.sigma_estimate);
  // Eq. 4.15 and Young-Laplace are for a free droplet (Chapter 4.3.1): one that touches a
  // solid carries the wall's forces in its virial.
  std::size_t touching = 0;
  const double reach = std::max(d.R_eq, d.R_volume) * 1.25 + cfg.h;
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    if (s.type[i] == 0) continue;
    double r2 = 0;
    for (int a = 0; a < 3; ++a) {
      double dd = s.position[i][a] - d.centre[a];
      if (cfg.periodic[a]) {
        const double L = cfg.hi[a] - cfg.lo[a];
        dd -= L * std::round(dd / L);
      }
      r2 += dd * dd;
    }
    if (r2 < reach * reach) ++touching;
  }
  if (touching > 0)
    warnings.push_back(fmt::format("{} solid particles lie within {:.4g} m of the droplet's centre: Eq. 4.15 and "
                                   "Young-Laplace are for a free droplet (no solid, no gravity; Chapter 4.3.1), so "
                                   "P_virial and sigma here include the wall's forces",
                                   touching, reach));
  std::string warning;
  for (const std::string& w : warnings) {
    std::fprintf(stderr, "pfsph: warning: %s\n", w.c_str());
    warning += (warning.empty() ? "" : "; ") + w;
  }
  nlohmann::json j = {{"snapshot", snap_path}, {"time", s.time}, {"n_fluid", d.n_fluid}, {"n_left_out", d.n_left_out},
                      {"R_eq", d.R_eq}, {"R_volume", d.R_volume}, {"r_v", d.r_v}, {"n_core", d.n_core},
                      {"P_virial", d.P_virial}, {"P_eos_mean", d.P_eos_mean},
                      {"rho_mean_core", d.rho_mean_core}, {"sigma_estimate", d.sigma_estimate}};
  if (!warning.empty()) j["warning"] = warning;
  write_outputs(j, json, csv);
  return 0;
}

// An axis option's value (parse_axis_direction, parse_axis) with the option named in the
// message: "--flow-axis q: axis 'q': expected x, y or z ...".
AxisDirection axis_direction_option(const char* option, const std::string& text) {
  try {
    return parse_axis_direction(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{} {}: {}", option, text, e.what()));
  }
}
int axis_option(const char* option, const std::string& text) {
  try {
    return parse_axis(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{} {}: {}", option, text, e.what()));
  }
}

// ---- analyze front / sliding: the snapshot series of a run directory ----------------------

// A run's snapshot list (RUN_DIR/snapshots.pvd, or a .pvd given directly) and its resolved case
// from run.json ("case"), when present.
struct RunSeries {
  std::string dir, pvd, json_path;                        // json_path: RUN/run.json
  std::vector<std::pair<double, std::string>> snapshots;  // (time, path)
  nlohmann::json cas;                                     // null without run.json
  // The files read, for check_outputs.
  std::vector<std::pair<std::string, std::string>> inputs() const {
    std::vector<std::pair<std::string, std::string>> v = {
        {"run's", pvd}, {"run's", json_path}, {"run's", (fs::path(dir) / "series.csv").string()}};
    for (auto& f : run_files(fs::path(dir).empty() ? fs::path(".") : fs::path(dir))) v.push_back(std::move(f));
    for (const auto& sn : snapshots) v.emplace_back("snapshot", sn.second);
    return v;
  }
};

RunSeries load_run_series(const std::string& run) {
  RunSeries r;
  fs::path pvd = run;
  if (fs::is_directory(pvd)) pvd /= "snapshots.pvd";
  if (!fs::exists(pvd))
    throw std::runtime_error(fmt::format("{}: no snapshots.pvd (give a run directory or a .pvd file)", run));
  r.dir = pvd.parent_path().string();
  r.pvd = pvd.string();
  const PvdCollection pvd_list = PvdCollection::load(pvd.string());
  for (const auto& [t, file] : pvd_list.entries()) {
    if (!std::isfinite(t))
      throw std::runtime_error(fmt::format("{}: the timestep of {} is {}, not a finite time", pvd.string(), file, t));
    r.snapshots.emplace_back(t, (pvd.parent_path() / file).string());
  }
  if (r.snapshots.empty()) throw std::runtime_error(pvd.string() + ": lists no snapshots");
  const fs::path rj = pvd.parent_path() / "run.json";
  r.json_path = rj.string();
  if (fs::exists(rj)) {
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
double case_number(const RunSeries& r, const char* a, const char* b, double fallback, bool positive = false) {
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

std::string num(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "nan"; }

// ---- analyze contact-angle over a run: the angle's history ------------------------------
// How the angle got where it is matters: the model's contact line pins (docs/validation.md,
// "Contact-angle hysteresis"), so a study of advancing/receding angles or of spreading needs
// theta(t) and the s_sf in force at each snapshot, not one snapshot.

// --from after --to: an empty window, refused before the run is read.
void check_window(double t_from, double t_to) {
  if (t_from > t_to)
    throw std::runtime_error(
        fmt::format("--from {:g} is after --to {:g}: expected a window with --from <= --to", t_from, t_to));
}

struct ContactAngleSeriesCli {
  std::string run, case_path, json, csv;
  double surface_y = 0, t_from = -INFINITY, t_to = INFINITY;
  bool surface_given = false;
};

int analyze_contact_angle_series(const ContactAngleSeriesCli& c) {
  check_window(c.t_from, c.t_to);
  const RunSeries run = load_run_series(c.run);
  std::vector<std::pair<std::string, std::string>> in = run.inputs();
  in.emplace_back("--case", c.case_path);
  check_outputs({{"--json", c.json}, {"--csv", c.csv}}, in);
  // (the s_sf of each snapshot: the case at its time, after a restart's --set or before it)
  RunCases cases(run.snapshots[0].second, c.case_path);
  const CaseConfig cfg = cases.at(run.snapshots[0].first);
  ContactAngleOptions o;
  o.dx = cfg.dx;
  o.h = cfg.h;
  contact_angle_frame(cfg, o);
  const std::string warning = inclined_surface_warning(cfg);
  if (!warning.empty()) std::fprintf(stderr, "pfsph: warning: %s\n", warning.c_str());
  bool surface_known = c.surface_given;
  if (surface_known) o.surface_y = c.surface_y;
  // The first snapshot that holds solids fixes the surface, inside the window or before it
  // (with output.solids_every_snapshot = false only the first snapshot has them).
  auto surface_of = [&](const Snapshot& s) {
    double top = -1e300;
    for (std::size_t i = 0; i < s.position.size(); ++i)
      if (s.type[i] != 0) top = std::max(top, s.position[i].y);
    if (top > -1e300) {
      o.surface_y = top + 0.5 * cfg.dx;  // top of the solid's lattice cells
      surface_known = true;
    }
  };
  for (const auto& [t_listed, path] : run.snapshots) {
    if (surface_known || t_listed >= c.t_from) break;
    surface_of(read_snapshot(path));
  }

  std::string head = "time,theta_x_deg,theta_z_deg,theta_mean_deg,epsilon_deg,base_radius_x,base_radius_z,height";
  for (const SolidMaterial& m : cfg.materials) head += ",s_sf_" + m.name;
  std::printf("run: %s (%zu snapshots)\n", run.dir.c_str(), run.snapshots.size());
  std::printf("%10s %9s %9s %10s %8s %11s %11s", "t_s", "theta_x", "theta_z", "theta_mean", "epsilon", "base_r_m",
              "height_m");
  for (const SolidMaterial& m : cfg.materials) std::printf(" %14s", ("s_sf_" + m.name).c_str());
  std::printf("\n");
  std::string table = head + "\n";
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> wt, wtheta;  // the window's times and mean angles
  std::size_t skipped = 0;
  for (const auto& [t_listed, path] : run.snapshots) {
    if (t_listed < c.t_from || t_listed > c.t_to) continue;
    const Snapshot s = read_snapshot(path);
    std::vector<Vec3> fluid;
    for (std::size_t i = 0; i < s.position.size(); ++i)
      if (s.type[i] == 0) fluid.push_back(s.position[i]);
    if (!surface_known) surface_of(s);
    if (!surface_known)
      throw std::runtime_error(path + ": no solid particles in the run's first snapshots; pass --surface-y");
    ContactAngle a;
    try {
      a = measure_contact_angle(fluid, o);
    } catch (const std::exception& e) {  // e.g. no outline yet: the droplet has not touched
      ++skipped;
      std::printf("%10.6g (no fit: %s)\n", s.time, e.what());
      continue;
    }
    const double base = 0.5 * (a.base_radius_x + a.base_radius_z);
    std::printf("%10.6g %9.2f %9.2f %10.2f %8.2f %11.5g %11.5g", s.time, a.theta_x_deg, a.theta_z_deg,
                a.theta_mean_deg, a.epsilon_deg, base, a.height);
    std::string line = fmt::format("{},{},{},{},{},{},{},{}", num(s.time), num(a.theta_x_deg), num(a.theta_z_deg),
                                   num(a.theta_mean_deg), num(a.epsilon_deg), num(a.base_radius_x),
                                   num(a.base_radius_z), num(a.height));
    nlohmann::json row = {{"time", s.time}, {"theta_x_deg", a.theta_x_deg}, {"theta_z_deg", a.theta_z_deg},
                          {"theta_mean_deg", a.theta_mean_deg}, {"epsilon_deg", a.epsilon_deg},
                          {"base_radius_x", a.base_radius_x}, {"base_radius_z", a.base_radius_z},
                          {"height", a.height}};
    const CaseConfig& now = cases.at(s.time);
    for (const SolidMaterial& m : now.materials) {  // (overrides cannot add or remove materials)
      const double v = m.s_sf_schedule.empty() ? m.s_sf : piecewise_linear(m.s_sf_schedule, s.time);
      std::printf(" %14.5g", v);
      line += "," + num(v);
      row["s_sf_" + m.name] = v;
    }
    std::printf("\n");
    table += line + "\n";
    rows.push_back(row);
    wt.push_back(s.time);
    wtheta.push_back(a.theta_mean_deg);
  }
  if (wt.empty())
    throw std::runtime_error(fmt::format("{}: no snapshot in the window gave a contact angle (surface y = {:.6g} m, "
                                         "{}; pass --surface-y Y for the surface the droplet sits on)",
                                         c.run, o.surface_y,
                                         c.surface_given ? "from --surface-y" : "the top of all solid particles' cells"));
  // Window summary: mean, standard deviation and the drift (least-squares slope times the span).
  const double n = double(wt.size());
  double mt = 0, ma = 0;
  for (std::size_t k = 0; k < wt.size(); ++k) {
    mt += wt[k] / n;
    ma += wtheta[k] / n;
  }
  double stt = 0, sta = 0, saa = 0;
  for (std::size_t k = 0; k < wt.size(); ++k) {
    stt += (wt[k] - mt) * (wt[k] - mt);
    sta += (wt[k] - mt) * (wtheta[k] - ma);
    saa += (wtheta[k] - ma) * (wtheta[k] - ma);
  }
  const double sd = wt.size() > 1 ? std::sqrt(saa / (n - 1)) : 0.0;
  const double span = wt.back() - wt.front();
  const double drift = stt > 0 ? sta / stt * span : 0.0;
  std::printf("surface y: %.6g m; %zu snapshots fitted, %zu without a fit\n", o.surface_y, wt.size(), skipped);
  std::printf("theta_mean over %.6g..%.6g s: %.2f deg (sd %.2f, drift %+.2f deg over the window)\n", wt.front(),
              wt.back(), ma, sd, drift);
  if (!c.csv.empty()) write_file_atomic(c.csv, table);
  if (!c.json.empty()) {
    nlohmann::json j = {{"run", run.dir},        {"surface_y", o.surface_y}, {"t_from", wt.front()},
                              {"t_to", wt.back()},     {"n_fitted", wt.size()},   {"n_without_fit", skipped},
                              {"theta_mean_deg", ma},  {"theta_sd_deg", sd},      {"drift_deg", drift},
                              {"series", rows}};
    if (!warning.empty()) j["warning"] = warning;
    write_file_atomic(c.json, json_text(j));
  }
  return 0;
}

struct FrontCli {
  std::string run, flow = "-y", width = "x", csv, json, fronts_csv, tips_csv;
  int sections = 20;
  double origin = NAN, plane = NAN, width_lo = NAN, width_hi = NAN, aperture = 0, Q = 0;
  double t_from = -INFINITY, t_to = INFINITY, link = 0, phi_deg = NAN;
  double mu = NAN, rho = NAN, g = NAN, dx = NAN;
  std::size_t min_cluster = 1, tip_min = 8;
  bool no_plane = false, no_tips = false, flow_given = false;
};

// The run's fracture bodies (run.json case.body[] of shape "fracture"): their frames.
struct FractureFrame {
  std::string name;
  double inclination_deg = 0;
  Vec3 origin;
  // v, up the fracture plane (docs/case-format.md, [body.fracture]): v = e_v . (r - origin).
  Vec3 e_v() const {
    const double a = inclination_deg * M_PI / 180;
    return {0, std::cos(a), -std::sin(a)};
  }
};
std::vector<FractureFrame> case_fractures(const RunSeries& r) {
  std::vector<FractureFrame> v;
  const nlohmann::json bodies = r.cas.is_object() ? r.cas.value("body", nlohmann::json()) : nullptr;
  if (!bodies.is_null() && !bodies.is_array()) bad_key(r, "body", "an array of bodies");
  for (const auto& b : bodies.is_array() ? bodies : nlohmann::json::array()) {
    if (!b.is_object() || b.value("shape", nlohmann::json()) != "fracture") continue;
    const nlohmann::json f = b.value("fracture", nlohmann::json::object());
    if (!f.is_object()) bad_key(r, "body.fracture", "an object");
    FractureFrame fr;
    const nlohmann::json name = b.value("name", nlohmann::json(""));
    fr.name = name.is_string() ? name.get<std::string>() : "";
    const nlohmann::json inc = f.value("inclination_deg", nlohmann::json(0.0));
    if (!inc.is_number()) bad_key(r, "body.fracture.inclination_deg", "a number");
    fr.inclination_deg = inc.get<double>();
    bool ok = true;
    if (f.contains("origin")) fr.origin = vec3_of(f["origin"], ok);
    if (!ok) bad_key(r, "body.fracture.origin", "an array of three numbers");
    v.push_back(fr);
  }
  return v;
}

int analyze_front(const FrontCli& c) {
  check_window(c.t_from, c.t_to);
  const RunSeries run = load_run_series(c.run);
  check_outputs({{"--csv", c.csv}, {"--json", c.json}, {"--fronts-csv", c.fronts_csv}, {"--tips-csv", c.tips_csv}},
                run.inputs());
  FrontOptions o;
  o.flow = axis_direction_option("--flow-axis", c.flow);
  o.width_axis = axis_option("--width-axis", c.width);
  o.sections = c.sections;
  o.t_from = c.t_from;
  o.t_to = c.t_to;
  o.min_cluster = c.min_cluster;
  o.tip_min_particles = c.tip_min;
  o.aperture = c.aperture;
  o.Q = c.Q;
  o.dx = std::isfinite(c.dx) ? c.dx : case_number(run, "particles", "dx", 0, /*positive=*/true);
  // (without run.json and --dx the spacing is unknown: the width range is not widened by
  // dx/2 and no linking distance follows, which the fingertips and --min-cluster need)
  // (the fingertips' length and width count one dx, so they need it; --min-cluster only a link)
  if (!(o.dx > 0) && !c.no_tips)
    throw std::runtime_error(run.dir + ": no run.json with particles.dx: pass --dx (the particle spacing, m), "
                             "or --no-tips");
  if (!(o.dx > 0) && !(c.link > 0) && c.min_cluster > 1)
    throw std::runtime_error(run.dir + ": no run.json with particles.dx: --min-cluster needs --dx or --link");
  o.link = c.no_tips && c.min_cluster <= 1 ? 0.0 : c.link > 0 ? c.link : 1.5 * o.dx;
  o.want_tips = !c.no_tips;  // (a link for --min-cluster alone finds no tips)
  // (A time-dependent mu: the value at the window's start, or the schedule's end; so too the
  // values a restart's --set changed.)
  const double t_case = std::isfinite(c.t_from) ? c.t_from : INFINITY;
  const RunSeries then = case_at(run, t_case);
  o.mu = std::isfinite(c.mu) ? c.mu : case_number_at(then, "fluid", "mu", t_case, 1.296e-3);
  o.rho = std::isfinite(c.rho) ? c.rho : case_number(run, "particles", "rho0", 1000, /*positive=*/true);
  // (a time-dependent g, as mu above: the value at the window's start, or the schedule's end)
  const Vec3 gvec = case_gravity_at(then, t_case);
  o.g = std::isfinite(c.g) ? c.g : norm(gvec);

  // The fracture's frame (docs/analysis.md, "Inclined fractures"): the run's fracture bodies,
  // when they share one inclination, give phi and, unless --flow-axis is given, the flow
  // direction: down the fracture plane (-v or +v, whichever gravity pulls along).
  const std::vector<FractureFrame> fractures = case_fractures(run);
  const FractureFrame* frac = fractures.empty() ? nullptr : &fractures[0];
  for (const FractureFrame& f : fractures)
    if (f.inclination_deg != fractures[0].inclination_deg) {
      frac = nullptr;
      if (c.flow_given && std::isfinite(c.phi_deg)) break;
      std::string list;
      for (const FractureFrame& g : fractures)
        list += fmt::format("{}'{}' ({:g} deg)", list.empty() ? "" : ", ", g.name, g.inclination_deg);
      throw std::runtime_error(fmt::format("{}: the fracture bodies {} are inclined differently: pass --phi and "
                                           "--flow-axis for the one to analyse",
                                           run.json_path, list));
    }
  const bool along_plane = !c.flow_given && frac && frac->inclination_deg != 0;
  Vec3 zero;       // the flow coordinate is a . (r - zero), a the flow axis's unit vector
  Vec3 a_unit;
  std::string coord_name;  // "y", or "v" along an inclined fracture's plane
  if (along_plane) {
    const Vec3 e_v = frac->e_v();
    const double gv = dot(gvec, e_v);
    if (!(std::abs(gv) > 1e-12 * norm(gvec)))
      throw std::runtime_error(fmt::format(
          "fracture '{}' (inclination_deg = {:g}): gravity ({}, {}, {}) has no component along the fracture's "
          "plane, so there is no downhill direction to follow; pass --flow-axis and --phi",
          frac->name, frac->inclination_deg, gvec.x, gvec.y, gvec.z));
    o.flow = {1, gv < 0 ? -1.0 : 1.0};  // (the axis is not used with a flow_vector)
    o.flow_vector = e_v;
    a_unit = e_v;
    zero = frac->origin;
    coord_name = "v";
  } else {
    o.flow = axis_direction_option("--flow-axis", c.flow_given ? c.flow : "-y");
    a_unit[o.flow.axis] = 1;
    coord_name = std::string(1, "xyz"[o.flow.axis]);
  }
  const Vec3 e_flow = o.flow.sign * a_unit;  // the direction of flow
  const std::string flow_text =
      along_plane ? fmt::format("{}v (down the plane of fracture '{}')", o.flow.sign < 0 ? "-" : "+", frac->name)
                  : (c.flow_given ? c.flow : "-y");
  std::string phi_from;
  if (std::isfinite(c.phi_deg)) {
    // (cos 90 deg is 6e-17 in floating point: 90 itself must be refused, not divided by)
    if (!(c.phi_deg >= 0 && c.phi_deg < 90))
      throw std::runtime_error(fmt::format("--phi {}: expected an inclination from the vertical from 0 up to "
                                           "(not including) 90 deg: a horizontal fracture has no K_s cos phi",
                                           c.phi_deg));
    o.cos_phi = std::cos(c.phi_deg * M_PI / 180);
    phi_from = "--phi";
  } else if (frac) {
    // Gravity's share along the fracture plane's length: cos(inclination_deg) under g along -y.
    const double gn = norm(gvec);
    o.cos_phi = gn > 0 ? std::abs(dot(gvec, frac->e_v())) / gn : std::cos(frac->inclination_deg * M_PI / 180);
    phi_from = fmt::format("fracture '{}' (inclination_deg = {:g})", frac->name, frac->inclination_deg);
    // (|g . e_v| holds for either sense along the plane: the flow's own sense must be downhill)
    if (gn > 0 && !(dot(gvec, e_flow) > 0))
      throw std::runtime_error(fmt::format(
          "{} {}: the flow direction ({:.4g}, {:.4g}, {:.4g}) points uphill or across under gravity ({}, {}, {}) "
          "(g . e_flow = {:.4g}): expected a direction with a component along gravity, down fracture '{}' "
          "(inclination_deg = {:g}); leave --flow-axis out to follow its plane downhill, or pass --phi",
          c.flow_given ? "--flow-axis" : "the default flow axis (no --flow-axis)", flow_text, e_flow.x, e_flow.y,
          e_flow.z, gvec.x, gvec.y, gvec.z, dot(gvec, e_flow), frac->name, frac->inclination_deg));
    if (!(o.cos_phi > 1e-12))
      throw std::runtime_error(fmt::format(
          "fracture '{}' (inclination_deg = {:g}) is horizontal under gravity ({}, {}, {}): K_s cos phi is 0; "
          "pass --phi",
          frac->name, frac->inclination_deg, gvec.x, gvec.y, gvec.z));
  } else if (norm(gvec) > 0) {
    o.cos_phi = dot(gvec, e_flow) / norm(gvec);  // phi: flow axis vs gravity
    phi_from = "the flow direction vs gravity";
  } else {
    phi_from = "no gravity: cos phi = 1";
  }
  if (!(o.cos_phi > 1e-12))
    throw std::runtime_error(fmt::format(
        "the flow direction {} does not point downhill under gravity ({}, {}, {}); pass --phi",
        flow_text, gvec.x, gvec.y, gvec.z));
  const double phi_deg = std::acos(std::min(1.0, o.cos_phi)) * 180 / M_PI;
  // Positions along a coordinate axis of an inclined fracture: cos phi of those along its plane.
  std::string warning;
  if (c.flow_given && frac && frac->inclination_deg != 0) {
    const double along = std::abs(dot(a_unit, frac->e_v()));
    if (along < 1 - 1e-9)
      warning = fmt::format(
          "fracture '{}' is inclined (inclination_deg = {:g}) but the front is measured along --flow-axis {}: "
          "positions, velocities and tip lengths are their components along {} ({:.4g} of those along the "
          "fracture's plane); leave --flow-axis out to measure down the plane",
          frac->name, frac->inclination_deg, c.flow, c.flow, along);
  }
  if (!warning.empty()) std::fprintf(stderr, "pfsph: warning: %s\n", warning.c_str());

  // Periodic axes: clusters (min_cluster, fingertips) link across their faces.
  const std::array<bool, 3> per = case_periodic(run);
  for (int a = 0; a < 3; ++a)
    if (per[a]) {
      const Vec3 lo = case_domain(run, "lo"), hi = case_domain(run, "hi");
      if (!(hi[a] > lo[a])) bad_key(run, "domain.hi", "a corner above domain.lo on a periodic axis");
      o.periodic.L[a] = hi[a] - lo[a];
      o.periodic.lo[a] = lo[a];
    }

  // Defaults from the first snapshot (the solids are written at least there). Coordinates
  // along the flow axis: a . (r - zero); the tracker's are a . r, `off` more.
  const double off = dot(a_unit, zero);
  auto coord = [&](const Vec3& r) { return dot(a_unit, r) - off; };
  const Snapshot first = read_snapshot(run.snapshots[0].second);
  double wlo = INFINITY, whi = -INFINITY, up = INFINITY, down = -INFINITY, fluid_up = INFINITY;
  for (std::size_t i = 0; i < first.position.size(); ++i) {
    const double w = first.position[i][o.width_axis];
    const double s = o.flow.sign * coord(first.position[i]);
    wlo = std::min(wlo, w);
    whi = std::max(whi, w);
    if (first.type[i] != 0) {
      up = std::min(up, s);
      down = std::max(down, s);
    } else {
      fluid_up = std::min(fluid_up, s);
    }
  }
  const bool solids = std::isfinite(up);
  if (per[o.width_axis]) {
    wlo = case_domain(run, "lo")[o.width_axis];
    whi = case_domain(run, "hi")[o.width_axis];
  } else if (std::isfinite(wlo)) {
    wlo -= 0.5 * o.dx;
    whi += 0.5 * o.dx;
  }
  o.width_lo = std::isfinite(c.width_lo) ? c.width_lo : wlo;
  o.width_hi = std::isfinite(c.width_hi) ? c.width_hi : whi;
  double origin = NAN, plane = NAN;  // along the flow axis, from `zero`
  if (std::isfinite(c.origin)) origin = c.origin;
  else if (solids) origin = o.flow.sign * up;
  else if (std::isfinite(fluid_up)) origin = o.flow.sign * fluid_up;
  else throw std::runtime_error(run.snapshots[0].second + ": no particles; pass --origin");
  if (!c.no_plane) plane = std::isfinite(c.plane) ? c.plane : (solids ? o.flow.sign * down : NAN);
  o.origin = origin + off;
  o.plane = plane + off;
  // The run's inflow boxes: water joined to a source is not a detached fingertip.
  const nlohmann::json inflows = run.cas.is_object() ? run.cas.value("inflow", nlohmann::json()) : nullptr;
  for (const auto& in : inflows.is_array() ? inflows : nlohmann::json::array()) {
    bool ok_lo = false, ok_hi = false;
    const Vec3 lo = in.is_object() ? vec3_of(in.value("lo", nlohmann::json()), ok_lo) : Vec3{};
    const Vec3 hi = in.is_object() ? vec3_of(in.value("hi", nlohmann::json()), ok_hi) : Vec3{};
    if (!ok_lo || !ok_hi) bad_key(run, "inflow.lo/hi", "arrays of three numbers");
    o.sources.push_back({lo, hi});
  }

  FrontTracker tr(o);
  for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
    const std::string& path = run.snapshots[k].second;
    const Snapshot s = k == 0 ? first : read_snapshot(path);
    auto [idx, fluid] = fluid_of(s);
    const std::vector<Vec3> vel = field_vec3(s, path, "velocity", idx);
    try {
      tr.add(s.time, fluid, vel.empty() ? nullptr : &vel);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(path + ": " + e.what());
    }
  }
  FrontResult r;
  try {
    r = tr.finish();
  } catch (const std::exception& e) {
    throw std::runtime_error(run.dir + ": " + e.what());
  }
  // (--aperture and --Q are any numbers >= 0: their products must still be numbers)
  if (o.aperture > 0 && !(std::isfinite(r.K_s) && std::isfinite(r.v_norm)))
    throw std::runtime_error(fmt::format("--aperture {}: K_s = (b^2/12) rho g/mu = {} is not a finite number",
                                         o.aperture, r.K_s));
  if (o.aperture > 0 && o.Q > 0 && !(std::isfinite(r.q) && std::isfinite(r.q_over_Ks_cos_phi)))
    throw std::runtime_error(fmt::format("--Q {} with --aperture {}: q = Q/(b d) = {} is not a finite number",
                                         o.Q, o.aperture, r.q));

  const char* ax = coord_name.c_str();
  const char wx = "xyz"[o.width_axis];
  std::printf("run: %s (%zu snapshots, t = %.6g .. %.6g s; fit window %.6g .. %.6g s, %zu snapshots)\n",
              run.dir.c_str(), r.samples.size(), r.samples.front().time, r.samples.back().time, r.t0,
              r.t1, r.n_window);
  if (along_plane)
    std::printf("fracture '%s' inclined by %g deg: positions along its plane, v = %.6g (y - %.6g) %c %.6g (z - %.6g)\n",
                frac->name.c_str(), frac->inclination_deg, a_unit.y, zero.y, a_unit.z < 0 ? '-' : '+',
                std::abs(a_unit.z), zero.z);
  std::printf("flow: %s from the inlet at %s = %.6g m; width: %c in [%.6g, %.6g] m (d = %.6g m), %d sections\n",
              flow_text.c_str(), ax, origin, wx, o.width_lo, o.width_hi, r.width, o.sections);
  std::printf("phi = %.6g deg (cos phi = %.6g), from %s\n", phi_deg, o.cos_phi, phi_from.c_str());
  std::printf("%4s %11s %11s %11s %11s %11s %5s %11s\n", "sec", "lo [m]", "hi [m]", "v_sec", "v_chord",
              "front [m]", "wet", "arrival [s]");
  for (std::size_t k = 0; k < r.sections.size(); ++k) {
    const SectionStats& st = r.sections[k];
    std::printf("%4zu %11.5g %11.5g %11.5g %11.5g %11.5g %5zu %11.5g\n", k + 1, st.lo, st.hi, st.v_sec,
                st.v_chord, st.front_last, st.n_wet, st.arrival);
  }
  std::printf("v_mean (Eq. 5.25): %.6g m/s; s: %.6g m/s (s/v_mean %.4g); from window ends: %.6g m/s, s %.6g m/s\n",
              r.v_mean, r.s, r.s_rel, r.v_chord_mean, r.s_chord);
  if (std::isfinite(o.plane)) {
    if (std::isfinite(r.arrival))
      std::printf("arrival at %s = %.6g m (%.6g m from the inlet): t = %.6g s%s\n", ax, plane,
                  r.plane_distance, r.arrival, r.arrived_at_first ? " (already there in the first snapshot)" : "");
    else
      std::printf("arrival at %s = %.6g m (%.6g m from the inlet): not reached\n", ax, plane, r.plane_distance);
  }
  if (o.aperture > 0) {
    std::printf("v* = v_mean/b (Eq. 5.27): %.6g 1/s; K_s = (b^2/12) rho g/mu (Eq. 5.23): %.6g m/s\n",
                r.v_norm, r.K_s);
    if (o.Q > 0)
      std::printf("q = Q/(b d) (Eq. 5.26): %.6g m/s; q/(K_s cos phi) = %.4g (%s, Eq. 5.22)\n", r.q,
                  r.q_over_Ks_cos_phi,
                  r.q_over_Ks_cos_phi >= 1 ? ">= 1: stable, flat front expected" : "< 1: unstable front, fingering expected");
  }
  if (o.want_tips && o.link > 0)
    std::printf("fingertips (detached clusters >= %zu particles, window): %zu observations; mean L_tip %.5g m, "
                "mean v %.5g m/s, mean v_hat %s\n",
                std::max(o.tip_min_particles, o.min_cluster), r.tips.size(), r.tip_mean_length,
                r.tip_mean_velocity,
                std::isfinite(r.tip_mean_v_hat) ? fmt::format("{:.5g}", r.tip_mean_v_hat).c_str()
                : r.tips.empty()                ? "n/a (no fingertip observed)"
                                                : "n/a (v/(K_s cos phi) needs --aperture)");

  if (!c.csv.empty()) {
    std::string t = "section,lo,hi,v_sec,v_chord,front_first,front_last,n_wet,arrival\n";
    for (std::size_t k = 0; k < r.sections.size(); ++k) {
      const SectionStats& st = r.sections[k];
      t += fmt::format("{},{},{},{},{},{},{},{},{}\n", k + 1, num(st.lo), num(st.hi), num(st.v_sec),
                       num(st.v_chord), num(st.front_first), num(st.front_last), st.n_wet, num(st.arrival));
    }
    write_file_atomic(c.csv, t);
  }
  if (!c.fronts_csv.empty()) {
    std::string t = "time,front_max,n_fluid,n_counted";
    for (int k = 1; k <= o.sections; ++k) t += fmt::format(",z_{}", k);
    t += "\n";
    for (const FrontSample& s : r.samples) {
      t += fmt::format("{},{},{},{}", num(s.time), num(s.front_max), s.n_fluid, s.n_counted);
      for (double z : s.front) t += "," + num(z);
      t += "\n";
    }
    write_file_atomic(c.fronts_csv, t);
  }
  if (!c.tips_csv.empty()) {
    std::string t = "time,n,lead,trail,length,width,centre_width,velocity,v_hat,length_cos_phi\n";
    for (const Fingertip& f : r.tips)
      t += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", num(f.time), f.n, num(f.lead), num(f.trail),
                       num(f.length), num(f.width), num(f.centre_width), num(f.velocity), num(f.v_hat),
                       num(f.length_cos_phi));
    write_file_atomic(c.tips_csv, t);
  }
  if (!c.json.empty()) {
    using nlohmann::json;
    auto jn = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    json j = {{"run", run.dir}, {"flow_axis", along_plane ? (o.flow.sign < 0 ? "-v" : "+v") : flow_text},
              {"flow_coordinate", coord_name}, {"flow_direction", {e_flow.x, e_flow.y, e_flow.z}},
              {"width_axis", c.width}, {"sections", o.sections},
              {"origin", origin}, {"width_lo", o.width_lo}, {"width_hi", o.width_hi}, {"width", r.width},
              {"t0", r.t0}, {"t1", r.t1}, {"n_snapshots", r.samples.size()}, {"n_window", r.n_window},
              {"v_mean", r.v_mean}, {"s", r.s}, {"s_rel", jn(r.s_rel)}, {"v_chord_mean", r.v_chord_mean},
              {"s_chord", r.s_chord}, {"plane", jn(plane)}, {"plane_distance", jn(r.plane_distance)},
              {"arrival", jn(r.arrival)}, {"arrived_at_first", r.arrived_at_first},
              {"aperture", o.aperture}, {"Q", o.Q}, {"q", jn(r.q)}, {"v_norm", jn(r.v_norm)},
              {"K_s", jn(r.K_s)}, {"q_over_Ks_cos_phi", jn(r.q_over_Ks_cos_phi)}, {"cos_phi", o.cos_phi},
              {"phi_deg", phi_deg}, {"phi_from", phi_from},
              {"min_cluster", o.min_cluster}, {"link", o.link}, {"n_tips", r.tips.size()},
              {"tip_mean_length", jn(r.tip_mean_length)}, {"tip_mean_velocity", jn(r.tip_mean_velocity)},
              {"tip_mean_v_hat", jn(r.tip_mean_v_hat)}};
    if (!warning.empty()) j["warning"] = warning;
    j["section"] = json::array();
    for (const SectionStats& st : r.sections)
      j["section"].push_back({{"lo", st.lo}, {"hi", st.hi}, {"v_sec", st.v_sec}, {"v_chord", st.v_chord},
                              {"front_first", st.front_first}, {"front_last", st.front_last},
                              {"n_wet", st.n_wet}, {"arrival", jn(st.arrival)}});
    j["series"] = json::array();
    for (const FrontSample& s : r.samples) {
      json z = json::array();
      for (double v : s.front) z.push_back(jn(v));
      j["series"].push_back({{"time", s.time}, {"front_max", jn(s.front_max)}, {"front", z}});
    }
    j["tips"] = json::array();
    for (const Fingertip& f : r.tips)
      j["tips"].push_back({{"time", f.time}, {"n", f.n}, {"lead", f.lead}, {"trail", f.trail},
                           {"length", f.length}, {"width", f.width}, {"velocity", jn(f.velocity)},
                           {"v_hat", jn(f.v_hat)}, {"length_cos_phi", f.length_cos_phi},
                           {"centre_width", jn(f.centre_width)}});
    write_file_atomic(c.json, json_text(j));
  }
  return 0;
}

struct SlidingCli {
  std::string run, direction, csv, json;
  double sigma = 0.07314, mu = NAN, rho = NAN, g = NAN, alpha = NAN, dx = NAN;
  double t_from = -INFINITY, t_to = INFINITY;
  bool largest = false;
};

// "x", "-y", ... or "a,b,c".
Vec3 parse_direction(const std::string& text) {
  if (text.find(',') == std::string::npos) {
    const AxisDirection a = axis_direction_option("--direction", text);
    Vec3 e;
    e[a.axis] = a.sign;
    return e;
  }
  Vec3 e;
  std::size_t pos = 0;
  double big = 0;
  for (int d = 0; d < 3; ++d) {
    const std::size_t end = text.find(',', pos);
    if ((d < 2) == (end == std::string::npos))
      throw std::invalid_argument("--direction '" + text + "': expected an axis (e.g. -y) or three numbers a,b,c");
    const std::optional<double> v = whole_number_text(text.substr(pos, end - pos));
    if (!v)
      throw std::invalid_argument("--direction '" + text + "': component " + std::to_string(d + 1) +
                                  " is not a finite number");
    e[d] = *v;
    big = std::max(big, std::abs(*v));
    pos = end + 1;
  }
  if (!(big > 0)) throw std::invalid_argument("--direction '" + text + "': zero vector");
  e = (1.0 / big) * e;  // (first to the largest component: |e| of 1e308s would overflow)
  return (1.0 / norm(e)) * e;
}

int analyze_sliding_cli(const SlidingCli& c) {
  check_window(c.t_from, c.t_to);
  const RunSeries run = load_run_series(c.run);
  check_outputs({{"--csv", c.csv}, {"--json", c.json}}, run.inputs());
  SlidingOptions o;
  o.sigma = c.sigma;
  // (A time-dependent mu, like g below: the value at the window's start, or the schedule's end;
  // so too the values a restart's --set changed.)
  const double t_case = std::isfinite(c.t_from) ? c.t_from : INFINITY;
  const RunSeries then = case_at(run, t_case);
  o.mu = std::isfinite(c.mu) ? c.mu : case_number_at(then, "fluid", "mu", t_case, 1.296e-3);
  const double rho0 = case_number(run, "particles", "rho0", 1000, /*positive=*/true);
  o.rho = std::isfinite(c.rho) ? c.rho : rho0;
  // With a time-dependent g (e.g. tilted after start-up), the gravity in effect at the start
  // of the analysis window, or at the end of the schedule when no window is given.
  const Vec3 gvec = case_gravity_at(then, t_case);
  o.g = std::isfinite(c.g) ? c.g : norm(gvec);
  const double dx = std::isfinite(c.dx) ? c.dx : case_number(run, "particles", "dx", NAN, /*positive=*/true);
  if (!(dx > 0)) throw std::runtime_error(run.dir + ": no run.json with particles.dx; pass --dx");
  o.particle_volume = dx * dx * dx;  // m0 / rho0
  o.t_from = c.t_from;
  o.t_to = c.t_to;
  if (!c.direction.empty()) {
    o.direction = parse_direction(c.direction);
  } else {
    // The first surface body's normal (rotated by inclination_deg about z), else +y.
    Vec3 normal{0, 1, 0};
    const nlohmann::json bodies = run.cas.is_object() ? run.cas.value("body", nlohmann::json()) : nullptr;
    if (!bodies.is_null() && !bodies.is_array()) bad_key(run, "body", "an array of bodies");
    for (const auto& b : bodies.is_array() ? bodies : nlohmann::json::array()) {
      if (!b.is_object() || !b.contains("shape") || b["shape"] != "surface" || !b.contains("surface")) continue;
      const nlohmann::json inc = b["surface"].is_object() ? b["surface"].value("inclination_deg", nlohmann::json(0.0))
                                                          : nlohmann::json();
      if (!inc.is_number()) bad_key(run, "body.surface.inclination_deg", "a number");
      const double a = inc.get<double>() * M_PI / 180;
      normal = {std::sin(a), std::cos(a), 0};
      break;
    }
    double alpha = 0;
    if (!downhill_from_gravity(gvec, normal, o.direction, alpha))
      throw std::runtime_error(
          "cannot infer the downhill direction (gravity is zero or normal to the surface); pass --direction");
  }
  const double gn = norm(gvec);
  o.alpha_deg = std::isfinite(c.alpha) ? c.alpha
                : gn > 0 ? std::asin(std::clamp(dot(o.direction, gvec) / gn, -1.0, 1.0)) * 180 / M_PI
                         : 0;

  // On periodic axes the droplet is followed across the faces: each snapshot's fluid is
  // unwrapped next to the last centroid (the first next to its circular mean).
  PeriodicLengths periodic;
  const std::array<bool, 3> per = case_periodic(run);
  for (int a = 0; a < 3; ++a)
    if (per[a]) {
      const Vec3 lo = case_domain(run, "lo"), hi = case_domain(run, "hi");
      if (!(hi[a] > lo[a])) bad_key(run, "domain.hi", "a corner above domain.lo on a periodic axis");
      periodic.L[a] = hi[a] - lo[a];
      periodic.lo[a] = lo[a];
    }
  bool have_reference = false;
  Vec3 reference;
  std::vector<SlidingSample> samples;
  for (const auto& [t, path] : run.snapshots) {
    const Snapshot s = read_snapshot(path);
    auto [idx, pos] = fluid_of(s);
    if (pos.empty()) {
      // (a run that ended out of fluid, or whose droplet had not come in yet: as contact-angle's
      // snapshots without a fit, left out with a note; the window needs two with fluid)
      std::fprintf(stderr, "pfsph: note: %s (t = %.6g s): no fluid particles; left out%s\n", path.c_str(), s.time,
                   s.time >= o.t_from && s.time <= o.t_to ? "" : " (outside the window)");
      continue;
    }
    if (periodic.any()) {
      if (!have_reference) reference = periodic_centre(pos, periodic);
      unwrap_near(pos, reference, periodic);
    }
    if (c.largest) {
      const Clusters cl = find_clusters(pos, 1.5 * dx);
      const std::uint32_t best =
          std::uint32_t(std::max_element(cl.size.begin(), cl.size.end()) - cl.size.begin());
      std::vector<std::size_t> keep_idx;
      std::vector<Vec3> keep;
      for (std::size_t i = 0; i < pos.size(); ++i)
        if (cl.label[i] == best) {
          keep_idx.push_back(idx[i]);
          keep.push_back(pos[i]);
        }
      idx.swap(keep_idx);
      pos.swap(keep);
    }
    const std::vector<Vec3> vel = field_vec3(s, path, "velocity", idx);
    std::vector<double> rho;
    if (const SnapshotField* f = finite_field(s, path, "density", 1, idx))
      for (std::size_t i : idx) rho.push_back(f->values[i]);
    samples.push_back(sliding_sample(s.time, pos, vel.empty() ? nullptr : &vel, rho.empty() ? nullptr : &rho,
                                     rho0 * o.particle_volume));
    reference = samples.back().centroid;
    have_reference = true;
  }
  SlidingResult r;
  try {
    r = analyze_sliding(samples, o);
  } catch (const std::exception& e) {
    throw std::runtime_error(run.dir + ": " + e.what());
  }
  // (each input is a finite number; large ones can still overflow V, Ca or Bo)
  if (!(std::isfinite(r.volume) && std::isfinite(r.Ca) && std::isfinite(r.Bo) && std::isfinite(r.Bo_sin_alpha)))
    throw std::runtime_error(fmt::format("V = {}, Ca = {}, Bo = {}: not finite numbers; check --dx, --sigma, "
                                         "--mu, --rho and --g", r.volume, r.Ca, r.Bo));

  std::printf("run: %s (%zu snapshots; window %.6g .. %.6g s, %zu snapshots)\n", run.dir.c_str(),
              r.series.size(), r.t0, r.t1, r.n_window);
  std::printf("downhill direction (%.4f, %.4f, %.4f), alpha = %.3g deg from the horizontal\n",
              o.direction.x, o.direction.y, o.direction.z, o.alpha_deg);
  std::printf("%12s %8s %12s %12s %12s %12s\n", "time [s]", "n", "x [m]", "v_centroid", "v_particles", "v_cross");
  for (const SlidingPoint& p : r.series)
    std::printf("%12.6g %8zu %12.6g %12.5g %12.5g %12.5g\n", p.time, p.n, p.position, p.v_centroid,
                p.v_particles, p.v_cross);
  std::printf("steady velocity v: %.6g m/s (centroid fit %.6g m/s); drift dv/dt %.4g m/s^2 (%.3g of v over the window)\n",
              r.v, r.v_centroid_fit, r.drift, r.drift_rel);
  std::printf("V = N dx^3 (N = %zu): %.6g m^3; from the core density, N m0/rho_core: %.6g m^3\n", r.n_particles,
              r.volume, r.volume_measured);
  std::printf("Ca = mu v/sigma (Eq. 4.29): %.6g; Bo = rho g V^(2/3)/sigma (Eq. 4.30): %.6g; Bo sin(alpha): %.6g\n",
              r.Ca, r.Bo, r.Bo_sin_alpha);
  std::printf("(sigma %.6g N/m, mu %.6g Pa s, rho %.6g kg/m^3, g %.6g m/s^2)\n", o.sigma, o.mu, o.rho, o.g);

  if (!c.csv.empty()) {
    std::string t = "time,n,cx,cy,cz,position,v_centroid,v_particles,v_cross\n";
    for (const SlidingPoint& p : r.series)
      t += fmt::format("{},{},{},{},{},{},{},{},{}\n", num(p.time), p.n, num(p.centroid.x), num(p.centroid.y),
                       num(p.centroid.z), num(p.position), num(p.v_centroid), num(p.v_particles), num(p.v_cross));
    write_file_atomic(c.csv, t);
  }
  if (!c.json.empty()) {
    using nlohmann::json;
    auto jn = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    json j = {{"run", run.dir}, {"direction", {o.direction.x, o.direction.y, o.direction.z}},
              {"alpha_deg", o.alpha_deg}, {"sigma", o.sigma}, {"mu", o.mu}, {"rho", o.rho}, {"g", o.g},
              {"t0", r.t0}, {"t1", r.t1}, {"n_window", r.n_window}, {"v", r.v},
              {"v_centroid_fit", r.v_centroid_fit}, {"drift", r.drift}, {"drift_rel", r.drift_rel},
              {"n_particles", r.n_particles}, {"volume", r.volume}, {"volume_measured", jn(r.volume_measured)},
              {"Ca", r.Ca}, {"Bo", r.Bo}, {"Bo_measured", jn(r.Bo_measured)}, {"sin_alpha", r.sin_alpha},
              {"Bo_sin_alpha", r.Bo_sin_alpha}};
    j["series"] = json::array();
    for (const SlidingPoint& p : r.series)
      j["series"].push_back({{"time", p.time}, {"n", p.n}, {"centroid", {p.centroid.x, p.centroid.y, p.centroid.z}},
                             {"position", p.position}, {"v_centroid", p.v_centroid},
                             {"v_particles", jn(p.v_particles)}, {"v_cross", jn(p.v_cross)}});
    write_file_atomic(c.json, json_text(j));
  }
  return 0;
}

// ---- analyze roughness: the Hurst exponent of a surface in a particle file ------------------

struct RoughnessCli {
  std::string file, format = "auto", normal = "y", face = "first", type, json;
  double dx = 0;
  bool no_periodic = false;
};

int analyze_roughness_cli(const RoughnessCli& c) {
  const ParticleFileData d = read_particle_file(c.file, c.format, "give --format lammps, csv or xyz");
  std::vector<double> x, y, z;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!c.type.empty()) {
      if (!d.has_types()) throw std::runtime_error(c.file + ": --type given, but the file has no types");
      const std::uint32_t t = d.type[i];
      if (d.labels[t] != c.type && d.names[t] != c.type) continue;
    }
    x.push_back(d.x[i]), y.push_back(d.y[i]), z.push_back(d.z[i]);
  }
  if (x.empty()) throw std::runtime_error(c.file + ": no particles" + (c.type.empty() ? "" : " of type " + c.type));
  const int axis = c.normal == "x" ? 0 : c.normal == "y" ? 1 : 2;
  double dx = c.dx;
  if (!(dx > 0)) {  // the lattice spacing: the smallest gap between distinct coordinates
    dx = INFINITY;
    for (const auto* v : {&x, &y, &z}) {
      std::vector<double> s(*v);
      std::sort(s.begin(), s.end());
      for (std::size_t i = 1; i < s.size(); ++i)
        if (s[i] - s[i - 1] > 1e-12) dx = std::min(dx, s[i] - s[i - 1]);
    }
    if (!std::isfinite(dx)) throw std::runtime_error(c.file + ": cannot infer dx; give --dx");
  }
  check_outputs({{"--json", c.json}}, {{"particle file", c.file}});
  HeightField f;
  try {
    f = height_field_from_points(x, y, z, axis, dx, c.face);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(c.file + ": " + e.what());
  }
  RoughnessOptions o;
  o.periodic = !c.no_periodic;
  const HurstFit spec = fit_hurst_spectrum(f.h, f.nx, f.nz, f.dx, o);
  const int nmin = std::min(f.nx, f.nz);
  const HurstFit hdc = hdc_hurst(f.h, f.nx, f.nz, f.dx, 2, std::max(3, nmin / 16));
  double mean = 0, rms = 0, hmin = INFINITY, hmax = -INFINITY;
  for (double v : f.h) mean += v, hmin = std::min(hmin, v), hmax = std::max(hmax, v);
  mean /= f.h.size();
  for (double v : f.h) rms += (v - mean) * (v - mean);
  rms = std::sqrt(rms / f.h.size());
  std::printf("surface: %s, %zu particles, %d x %d columns, dx = %.6g m, face %s along %s\n", c.file.c_str(),
              x.size(), f.nx, f.nz, dx, c.face.c_str(), c.normal.c_str());
  std::printf("heights: mean %.6g m, rms %.6g m, range %.6g .. %.6g m\n", mean, rms, hmin, hmax);
  std::printf("zeta (power spectrum, %s, |q| %.4g..%.4g 1/m, %d bins): %.4f\n",
              o.periodic ? "periodic" : "Hann window", spec.lo, spec.hi, spec.points, spec.zeta);
  std::printf("zeta (height-difference correlation, r %.4g..%.4g m): %.4f\n", hdc.lo, hdc.hi, hdc.zeta);
  // A Hurst exponent lies in (0, 1); outside it, or from a small sample, the fit says little
  // (docs/analysis.md: 128 x 128 columns or more; the validation's walls are 200 x 200).
  std::vector<std::string> warnings;
  if (!(spec.zeta > 0 && spec.zeta < 1) || !(hdc.zeta > 0 && hdc.zeta < 1))
    warnings.push_back("a Hurst exponent lies between 0 and 1: this fit is not one");
  if (nmin < 64)
    warnings.push_back(fmt::format("{} x {} columns give few scales to fit (the spectrum's fit {} bins); "
                                   "use 128 x 128 or more", f.nx, f.nz, spec.points));
  for (const auto& w : warnings) std::fprintf(stderr, "pfsph: warning: %s\n", w.c_str());
  if (!c.json.empty()) {
    const nlohmann::json j = {{"file", c.file}, {"n_particles", x.size()}, {"nx", f.nx}, {"nz", f.nz},
                              {"dx", dx}, {"normal", c.normal}, {"face", c.face}, {"periodic", o.periodic},
                              {"zeta", spec.zeta}, {"slope", spec.slope}, {"q_lo", spec.lo}, {"q_hi", spec.hi},
                              {"bins", spec.points}, {"zeta_hdc", hdc.zeta}, {"hdc_r_lo", hdc.lo},
                              {"hdc_r_hi", hdc.hi}, {"mean", mean}, {"rms", rms}, {"min", hmin}, {"max", hmax},
                              {"warnings", warnings}};
    write_file_atomic(c.json, json_text(j));
  }
  return 0;
}

// ---- analyze infiltration: matrix water, wetting front, water level, outflow (Ch. 6) -------

// A run directory whose run.json holds the resolved case (the matrix analyses need it).
RunSeries load_run_with_case(const std::string& dir) {
  RunSeries run = load_run_series(dir);
  if (!run.cas.is_object())
    throw std::runtime_error(run.dir + ": no run.json (the analysis needs the run's resolved case)");
  return run;
}

// `text` (an axis with a sign), or else the axis of gravity's largest component pointing along
// gravity (down) or against it (up); an error without gravity. Gravity: at the last snapshot's
// time (a gravity.g_schedule, e.g. g switched on after a start at g = 0: static g alone would
// be 0), or, when it is 0 there, the first nonzero point of the schedule.
AxisDirection axis_or_gravity(const std::string& text, const RunSeries& run, bool up) {
  if (!text.empty()) return axis_direction_option("--axis", text);
  const double t_last = run.snapshots.back().first;
  const RunSeries then = case_at(run, t_last);
  Vec3 g = case_gravity_at(then, t_last);
  if (const nlohmann::json pts = case_key(then, "gravity", "g_schedule"); !(norm(g) > 0) && pts.is_array())
    for (std::size_t k = 0; k < pts.size() && !(norm(g) > 0); ++k)
      if (pts[k].is_array() && !pts[k].empty() && pts[k][0].is_number())
        g = case_gravity_at(then, pts[k][0].get<double>());
  int a = 0;
  for (int k = 1; k < 3; ++k) if (std::abs(g[k]) > std::abs(g[a])) a = k;
  if (!(std::abs(g[a]) > 0)) throw std::runtime_error("the run has no gravity (gravity.g and its schedule are 0): pass --axis");
  const double down = g[a] < 0 ? -1.0 : 1.0;
  return {a, up ? -down : down};
}

struct HeadProfileCli {
  std::string run, axis, csv, json;
  std::vector<double> at;  // snapshot times (the nearest snapshot each); empty: all
};

// Porous flags of a snapshot's particles from the run's materials (run.json: material[k].porous).
std::vector<std::uint8_t> porous_flags(const Snapshot& s, const RunSeries& run) {
  std::vector<std::uint8_t> porous_material;
  const nlohmann::json ms = run.cas.value("material", nlohmann::json::array());
  if (!ms.is_array()) bad_key(run, "material", "an array of materials");
  for (const auto& m : ms) {
    const nlohmann::json p = m.is_object() ? m.value("porous", nlohmann::json(false)) : nlohmann::json();
    if (!p.is_boolean()) bad_key(run, "material.porous", "true or false");
    porous_material.push_back(p.get<bool>() ? 1 : 0);
  }
  std::vector<std::uint8_t> porous(s.position.size(), 0);
  for (std::size_t i = 0; i < porous.size(); ++i) {
    const std::uint16_t m = s.material.empty() ? 0 : s.material[i];
    porous[i] = s.type[i] != 0 && m < porous_material.size() && porous_material[m];
  }
  return porous;
}

int analyze_head_profile_cli(const HeadProfileCli& c) {
  const RunSeries run = load_run_with_case(c.run);
  check_outputs({{"--csv", c.csv}, {"--json", c.json}}, run.inputs());
  HeadProfileOptions o;
  o.dx = case_number(run, "particles", "dx", 0, /*positive=*/true);
  o.up = axis_or_gravity(c.axis, run, /*up=*/true);
  std::vector<std::size_t> picked;  // snapshot indices
  if (c.at.empty()) {
    for (std::size_t k = 0; k < run.snapshots.size(); ++k) picked.push_back(k);
  } else {
    for (double t : c.at) {
      std::size_t best = 0;
      for (std::size_t k = 1; k < run.snapshots.size(); ++k)
        if (std::abs(run.snapshots[k].first - t) < std::abs(run.snapshots[best].first - t)) best = k;
      picked.push_back(best);
    }
  }
  const char ax = "xyz"[o.up.axis];
  const std::string axis_name = fmt::format("{}{}", o.up.sign > 0 ? "+" : "-", ax);
  std::printf("run: %s (%zu of %zu snapshots); elevation e along %s, layers of dx = %.6g m\n", run.dir.c_str(),
              picked.size(), run.snapshots.size(), axis_name.c_str(), o.dx);
  std::printf("%11s %7s %11s %11s %15s %11s\n", "time [s]", "layers", "e_low [m]", "e_high [m]", "psi range [m]", "water table");
  std::string csv = "time,elevation_m,n,psi_mean_m,psi_sd_m,theta_mean,saturation_mean,head_mean_m\n";
  nlohmann::json snaps = nlohmann::json::array();
  for (std::size_t k : picked) {
    const std::string& path = run.snapshots[k].second;
    const Snapshot s = read_snapshot(path);
    const std::vector<std::uint8_t> porous = porous_flags(s, run);
    std::vector<std::size_t> idx;  // (the porous particles: the arrays are read there)
    for (std::size_t i = 0; i < porous.size(); ++i)
      if (porous[i]) idx.push_back(i);
    const SnapshotField *ps = finite_field(s, path, "psi", 1, idx), *th = finite_field(s, path, "theta", 1, idx),
                        *se = finite_field(s, path, "saturation", 1, idx);
    if (!ps || !th || !se)
      throw std::runtime_error(path + ": no 'psi', 'theta' and 'saturation' arrays (a run without the Richards part?)");
    if (std::isnan(o.origin)) {  // (the layers of the first snapshot picked, kept for the others)
      double lo = INFINITY;
      for (std::size_t i = 0; i < porous.size(); ++i)
        if (porous[i]) lo = std::min(lo, o.up.sign * s.position[i][o.up.axis]);
      if (!std::isfinite(lo)) throw std::runtime_error(path + ": no porous particles (no porous [[material]] in the case)");
      o.origin = lo;
    }
    const HeadProfile p = measure_head_profile(
        {&s.position, &porous, &ps->values, &th->values, &se->values}, o);
    if (p.layers.empty()) throw std::runtime_error(path + ": no porous particles");
    double pmin = INFINITY, pmax = -INFINITY;
    nlohmann::json layers = nlohmann::json::array();
    for (const HeadLayer& l : p.layers) {
      pmin = std::min(pmin, l.psi_mean);
      pmax = std::max(pmax, l.psi_mean);
      csv += fmt::format("{},{},{},{},{},{},{},{}\n", num(s.time), num(l.elevation), l.n, num(l.psi_mean),
                         num(l.psi_sd), num(l.theta_mean), num(l.saturation_mean), num(l.head_mean));
      layers.push_back({{"elevation", l.elevation}, {"n", l.n}, {"psi_mean", l.psi_mean}, {"psi_sd", l.psi_sd},
                        {"theta_mean", l.theta_mean}, {"saturation_mean", l.saturation_mean},
                        {"head_mean", l.head_mean},
                        // (the CSV's names, with their units; the names above kept for scripts)
                        {"elevation_m", l.elevation}, {"psi_mean_m", l.psi_mean}, {"psi_sd_m", l.psi_sd},
                        {"head_mean_m", l.head_mean}});
    }
    const std::string table = std::isfinite(p.water_table) ? fmt::format("{:.6g}", p.water_table) : "none";
    const std::string range = fmt::format("{:.3g}..{:.3g}", pmin, pmax);
    std::printf("%11.6g %7zu %11.6g %11.6g %15s %11s\n", s.time, p.layers.size(), p.layers.front().elevation,
                p.layers.back().elevation, range.c_str(), table.c_str());
    snaps.push_back({{"time", s.time}, {"snapshot", path},
                     {"water_table", std::isfinite(p.water_table) ? nlohmann::json(p.water_table) : nlohmann::json()},
                     {"layers", layers}});
  }
  std::printf("water table: the lowest e where the layer-mean psi crosses 0 going up (none: no such crossing)\n");
  if (!c.csv.empty()) write_file_atomic(c.csv, csv);
  if (!c.json.empty()) {
    nlohmann::json j = {{"run", run.dir}, {"up_axis", axis_name}, {"dx", o.dx}, {"snapshots", snaps}};
    write_file_atomic(c.json, json_text(j));
  }
  return 0;
}

struct InfiltrationCli {
  std::string run, axis, csv, series_csv, json;
  double surface = NAN, wet = 0.5, at = NAN, Q = 0;
  std::vector<double> lat_lo, lat_hi;  // two values each, or empty
  bool no_snapshots = false;
};

int analyze_infiltration_cli(const InfiltrationCli& c) {
  // (an inverted plan: the option's values named, not the library's "empty plan")
  for (int a = 0; a < 2 && c.lat_lo.size() == 2 && c.lat_hi.size() == 2; ++a)
    if (!(c.lat_hi[a] > c.lat_lo[a]))
      throw std::runtime_error(fmt::format("--lateral-lo {:g} {:g} --lateral-hi {:g} {:g}: expected hi > lo on both "
                                           "axes (on the {} axis of the plan hi {:g} <= lo {:g})",
                                           c.lat_lo[0], c.lat_lo[1], c.lat_hi[0], c.lat_hi[1],
                                           a == 0 ? "first" : "second", c.lat_hi[a],
                                           c.lat_lo[a]));
  const RunSeries run = load_run_with_case(c.run);
  check_outputs({{"--csv", c.csv}, {"--series-csv", c.series_csv}, {"--json", c.json}}, run.inputs());
  InfiltrationOptions o;
  o.dx = case_number(run, "particles", "dx", 0, /*positive=*/true);
  o.v0 = o.dx * o.dx * o.dx;  // m0/rho0 (spec: m0 = rho0 dx^3)
  o.wet_saturation = c.wet;
  const double rho0 = case_number(run, "particles", "rho0", 1000, /*positive=*/true);
  o.down = axis_or_gravity(c.axis, run, /*up=*/false);
  int lat[2] = {o.down.axis == 0 ? 1 : 0, o.down.axis == 2 ? 1 : 2};

  std::vector<InfiltrationSample> samples;
  if (!c.no_snapshots) {
    for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
      const std::string& path = run.snapshots[k].second;
      const Snapshot s = read_snapshot(path);
      const std::vector<std::uint8_t> porous = porous_flags(s, run);
      std::size_t n_porous = 0;
      std::vector<std::size_t> idx;  // (fluid and porous particles: the arrays are read there)
      for (std::size_t i = 0; i < porous.size(); ++i) {
        n_porous += porous[i];
        if (porous[i] || s.type[i] == 0) idx.push_back(i);
      }
      const SnapshotField *th = finite_field(s, path, "theta", 1, idx), *se = finite_field(s, path, "saturation", 1, idx);
      if (!th || !se)
        throw std::runtime_error(path + ": no 'theta' and 'saturation' arrays (a run without the Richards part?)");
      if (k == 0) {
        if (n_porous == 0) throw std::runtime_error(path + ": no porous particles (no porous [[material]] in the case)");
        // Surface: the upper face of the matrix; plan: the periodic domain's extent across the
        // depth axis, else the matrix's extent plus dx/2 on each side.
        double top = INFINITY, lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (std::size_t i = 0; i < porous.size(); ++i) {
          if (!porous[i]) continue;
          top = std::min(top, o.down.sign * s.position[i][o.down.axis]);
          for (int a = 0; a < 2; ++a) {
            lo[a] = std::min(lo[a], s.position[i][lat[a]]);
            hi[a] = std::max(hi[a], s.position[i][lat[a]]);
          }
        }
        o.surface = std::isfinite(c.surface) ? o.down.sign * c.surface : top - 0.5 * o.dx;
        const std::array<bool, 3> per = case_periodic(run);
        for (int a = 0; a < 2; ++a) {
          const bool periodic = per[lat[a]];
          const double dlo = periodic ? case_domain(run, "lo")[lat[a]] : 0, dhi = periodic ? case_domain(run, "hi")[lat[a]] : 0;
          o.lateral_lo[a] = c.lat_lo.size() == 2 ? c.lat_lo[a] : periodic ? dlo : lo[a] - 0.5 * o.dx;
          o.lateral_hi[a] = c.lat_hi.size() == 2 ? c.lat_hi[a] : periodic ? dhi : hi[a] + 0.5 * o.dx;
        }
        // The depth's columns (one per dx x dx of the plan) are arrays: a plan of metres at a
        // dx of 1e-4 m would be 1e10 of them (std::bad_alloc).
        for (int a = 0; a < 2; ++a)  // (one of the two options given, the other the default)
          if (!(o.lateral_hi[a] > o.lateral_lo[a]))
            throw std::runtime_error(fmt::format(
                "--lateral-lo/--lateral-hi: the plan's axis {} runs from {:g} to {:g} m: expected hi > lo",
                "xyz"[lat[a]], o.lateral_lo[a], o.lateral_hi[a]));
        double columns = 1;
        for (int a = 0; a < 2; ++a)
          columns *= std::max(1.0, std::ceil((o.lateral_hi[a] - o.lateral_lo[a]) / o.dx - 1e-9));
        const double most = std::max(1e6, 4.0 * double(n_porous));
        if (!(columns <= most))
          throw std::runtime_error(fmt::format(
              "{}the plan [{:g}, {:g}] x [{:g}, {:g}] m spans {:.4g} columns of dx = {:g} m, more than {:.4g} "
              "(the larger of 1e6 and 4 x the {} porous particles): expected a plan about the matrix, in m",
              c.lat_lo.size() == 2 ? "--lateral-lo/--lateral-hi: " : "", o.lateral_lo[0], o.lateral_hi[0],
              o.lateral_lo[1], o.lateral_hi[1], columns, o.dx, most, n_porous));
      }
      if (n_porous == 0)
        throw std::runtime_error(path + ": no porous particles (written with an older pfsph that left solids "
                                        "out of later snapshots? pass --no-snapshots)");
      InfiltrationFrame f{s.time, &s.position, &s.type, &porous, &th->values, &se->values};
      samples.push_back(measure_infiltration(f, o));
    }
  }

  const SeriesTable t = read_series((fs::path(run.dir) / "series.csv").string());
  auto column = [&t](const char* name) {  // (a nan in the series would end up in eta)
    std::vector<double> v = t.values(name);
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]))
        throw std::runtime_error(fmt::format("{}: column '{}', data row {}: {} is not a finite number", t.path, name,
                                             k + 1, v[k]));
    return v;
  };
  const OutflowResult out = outflow_series(column("time"), column("requested_volume"), column("injected_volume"),
                                           column("removed_volume"), column("water_fluid"),
                                           column("water_matrix"), column("water_drift"), c.Q);
  if (out.samples.empty() && samples.empty())
    throw std::runtime_error(t.path + ": no rows (and --no-snapshots): nothing to report");
  const char ax = "xyz"[o.down.axis];
  std::printf("run: %s (%zu snapshots, %zu series rows)\n", run.dir.c_str(), samples.size(), out.samples.size());
  if (!samples.empty()) {
    const double area = (o.lateral_hi[0] - o.lateral_lo[0]) * (o.lateral_hi[1] - o.lateral_lo[1]);
    std::printf("depth axis: %s%c into the matrix, surface at %c = %.6g m; plan area %.6g m^2; wetted: Se >= %.3g\n",
                o.down.sign > 0 ? "+" : "-", ax, ax, o.down.sign * o.surface, area, o.wet_saturation);
    std::printf("%11s %11s %11s %9s %9s %11s %11s %11s %11s\n", "time [s]", "fluid [m3]", "matrix [m3]", "Se_mean",
                "wet", "depth [m]", "depth_mean", "level [m]", "level_max");
    for (const auto& s : samples)
      std::printf("%11.5g %11.5g %11.5g %9.4f %9.4f %11.5g %11.5g %11.5g %11.5g\n", s.time, s.water_fluid,
                  s.water_matrix, s.saturation_mean, s.wet_fraction, s.depth_max, s.depth_mean, s.level, s.level_max);
  }
  const OutflowSample& last = out.samples.empty() ? OutflowSample{} : out.samples.back();
  if (out.samples.empty())
    std::printf("%s: no rows: outflow and eta unknown\n", t.path.c_str());
  else if (std::isfinite(out.arrival))
    std::printf("arrival at the outlet (first outflow): t = %.6g s (after %.6g s)\n", out.arrival, out.arrival_after);
  else
    std::printf("arrival at the outlet: no outflow up to t = %.6g s\n", last.time);
  if (!out.samples.empty())
    std::printf("at t = %.6g s: requested %.6g m^3, injected %.6g m^3, outflow %.6g m^3 (%.6g kg), eta (Eq. 6.29) %s\n",
              last.time, last.requested, last.injected, last.outflow, rho0 * last.outflow, num(last.eta).c_str());
  const double eta_t = std::isfinite(c.at) ? eta_at(out, c.at) : NAN;
  if (std::isfinite(c.at)) std::printf("eta at t = %.6g s: %s\n", c.at, num(eta_t).c_str());
  std::printf("water balance: max |drift| %.3g\n", out.max_abs_drift);

  if (!c.csv.empty()) {
    std::string text = "time,n_fluid,n_porous,n_wet,water_fluid,water_matrix,saturation_mean,saturation_max,"
                       "wet_fraction,depth_max,depth_mean,level,level_max,water_above\n";
    for (const auto& s : samples)
      text += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", num(s.time), s.n_fluid, s.n_porous, s.n_wet,
                          num(s.water_fluid), num(s.water_matrix), num(s.saturation_mean), num(s.saturation_max),
                          num(s.wet_fraction), num(s.depth_max), num(s.depth_mean), num(s.level), num(s.level_max),
                          num(s.water_above));
    write_file_atomic(c.csv, text);
  }
  if (!c.series_csv.empty()) {
    // water_carried: series.csv's carried remainder (nan for a run whose series.csv predates it)
    const std::vector<double> carried =
        t.column("water_carried") >= 0 ? column("water_carried") : std::vector<double>(out.samples.size(), NAN);
    std::string text =
        "time,requested_volume,injected_volume,outflow_volume,outflow_mass,eta,water_fluid,water_matrix,water_drift,"
        "water_carried\n";
    for (std::size_t k = 0; k < out.samples.size(); ++k) {
      const auto& s = out.samples[k];
      text += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", num(s.time), num(s.requested), num(s.injected),
                          num(s.outflow), num(rho0 * s.outflow), num(s.eta), num(s.water_fluid),
                          num(s.water_matrix), num(s.drift), num(carried[k]));
    }
    write_file_atomic(c.series_csv, text);
  }
  if (!c.json.empty()) {
    auto jnum = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    nlohmann::json j;
    j["depth_axis"] = fmt::format("{}{}", o.down.sign > 0 ? "+" : "-", ax);
    j["surface"] = samples.empty() ? nlohmann::json() : jnum(o.down.sign * o.surface);
    j["wet_saturation"] = o.wet_saturation;
    j["arrival"] = jnum(out.arrival);
    j["arrival_after"] = jnum(out.arrival_after);
    j["eta_final"] = jnum(last.eta);
    j["eta_at"] = jnum(eta_t);
    j["at"] = jnum(c.at);
    j["outflow_volume"] = last.outflow;
    j["outflow_mass"] = rho0 * last.outflow;
    j["requested_volume"] = last.requested;
    j["max_abs_drift"] = out.max_abs_drift;
    j["snapshots"] = nlohmann::json::array();
    for (const auto& s : samples)
      j["snapshots"].push_back({{"time", s.time}, {"n_fluid", s.n_fluid}, {"n_porous", s.n_porous}, {"n_wet", s.n_wet},
                                {"water_fluid", s.water_fluid}, {"water_matrix", s.water_matrix},
                                {"saturation_mean", jnum(s.saturation_mean)}, {"saturation_max", jnum(s.saturation_max)},
                                {"wet_fraction", jnum(s.wet_fraction)}, {"depth_max", s.depth_max},
                                {"depth_mean", s.depth_mean}, {"level", s.level}, {"level_max", s.level_max},
                                {"water_above", s.water_above}});
    write_file_atomic(c.json, json_text(j));
  }
  return 0;
}

}  // namespace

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
  run->add_option("case", ro.case_path, "case file (TOML)")->check(CLI::ExistingFile);
  run->add_option("--out", ro.out_dir, "output directory (default out/<case name>)")->check(kNonEmpty);
  run->add_option("--restart", ro.restart_dir, "continue the run in this output directory")
      ->check(CLI::ExistingDirectory);
  run->add_option("--threads", ro.threads, "OpenMP threads (default: all cores)")->transform(kThreads);
  run->add_option("--set", ro.overrides, "override a case key: key=value (repeatable)");
  run->add_flag("--force", ro.force, "overwrite an earlier run in the output directory");
  run->add_flag("--quiet", ro.quiet, "no progress output");
  std::string max_wall;
  run->add_option("--max-wall-time", max_wall,
                  "stop (checkpoint, exit 4; continue with --restart) before a step would end this "
                  "long after the start: seconds, or a number with s, min or h (a batch job's limit "
                  "less a margin for the checkpoint)");

  std::string check_path;
  std::vector<std::string> check_over;
  int check_threads = 0;
  auto* check = app.add_subcommand("check", "validate a case file and estimate cost without running");
  check->add_option("case", check_path, "case file (TOML)")->required()->check(CLI::ExistingFile);
  check->add_option("--set", check_over, "override a case key: key=value (repeatable)");
  check->add_option("--threads", check_threads, "OpenMP threads for the timing")->transform(kThreads);
  int check_ranks = 1;
  check->add_option("--ranks", check_ranks, "also show the slabs and memory per rank of a run on this many MPI ranks")
      ->transform(count_check(1, 65536, "from 1 to 65536"));

  ExportOptions eo;
  auto* export_cmd = app.add_subcommand("export", "write the particles a case generates to a LAMMPS data, CSV or XYZ file");
  export_cmd->add_option("case", eo.case_path, "case file (TOML)")->required()->check(CLI::ExistingFile);
  export_cmd->add_option("--out", eo.out, "output file")->required()->check(kNonEmpty);
  export_cmd->add_option("--format", eo.format, "lammps, csv or xyz (default: from the --out extension)")
      ->check(CLI::IsMember({"lammps", "csv", "xyz"}));
  export_cmd->add_option("--body", eo.body, "only this body (default: all)")->check(kNonEmpty);
  export_cmd->add_option("--set", eo.overrides, "override a case key: key=value (repeatable)");
  export_cmd->add_flag("--force", eo.force, "overwrite an existing file (never the case file or a particle file it reads)");

  auto* analyze = app.add_subcommand("analyze", "measure what the dissertation's studies report");
  analyze->require_subcommand(1);
  std::string snap, case_file, json_out, csv_out;
  double surface_y = 0, fraction = 0.5, core_radius = 0;
  auto* ca = analyze->add_subcommand("contact-angle", "circle fits of a sessile droplet (Eq. 4.16)");
  ContactAngleSeriesCli cas;
  ca->add_option("snapshot", snap,
                 "VTU snapshot, or a run directory (or its snapshots.pvd) for the angle over the run")
      ->required()
      ->check(CLI::ExistingPath);
  ca->add_option("--case", case_file, "case file (default: the run's case.toml)");
  auto* sy = ca->add_option("--surface-y", surface_y, "height of the solid surface, m (default: top of the solid)")->check(kFinite);
  ca->add_option("--from", cas.t_from, "over a run: first snapshot time, s")->check(kFinite);
  ca->add_option("--to", cas.t_to, "over a run: last snapshot time, s")->check(kFinite);
  ca->add_option("--json", json_out, "write the result as JSON");
  ca->add_option("--csv", csv_out, "write the result (over a run: one row per snapshot) as CSV");
  auto* dp = analyze->add_subcommand("droplet-pressure", "virial pressure (Eq. 4.15) and radius of a droplet");
  dp->add_option("snapshot", snap, "VTU snapshot")->required()->check(CLI::ExistingFile);
  dp->add_option("--case", case_file, "case file (default: the run's case.toml)");
  dp->add_option("--core-fraction", fraction, "virial sphere radius as a fraction of R_eq (default 0.5)")
      ->check(range_check(0, 1, true, "in (0, 1] (the virial sphere lies inside the droplet)"));
  dp->add_option("--core-radius", core_radius, "virial sphere radius, m (overrides --core-fraction)")->check(kPositive);
  dp->add_option("--json", json_out, "write the result as JSON");
  dp->add_option("--csv", csv_out, "write the result as CSV");
  FrontCli fc;
  auto* fr = analyze->add_subcommand("front", "fluid-front tracking in a fracture over a run's snapshots (Eq. 5.24-5.27)");
  fr->add_option("run", fc.run, "run directory (or its snapshots.pvd)")->required()->check(CLI::ExistingPath);
  CLI::Option* fr_flow = fr->add_option(
      "--flow-axis", fc.flow, "flow direction: axis with sign (default: down an inclined fracture's plane, else -y)");
  fr->add_option("--width-axis", fc.width, "axis across the fracture width (default x)");
  // (10 000 sections are narrower than a particle in any run's width; 1e8 took minutes)
  fr->add_option("--sections", fc.sections, "number of sections across the width (default 20)")
      ->transform(count_check(1, 10000, "from 1 to 10000"));
  fr->add_option("--width-lo", fc.width_lo, "width range start, m (default: periodic domain, else particle extent)")
      ->check(kFinite);
  fr->add_option("--width-hi", fc.width_hi, "width range end, m")->check(kFinite);
  fr->add_option("--origin", fc.origin, "inlet coordinate along the flow axis, m (default: upstream end of the solid)")
      ->check(kFinite);
  fr->add_option("--plane", fc.plane, "arrival-plane coordinate along the flow axis, m (default: downstream end of the solid)")
      ->check(kFinite);
  fr->add_flag("--no-plane", fc.no_plane, "no arrival time");
  fr->add_option("--aperture", fc.aperture, "fracture aperture b, m (for v*, K_s)")->check(kNonNegative);
  fr->add_option("--Q", fc.Q, "injection rate, m^3/s (for q)")->check(kNonNegative);
  fr->add_option("--from", fc.t_from, "fit window start, s")->check(kFinite);
  fr->add_option("--to", fc.t_to, "fit window end, s")->check(kFinite);
  const CLI::Validator kParticleCount = count_check(1, 1000000000, "from 1 to 1e9");
  fr->add_option("--min-cluster", fc.min_cluster, "ignore clusters with fewer particles for the front (default 1)")
      ->transform(kParticleCount);
  fr->add_option("--link", fc.link, "cluster linking distance, m (default 1.5 dx)")->check(kNonNegative);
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
  sl->add_option("run", sc.run, "run directory (or its snapshots.pvd)")->required()->check(CLI::ExistingPath);
  sl->add_option("--direction", sc.direction, "downhill direction: axis (e.g. x, -y) or a,b,c (default: from gravity and the surface)");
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
  auto* ro_cmd = analyze->add_subcommand("roughness", "Hurst exponent of a surface in a particle file (spec §6)");
  ro_cmd->add_option("file", rc.file, "particle file (pfsph export: .csv, .xyz, LAMMPS .data)")->required()->check(CLI::ExistingFile);
  ro_cmd->add_option("--format", rc.format, "lammps, csv, xyz or auto (default: by extension)")
      ->check(CLI::IsMember({"auto", "lammps", "csv", "xyz"}));
  ro_cmd->add_option("--normal", rc.normal, "axis of the heights (default y)")->check(CLI::IsMember({"x", "y", "z"}));
  ro_cmd->add_option("--face", rc.face, "first: top of the lowest solid run per column (default); last: bottom of the highest")
      ->check(CLI::IsMember({"first", "last"}));
  ro_cmd->add_option("--type", rc.type, "only particles with this type label or name (e.g. rock)");
  ro_cmd->add_option("--dx", rc.dx, "lattice spacing, m (default: the smallest coordinate gap)")->check(kNonNegative);
  ro_cmd->add_flag("--no-periodic", rc.no_periodic, "the sample is not one period: Hann window");
  ro_cmd->add_option("--json", rc.json, "write the result as JSON");

  BandsCli bc;
  auto* vb = analyze->add_subcommand("velocity-bands", "fluid velocity in bands of distance from a plane (e.g. below an inflow source)");
  vb->add_option("snapshot", bc.snapshot, "VTU snapshot")->required()->check(CLI::ExistingFile);
  vb->add_option("--axis", bc.axis, "normal of the plane (default y)")->check(CLI::IsMember({"x", "y", "z"}));
  vb->add_option("--plane", bc.plane, "coordinate of the plane on that axis, m")->required()->check(kFinite);
  vb->add_option("--side", bc.side, "the bands lie below (default) or above the plane")->check(CLI::IsMember({"below", "above"}));
  vb->add_option("--edges", bc.edges, "band edges: distances from the plane, m, increasing (e.g. 0,1e-3,2e-3,5e-3,1e-2)")
      ->required()->delimiter(',')->expected(2, 1000)->check(kFinite);
  vb->add_option("--json", bc.json, "write the result as JSON");
  vb->add_option("--csv", bc.csv, "write the bands as CSV");

  InfiltrationCli ic;
  auto* inf = analyze->add_subcommand("infiltration", "matrix water, wetting front, water level, outflow and eta over a run (Ch. 6, Eq. 6.29)");
  inf->add_option("run", ic.run, "run directory (or its snapshots.pvd)")->required()->check(CLI::ExistingPath);
  inf->add_option("--axis", ic.axis, "depth axis into the matrix, with a sign (default: along gravity)");
  inf->add_option("--surface", ic.surface, "matrix surface coordinate on that axis, m (default: top face of the porous particles)")
      ->check(kFinite);
  inf->add_option("--wet", ic.wet, "effective saturation at or above which a porous particle is wetted (default 0.5)")
      ->check(range_check(0, 1, false, "from 0 to 1"));
  inf->add_option("--lateral-lo", ic.lat_lo, "plan extent start on the two other axes, m (default: periodic domain or matrix extent)")
      ->expected(2)->check(kFinite);
  inf->add_option("--lateral-hi", ic.lat_hi, "plan extent end, m")->expected(2)->check(kFinite);
  inf->add_option("--at", ic.at, "also report eta at this time, s")->check(kFinite);
  inf->add_option("--Q", ic.Q, "injection rate, m^3/s: eta from Q t instead of the sources' requested volume")->check(kNonNegative);
  inf->add_flag("--no-snapshots", ic.no_snapshots, "series.csv only (outflow, eta, arrival)");
  inf->add_option("--csv", ic.csv, "write the per-snapshot table as CSV");
  inf->add_option("--series-csv", ic.series_csv, "write outflow and eta per series row as CSV");
  inf->add_option("--json", ic.json, "write everything as JSON");

  HeadProfileCli hc;
  auto* hp = analyze->add_subcommand("head-profile", "pressure-head profile of the matrix by layer along the vertical, and the water table (Ch. 6.3.1, Fig. 6.3)");
  hp->add_option("run", hc.run, "run directory (or its snapshots.pvd)")->required()->check(CLI::ExistingPath);
  hp->add_option("--axis", hc.axis, "the up direction, with a sign (default: against gravity)");
  hp->add_option("--at", hc.at, "snapshot times, s (the nearest snapshot each; default: every snapshot)")->check(kFinite);
  hp->add_option("--csv", hc.csv, "write the layers of every snapshot as CSV");
  hp->add_option("--json", hc.json, "write everything as JSON");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; any misuse (missing file, unknown option) is bad input: 2.
    // Under mpirun every rank parses the same line: only the first prints.
    if (!Communicator::world().root()) return e.get_exit_code() == 0 ? 0 : 2;
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (const Communicator comm = Communicator::world(); comm.parallel() && !*run) {
    if (comm.root())
      std::fprintf(stderr, "pfsph: error: only `pfsph run` runs on several processes; run the "
                           "other commands without mpirun\n");
    return 2;
  }
  try {
    if (*run) {
      if (ro.case_path.empty() == ro.restart_dir.empty()) {
        if (Communicator::world().root())
          std::fprintf(stderr, "pfsph run: give either a case file or --restart DIR\n");
        return 2;
      }
      if (!max_wall.empty()) {
        ro.max_wall_seconds = parse_duration(max_wall);
        if (!(ro.max_wall_seconds > 0)) {
          if (Communicator::world().root())
            std::fprintf(stderr, "pfsph: error: --max-wall-time: expected a positive duration (seconds, or a "
                                 "number with s, min or h, e.g. 3600, 90min, 23.5h), got '%s'\n",
                         max_wall.c_str());
          return 2;
        }
      }
      return run_case(ro);
    }
    if (*check) return check_case(check_path, check_over, check_threads, check_ranks);
    if (*export_cmd) return export_case(eo);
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
    if (*dp) return analyze_droplet_pressure(snap, case_file, fraction, core_radius, json_out, csv_out);
  if (*fr) {
      fc.flow_given = fr_flow->count() > 0;
      return analyze_front(fc);
    }
    if (*sl) return analyze_sliding_cli(sc);
    if (*ro_cmd) return analyze_roughness_cli(rc);
    if (*inf) return analyze_infiltration_cli(ic);
    if (*hp) return analyze_head_profile_cli(hc);
    if (*vb) return analyze_velocity_bands(bc);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 2;
  }
  return 0;
}

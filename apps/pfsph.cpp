// pfsph command line: run, check, analyze.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/contact_angle.hpp"
#include "analysis/droplet_pressure.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/vtk.hpp"
#include "pfsph_version.hpp"
#include "sim/runner.hpp"

namespace fs = std::filesystem;
using namespace pfsph;

namespace {

// The case a snapshot belongs to: <run>/snapshots/snap_*.vtu -> <run>/case.toml + overrides.
CaseConfig case_of_snapshot(const std::string& snapshot, const std::string& case_override) {
  if (!case_override.empty()) return load_case(case_override);
  fs::path dir = fs::path(snapshot).parent_path();
  for (int up = 0; up < 2; ++up, dir = dir.parent_path()) {
    if (fs::exists(dir / "case.toml")) {
      std::vector<std::string> ov;
      std::ifstream f(dir / "overrides.txt");
      for (std::string line; std::getline(f, line);)
        if (!line.empty()) ov.push_back(line);
      return load_case((dir / "case.toml").string(), ov);
    }
  }
  throw std::runtime_error(fmt::format(
      "{}: cannot find the run's case.toml next to the snapshot or one folder up; pass --case FILE",
      snapshot));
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

void write_outputs(const nlohmann::json& j, const std::string& json_path, const std::string& csv_path) {
  if (!json_path.empty()) write_file_atomic(json_path, j.dump(2) + "\n");
  if (!csv_path.empty()) {
    std::string head, row;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!it->is_number() && !it->is_string()) continue;
      head += (head.empty() ? "" : ",") + it.key();
      row += (row.empty() ? "" : ",") + (it->is_string() ? it->get<std::string>() : fmt::format("{:.10g}", it->get<double>()));
    }
    write_file_atomic(csv_path, head + "\n" + row + "\n");
  }
}

int analyze_contact_angle(const std::string& snap_path, const std::string& case_path, double surface_y,
                          bool surface_given, const std::string& json, const std::string& csv) {
  const Snapshot s = read_vtu(snap_path);
  const CaseConfig cfg = case_of_snapshot(snap_path, case_path);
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
  const ContactAngle a = measure_contact_angle(fluid, o);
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
  write_outputs(j, json, csv);
  return 0;
}

int analyze_droplet_pressure(const std::string& snap_path, const std::string& case_path, double fraction,
                             double core_radius, const std::string& json, const std::string& csv) {
  const Snapshot s = read_vtu(snap_path);
  const CaseConfig cfg = case_of_snapshot(snap_path, case_path);
  DropletPressureOptions o;
  o.core_fraction = fraction;
  o.core_radius = core_radius;
  const DropletPressure d = measure_droplet_pressure(particles_of(s), cfg, o);
  std::printf("snapshot: %s (t = %.6g s)\n", snap_path.c_str(), s.time);
  std::printf("fluid particles: %zu, centre (%.6g, %.6g, %.6g) m\n", d.n_fluid, d.centre[0], d.centre[1], d.centre[2]);
  std::printf("R_eq (from the radius of gyration): %.5g m; volume-equivalent radius: %.5g m\n", d.R_eq, d.R_volume);
  std::printf("virial sphere r_v: %.5g m (%zu particles)\n", d.r_v, d.n_core);
  std::printf("P_virial (Eq. 4.15): %.2f Pa; mean EOS pressure: %.1f Pa; mean density %.1f kg/m^3\n",
              d.P_virial, d.P_eos_mean, d.rho_mean_core);
  std::printf("sigma = R_eq P/2 (single droplet): %.4g N/m\n", d.sigma_estimate);
  nlohmann::json j = {{"snapshot", snap_path}, {"time", s.time}, {"n_fluid", d.n_fluid},
                      {"R_eq", d.R_eq}, {"R_volume", d.R_volume}, {"r_v", d.r_v}, {"n_core", d.n_core},
                      {"P_virial", d.P_virial}, {"P_eos_mean", d.P_eos_mean},
                      {"rho_mean_core", d.rho_mean_core}, {"sigma_estimate", d.sigma_estimate}};
  write_outputs(j, json, csv);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pfsph — pairwise-force SPH for water in fractured and porous rock"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("pfsph ") + PFSPH_VERSION);

  RunOptions ro;
  auto* run = app.add_subcommand("run", "run a case file (or continue one with --restart DIR)");
  run->add_option("case", ro.case_path, "case file (TOML)")->check(CLI::ExistingFile);
  run->add_option("--out", ro.out_dir, "output directory (default out/<case name>)");
  run->add_option("--restart", ro.restart_dir, "continue the run in this output directory")
      ->check(CLI::ExistingDirectory);
  run->add_option("--threads", ro.threads, "OpenMP threads (default: all cores)")->check(CLI::NonNegativeNumber);
  run->add_option("--set", ro.overrides, "override a case key: key=value (repeatable)");
  run->add_flag("--force", ro.force, "overwrite an earlier run in the output directory");
  run->add_flag("--quiet", ro.quiet, "no progress output");

  std::string check_path;
  std::vector<std::string> check_over;
  int check_threads = 0;
  auto* check = app.add_subcommand("check", "validate a case file and estimate cost without running");
  check->add_option("case", check_path, "case file (TOML)")->required()->check(CLI::ExistingFile);
  check->add_option("--set", check_over, "override a case key: key=value (repeatable)");
  check->add_option("--threads", check_threads, "OpenMP threads for the timing");

  auto* analyze = app.add_subcommand("analyze", "measure what the dissertation's studies report");
  analyze->require_subcommand(1);
  std::string snap, case_file, json_out, csv_out;
  double surface_y = 0, fraction = 0.5, core_radius = 0;
  auto* ca = analyze->add_subcommand("contact-angle", "circle fits of a sessile droplet (Eq. 4.16)");
  ca->add_option("snapshot", snap, "VTU snapshot")->required()->check(CLI::ExistingFile);
  ca->add_option("--case", case_file, "case file (default: the run's case.toml)");
  auto* sy = ca->add_option("--surface-y", surface_y, "height of the solid surface, m (default: top of the solid)");
  ca->add_option("--json", json_out, "write the result as JSON");
  ca->add_option("--csv", csv_out, "write the result as CSV");
  auto* dp = analyze->add_subcommand("droplet-pressure", "virial pressure (Eq. 4.15) and radius of a droplet");
  dp->add_option("snapshot", snap, "VTU snapshot")->required()->check(CLI::ExistingFile);
  dp->add_option("--case", case_file, "case file (default: the run's case.toml)");
  dp->add_option("--core-fraction", fraction, "virial sphere radius as a fraction of R_eq (default 0.5)");
  dp->add_option("--core-radius", core_radius, "virial sphere radius, m (overrides --core-fraction)");
  dp->add_option("--json", json_out, "write the result as JSON");
  dp->add_option("--csv", csv_out, "write the result as CSV");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; any misuse (missing file, unknown option) is bad input: 2.
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*run) {
      if (ro.case_path.empty() == ro.restart_dir.empty()) {
        std::fprintf(stderr, "pfsph run: give either a case file or --restart DIR\n");
        return 2;
      }
      return run_case(ro);
    }
    if (*check) return check_case(check_path, check_over, check_threads);
    if (*ca) return analyze_contact_angle(snap, case_file, surface_y, sy->count() > 0, json_out, csv_out);
    if (*dp) return analyze_droplet_pressure(snap, case_file, fraction, core_radius, json_out, csv_out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 2;
  }
  return 0;
}

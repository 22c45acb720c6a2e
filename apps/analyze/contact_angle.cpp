// pfsph analyze contact-angle: circle fits of a sessile droplet (Eq. 4.16) in one snapshot, or over a run.
#include "analyze/commands.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "analysis/contact_angle.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "cli_checks.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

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
                         "plane y = surface_y, not against the inclined surface (a droplet on it rarely gives a "
                         "fit; for a sliding droplet's angles keep the surface horizontal and tilt gravity, as "
                         "validation/cases/droplet-sliding.toml does)",
                         b.name, b.surface.inclination_deg);
  return "";
}

// A failed fit's message with the surface height used and the option that sets it.
// (On an inclined surface no --surface-y helps: the note on it is added.)
std::runtime_error contact_angle_failure(const std::string& where, const std::exception& e, double surface_y,
                                         bool surface_given, const std::string& inclined) {
  return std::runtime_error(fmt::format(
      "{}: {} (surface y = {:.6g} m, {}; pass --surface-y Y for the surface the droplet sits on){}", where,
      e.what(), surface_y, surface_given ? "from --surface-y" : "the top of all solid particles' cells",
      inclined.empty() ? std::string() : "; " + inclined));
}

}  // namespace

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
  else if (top > -1e300) o.surface_y = lattice_zero(top + 0.5 * cfg.dx, cfg.dx);  // top of the solid's lattice cells
  else throw std::runtime_error(snap_path + ": no solid particles; pass --surface-y");
  contact_angle_frame(cfg, o);
  ContactAngle a;
  try {
    a = measure_contact_angle(fluid, o);
  } catch (const std::exception& e) {
    throw contact_angle_failure(snap_path, e, o.surface_y, surface_given, inclined_surface_warning(cfg));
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

// ---- analyze contact-angle over a run: the angle's history ------------------------------
// How the angle got where it is matters: the model's contact line pins (docs/validation.md,
// "Contact-angle hysteresis"), so a study of advancing/receding angles or of spreading needs
// theta(t) and the s_sf in force at each snapshot, not one snapshot.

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
      o.surface_y = lattice_zero(top + 0.5 * cfg.dx, cfg.dx);  // top of the solid's lattice cells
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
  std::size_t skipped = 0, not_touching = 0;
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
    // (a droplet not yet touching the surface: 180 deg on both planes, no base; listed, but
    // not an angle it takes on the surface, so not in the window's summary)
    if (!(a.base_radius_x > 0) && !(a.base_radius_z > 0)) {
      ++not_touching;
      continue;
    }
    wt.push_back(s.time);
    wtheta.push_back(a.theta_mean_deg);
  }
  if (wt.empty())
    throw std::runtime_error(fmt::format("{}: no snapshot in the window gave a contact angle{} (surface y = {:.6g} m, "
                                         "{}; pass --surface-y Y for the surface the droplet sits on){}",
                                         c.run,
                                         not_touching > 0 ? fmt::format(" ({} with the droplet not touching the "
                                                                        "surface, 180 deg)", not_touching)
                                                          : std::string(),
                                         o.surface_y,
                                         c.surface_given ? "from --surface-y" : "the top of all solid particles' cells",
                                         warning.empty() ? std::string() : "; " + warning));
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
  std::printf("surface y: %.6g m; %zu snapshots fitted on the surface, %zu before the droplet touched it "
              "(180 deg, not in the mean), %zu without a fit\n",
              o.surface_y, wt.size(), not_touching, skipped);
  std::printf("theta_mean over %.6g..%.6g s: %.2f deg (sd %.2f, drift %+.2f deg over the window)\n", wt.front(),
              wt.back(), ma, sd, drift);
  if (!c.csv.empty()) write_file_atomic(c.csv, table);
  if (!c.json.empty()) {
    nlohmann::json j = {{"run", run.dir},        {"surface_y", o.surface_y}, {"t_from", wt.front()},
                              {"t_to", wt.back()},     {"n_fitted", wt.size()},   {"n_not_touching", not_touching}, {"n_without_fit", skipped},
                              {"theta_mean_deg", ma},  {"theta_sd_deg", sd},      {"drift_deg", drift},
                              {"series", rows}};
    if (!warning.empty()) j["warning"] = warning;
    write_file_atomic(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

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

// Where the surface height came from, for the messages.
const char* surface_source(bool given) { return given ? "from --surface-y" : "the top of all solid particles' cells"; }

// The top of the solids' lattice cells under the droplet: the highest solid particle within its
// horizontal extent (minimum image on the periodic axes) + dx/2; NaN when none lies under it
// (a wall beside the droplet is not under it).
double solid_top_under(const Snapshot& s, const ContactAngleDroplet& d, const ContactAngleOptions& o) {
  double top = -INFINITY;
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    if (s.type[i] == 0) continue;
    bool under = true;
    for (int a : {0, 2}) {
      double dd = s.position[i][a] - d.centroid[a];
      if (o.periodic.L[a] > 0) dd -= o.periodic.L[a] * std::round(dd / o.periodic.L[a]);
      under = under && std::abs(dd) <= d.half_extent[a];
    }
    if (under) top = std::max(top, s.position[i].y);
  }
  return std::isfinite(top) ? lattice_zero(top + 0.5 * o.dx, o.dx) : NAN;
}

// Why a fit failed, in the user's terms: the plane lies above the droplet (its outline is fitted
// to the particles at least dx above the plane: there are none), or the measurement's reason.
struct FitFailure {
  std::string reason;
  bool plane_above = false;  // (the reason then names the surface and where it came from)
};
FitFailure fit_failure(const std::vector<Vec3>& fluid, const ContactAngleOptions& o, const std::exception& e,
                       bool given) {
  const ContactAngleDroplet d = contact_angle_droplet(fluid, o);
  if (d.n == 0 || !(d.top < o.surface_y + o.dx)) return {e.what(), false};
  const std::string plane = given ? fmt::format("--surface-y {:.6g} m", o.surface_y)
                                  : fmt::format("the surface y = {:.6g} m (the top of all solid particles' cells)",
                                                o.surface_y);
  return {fmt::format("{} lies {} (its top at y = {:.6g} m, its lowest point at y = {:.6g} m): the outline is fitted "
                      "to the droplet's particles at least dx ({:.4g} m) above the plane{}",
                      plane, d.top <= o.surface_y ? "above the droplet" : "less than dx below the droplet's top",
                      d.top, d.lowest, o.dx,
                      given ? "" : "; a solid higher than the droplet (a wall beside it) sets it: pass --surface-y Y "
                                   "for the surface the droplet sits on"),
          true};
}

// Why a fit of 180 deg with no base (the circles fitted to the outline miss the plane) is no
// contact angle: the droplet above the surface, or one just touching down (fluid resting on the
// plane: n_footprint particles less than 1.5 dx above it, or below it).
std::string not_touching_text(const ContactAngle& a, double surface_y) {
  if (a.n_footprint == 0)
    return fmt::format("its lowest point at y = {:.6g} m lies {:.4g} m above the surface y = {:.6g} m", a.lowest,
                       a.lowest - surface_y, surface_y);
  return fmt::format("its lowest point at y = {:.6g} m lies {:.4g} m {} the surface y = {:.6g} m, {} of its particles "
                     "less than 1.5 dx above it, but the circles fitted to its outline miss the plane: a droplet just "
                     "touching down",
                     a.lowest, std::abs(a.lowest - surface_y), a.lowest < surface_y ? "below" : "above", surface_y,
                     a.n_footprint);
}

// The single snapshot's warning for a fit of 180 deg with no base: the droplet above the surface
// (it does not touch it), or resting on it with the fitted circles missing the plane.
std::string not_touching_warning(const ContactAngle& a, double surface_y) {
  if (a.n_footprint == 0)
    return "the droplet does not touch the surface: theta 180 deg and no base (" + not_touching_text(a, surface_y) +
           "); a droplet before landing has no contact angle: take a later snapshot (contact-angle RUN_DIR gives "
           "theta over the run)";
  return fmt::format("the circles fitted to the droplet's outline do not reach the surface (theta 180 deg): a droplet "
                     "just touching down, no base yet (it rests on the surface y = {:.6g} m: {} of its particles lie "
                     "less than 1.5 dx above it, its lowest point at y = {:.6g} m); its angle is not yet a contact "
                     "angle: take a later snapshot (contact-angle RUN_DIR gives theta over the run)",
                     surface_y, a.n_footprint, a.lowest);
}

// A failed fit's message: why, the surface measured against (once), and --surface-y as advice
// only where it was not given (on an inclined surface no --surface-y helps: the note on it is added).
std::string failure_text(const FitFailure& f, double surface_y, bool given, const std::string& inclined) {
  std::string m = f.reason;
  if (!f.plane_above)
    m += fmt::format(" (surface y = {:.6g} m, {}{})", surface_y, surface_source(given),
                     given ? "" : "; pass --surface-y Y for the surface the droplet sits on");
  return m + (inclined.empty() ? std::string() : "; " + inclined);
}


// A droplet that fills the period along a horizontal axis (a ridge or film across the periodic
// domain): the plane along that axis is not fitted; empty otherwise.
std::string fills_period_text(const ContactAngle& a) {
  if (!a.fills_x && !a.fills_z) return "";
  const char axis = a.fills_x ? 'x' : 'z';
  return fmt::format("the droplet fills the periodic domain along {} (a ridge or film across it): it has no outline in "
                     "the {}y-plane, so theta_{} is not measured (null in the JSON, nan in the CSV) and theta_mean is "
                     "theta_{} alone, with no epsilon",
                     axis, axis, axis, a.fills_x ? 'z' : 'x');
}

// A length for the text, "n/a" where the plane was not fitted.
std::string num4(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "n/a"; }

// One plane's line of the one-snapshot text.
void print_plane(char axis, double theta, std::size_t n, double R, bool fills) {
  if (fills)
    say("theta_%c: n/a (the droplet fills the periodic %c: no %cy-plane outline)\n", axis, axis, axis);
  else
    say("theta_%c: %.2f deg (%cy-plane, %zu outline particles, R = %.4g m)\n", axis, theta, axis, n, R);
}

}  // namespace

int analyze_contact_angle(const std::string& snap_path, const std::string& case_path, double surface_y,
                          bool surface_given, const std::string& json, const std::string& csv) {
  check_outputs({{"--json", json}, {"--csv", csv}}, snapshot_inputs(snap_path, case_path));
  Snapshot s = read_snapshot(snap_path);
  const CaseConfig cfg = case_of_snapshot(snap_path, case_path, s.time);
  // (output.solids_every_snapshot = false: the surface from the run's first snapshot, as
  // the run mode takes it; the porous solids a later one keeps need not be the top. With
  // --surface-y, for the check of the plane against the solids under the droplet.)
  add_first_snapshot_solids(s, snap_path, cfg);
  std::vector<Vec3> fluid;
  double top = -1e300;
  std::size_t n_solid = 0;
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    if (s.type[i] == 0) {
      fluid.push_back(s.position[i]);
    } else {
      top = std::max(top, s.position[i].y);
      ++n_solid;
    }
  }
  if (fluid.empty())
    throw std::runtime_error(fmt::format("{}: no fluid particles ({} solid particles): no droplet to measure",
                                         snap_path, n_solid));
  ContactAngleOptions o;
  o.dx = cfg.dx;
  o.h = cfg.h;
  if (surface_given) o.surface_y = surface_y;
  else if (top > -1e300) o.surface_y = lattice_zero(top + 0.5 * cfg.dx, cfg.dx);  // top of the solid's lattice cells
  else throw std::runtime_error(snap_path + ": no solid particles to take the surface from; pass --surface-y Y");
  contact_angle_frame(cfg, o);
  const std::string inclined = inclined_surface_warning(cfg);
  ContactAngle a;
  try {
    a = measure_contact_angle(fluid, o);
  } catch (const std::exception& e) {
    throw std::runtime_error(snap_path + ": " +
                             failure_text(fit_failure(fluid, o, e, surface_given), o.surface_y, surface_given, inclined));
  }
  Warnings warnings;
  warnings.add(missing_time_warning(s, snap_path));
  warnings.add(inclined);
  warnings.add(fills_period_text(a));
  // A given plane far (more than 3 h) from the solids under the droplet, or, without solids under
  // it, far below its lowest point: not the surface the droplet sits on.
  if (surface_given) {
    const ContactAngleDroplet d = contact_angle_droplet(fluid, o);
    const double under = solid_top_under(s, d, o), tol = 3 * cfg.h;
    if (std::isfinite(under) && std::abs(o.surface_y - under) > tol)
      warnings.add(fmt::format(
          "--surface-y {:.6g} m lies {:.4g} m {} the top of the solids under the droplet (y = {:.6g} m; the "
          "droplet's lowest point is at y = {:.6g} m), more than 3 h ({:.4g} m) from it: the angle is measured "
          "against a plane the droplet does not sit on; leave --surface-y out for the solids' top, or give the "
          "height of the surface under the droplet",
          o.surface_y, std::abs(o.surface_y - under), o.surface_y < under ? "below" : "above", under, d.lowest,
          tol));
    else if (!std::isfinite(under) && o.surface_y < d.lowest - tol)
      warnings.add(fmt::format(
          "--surface-y {:.6g} m lies {:.4g} m below the droplet's lowest point (y = {:.6g} m), more than 3 h "
          "({:.4g} m), and no solid lies under the droplet: the angle is measured against a plane the droplet "
          "does not reach",
          o.surface_y, d.lowest - o.surface_y, d.lowest, tol));
  }
  // (as over a run: a droplet not yet touching the plane gives 180 deg and no base)
  if (!(a.base_radius_x > 0) && !(a.base_radius_z > 0)) warnings.add(not_touching_warning(a, o.surface_y));
  else warnings.add(fit_reliability_warning(a, o));  // (a thin or coarse droplet: few outline particles, a base off)
  say("snapshot: %s (t = %.6g s)\n", snap_path.c_str(), s.time);
  say("surface y: %.6g m\n", o.surface_y);
  print_plane('x', a.theta_x_deg, a.n_surface_x, a.fit_x.R, a.fills_x);
  print_plane('z', a.theta_z_deg, a.n_surface_z, a.fit_z.R, a.fills_z);
  if (a.fills_x || a.fills_z)
    say("theta_mean: %.2f deg (theta_%c alone), epsilon: n/a\n", a.theta_mean_deg, a.fills_x ? 'z' : 'x');
  else
    say("theta_mean: %.2f deg, epsilon: %.2f deg\n", a.theta_mean_deg, a.epsilon_deg);
  say("base radius: x %s m, z %s m (the fitted circles at the surface); footprint radius: x %s m, z %s m "
              "(the fluid within 1.5 dx of it); height %.4g m\n",
              num4(a.base_radius_x).c_str(), num4(a.base_radius_z).c_str(), num4(a.footprint_radius_x).c_str(),
              num4(a.footprint_radius_z).c_str(), a.height);
  // (a plane not fitted: its NaN numbers are null in the JSON, nan in the CSV)
  nlohmann::json j = {{"snapshot", snap_path}, {"time", s.time},  {"surface_y", o.surface_y},
                      {"theta_x_deg", a.theta_x_deg}, {"theta_z_deg", a.theta_z_deg},
                      {"theta_mean_deg", a.theta_mean_deg}, {"epsilon_deg", a.epsilon_deg},
                      {"R_x", a.fit_x.R}, {"R_z", a.fit_z.R}, {"base_radius_x", a.base_radius_x},
                      {"base_radius_z", a.base_radius_z}, {"footprint_radius_x", a.footprint_radius_x},
                      {"footprint_radius_z", a.footprint_radius_z}, {"height", a.height},
                      {"n_outline_x", a.n_surface_x}, {"n_outline_z", a.n_surface_z}};
  warnings.into(j);
  // (the CSV in the order of docs/analysis.md, "One snapshot")
  write_outputs(j, json, csv,
                {"snapshot", "time", "surface_y", "theta_x_deg", "theta_z_deg", "theta_mean_deg", "epsilon_deg", "R_x",
                 "R_z", "base_radius_x", "base_radius_z", "footprint_radius_x", "footprint_radius_z", "height",
                 "n_outline_x", "n_outline_z"});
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
  // The run's times, for the messages: a window that holds none of its snapshots is an error
  // naming the window and them (not a failed fit).
  const double t_last = run.snapshots.back().first;
  const std::string run_times = run_times_text(run);
  require_snapshots_in_window(run, c.run, c.t_from, c.t_to);
  std::size_t in_window = 0;
  for (const auto& ts : run.snapshots) in_window += ts.first >= c.t_from && ts.first <= c.t_to;
  // (the s_sf of each snapshot: the case at its time, after a restart's --set or before it)
  RunCases cases(run.snapshots[0].second, c.case_path);
  const CaseConfig cfg = cases.at(run.snapshots[0].first);
  ContactAngleOptions o;
  o.dx = cfg.dx;
  o.h = cfg.h;
  contact_angle_frame(cfg, o);
  const std::string warning = inclined_surface_warning(cfg);
  Warnings warnings;
  warnings.add(warning);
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
  for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
    if (surface_known || run.snapshots[k].first >= c.t_from) break;
    surface_of(read_listed_snapshot(run, k));
  }

  std::string head = "time,theta_x_deg,theta_z_deg,theta_mean_deg,epsilon_deg,base_radius_x,base_radius_z,"
                     "footprint_radius_x,footprint_radius_z,height";
  for (const SolidMaterial& m : cfg.materials) head += ",s_sf_" + m.name;
  head += ",unreliable";  // (1: the fit is unreliable, as the single-snapshot warning says)
  head += ",touching";    // (0: the droplet does not touch the surface, 180 deg: not landed, not in the mean)
  say("run: %s (%zu snapshots)\n", run.dir.c_str(), run.snapshots.size());
  say("%10s %9s %9s %10s %8s %11s %11s", "t_s", "theta_x", "theta_z", "theta_mean", "epsilon", "base_r_m",
              "height_m");
  for (const SolidMaterial& m : cfg.materials) say(" %14s", ("s_sf_" + m.name).c_str());
  say(" fit\n");  // (ok, unreliable, or - for a droplet not touching the plane: not judged)
  std::string table = head + "\n";
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> wt, wtheta;  // the window's times and mean angles
  std::size_t skipped = 0, not_touching = 0, no_fluid = 0;
  std::size_t unreliable = 0;      // (fitted snapshots whose fit looks unreliable: kept in the mean, counted)
  std::string unreliable_last;     // (the last one's warning)
  double unreliable_last_t = NAN;
  std::size_t fills_count = 0;  // (snapshots with the droplet filling the period along x or z)
  std::string fills_first;      // (the first one's warning)
  double w_first = NAN, w_last = NAN;  // the window's snapshot times
  FitFailure last_failure;              // (the last snapshot without a fit)
  double last_failure_t = NAN;
  ContactAngle last_above;              // (the last one with the droplet not touching)
  double last_above_t = NAN;
  for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
    const auto& [t_listed, path] = run.snapshots[k];
    if (t_listed < c.t_from || t_listed > c.t_to) continue;
    const Snapshot s = read_listed_snapshot(run, k);
    if (!std::isfinite(w_first)) w_first = s.time;
    w_last = s.time;
    // (before the fluid check: an inflow-fed run's first snapshot holds the solids, the only
    // ones with solids_every_snapshot = false, and no fluid yet)
    if (!surface_known) surface_of(s);
    std::vector<Vec3> fluid;
    for (std::size_t i = 0; i < s.position.size(); ++i)
      if (s.type[i] == 0) fluid.push_back(s.position[i]);
    if (fluid.empty()) {  // (a run out of fluid, or before its droplet came in: no fit, and no plane to blame)
      ++skipped;
      ++no_fluid;
      say("%10.6g (no fluid particles)\n", s.time);
      continue;
    }
    if (!surface_known)
      throw std::runtime_error(path + ": no solid particles in the run's first snapshots to take the surface from; "
                               "pass --surface-y Y");
    ContactAngle a;
    try {
      a = measure_contact_angle(fluid, o);
    } catch (const std::exception& e) {  // e.g. no outline above the plane
      ++skipped;
      last_failure = fit_failure(fluid, o, e, c.surface_given);
      last_failure_t = s.time;
      say("%10.6g (no fit: %s)\n", s.time, last_failure.reason.c_str());
      continue;
    }
    // (a plane not fitted, the droplet filling the period along its axis: NaN there, the other plane's alone)
    const double base = a.fills_x ? a.base_radius_z : a.fills_z ? a.base_radius_x : 0.5 * (a.base_radius_x + a.base_radius_z);
    if (a.fills_x || a.fills_z) {
      if (fills_count++ == 0) fills_first = fills_period_text(a);
    }
    say("%10.6g %9.2f %9.2f %10.2f %8.2f %11.5g %11.5g", s.time, a.theta_x_deg, a.theta_z_deg,
                a.theta_mean_deg, a.epsilon_deg, base, a.height);
    std::string line = fmt::format("{},{},{},{},{},{},{},{},{},{}", num(s.time), num(a.theta_x_deg),
                                   num(a.theta_z_deg), num(a.theta_mean_deg), num(a.epsilon_deg),
                                   num(a.base_radius_x), num(a.base_radius_z), num(a.footprint_radius_x),
                                   num(a.footprint_radius_z), num(a.height));
    nlohmann::json row = {{"time", s.time}, {"theta_x_deg", a.theta_x_deg}, {"theta_z_deg", a.theta_z_deg},
                          {"theta_mean_deg", a.theta_mean_deg}, {"epsilon_deg", a.epsilon_deg},
                          {"base_radius_x", a.base_radius_x}, {"base_radius_z", a.base_radius_z},
                          {"footprint_radius_x", a.footprint_radius_x},
                          {"footprint_radius_z", a.footprint_radius_z}, {"height", a.height}};
    // (a droplet not yet touching the surface: 180 deg on both planes, no base; listed, but
    // not an angle it takes on the surface, so neither judged nor in the window's summary)
    const bool touching = a.base_radius_x > 0 || a.base_radius_z > 0;
    const std::string doubt = touching ? fit_reliability_warning(a, o) : std::string();
    const CaseConfig& now = cases.at(s.time);
    for (const SolidMaterial& m : now.materials) {  // (overrides cannot add or remove materials)
      const double v = m.s_sf_schedule.empty() ? m.s_sf : piecewise_linear(m.s_sf_schedule, s.time);
      say(" %14.5g", v);
      line += "," + num(v);
      row["s_sf_" + m.name] = v;
    }
    say(" %s\n", !touching ? "-" : doubt.empty() ? "ok" : "unreliable");
    line += doubt.empty() ? ",0" : ",1";
    line += touching ? ",1" : ",0";
    row["unreliable"] = !doubt.empty();
    row["touching"] = touching;
    table += line + "\n";
    rows.push_back(row);
    if (!touching) {
      ++not_touching;
      last_above = a;
      last_above_t = s.time;
      continue;
    }
    if (!doubt.empty()) {
      ++unreliable;
      unreliable_last = doubt;
      unreliable_last_t = s.time;
    }
    wt.push_back(s.time);
    wtheta.push_back(a.theta_mean_deg);
  }
  if (fills_count > 0)
    warnings.add(fills_count > 1 ? fmt::format("{} (at the first of {} snapshots that gave it)", fills_first, fills_count)
                                 : fills_first);
  if (wt.empty()) {
    const std::string window_times =
        in_window == 1 ? fmt::format("t = {:.6g} s", w_first) : fmt::format("t = {:.6g} .. {:.6g} s", w_first, w_last);
    const std::string window = fmt::format("the window's {} snapshot{} ({})", in_window, in_window == 1 ? "" : "s",
                                           window_times);
    if (no_fluid == in_window)
      throw std::runtime_error(fmt::format("{}: no fluid particles in {}: no droplet to measure", c.run, window));
    const std::string without_fluid =
        no_fluid > 0 ? fmt::format("; {} without fluid particles", no_fluid) : std::string();
    if (skipped == no_fluid)  // (all the others: the droplet above the plane, before landing)
      throw std::runtime_error(fmt::format(
          "{}: the droplet does not touch the surface (y = {:.6g} m, {}) in {} (theta 180 deg, no base{}; the last, "
          "at t = {:.6g} s: {}): {}{}",
          c.run, o.surface_y, surface_source(c.surface_given), window, without_fluid, last_above_t,
          not_touching_text(last_above, o.surface_y), run_times,
          std::isfinite(c.t_to) && c.t_to < t_last ? "; a later --to takes the snapshots after landing"
          : w_last >= t_last                        ? "; it had not landed by the run's end"
                                                    : ""));
    throw std::runtime_error(fmt::format(
        "{}: no snapshot in {} gave a contact angle ({} without a fit{}{}); the last, at t = {:.6g} s: {}", c.run,
        window, skipped - no_fluid, without_fluid,
        not_touching > 0 ? fmt::format("; {} with the droplet not touching the surface, 180 deg", not_touching)
                         : std::string(),
        last_failure_t, failure_text(last_failure, o.surface_y, c.surface_given, warning)));
  }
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
  say("surface y: %.6g m; %zu snapshots fitted on the surface, %zu before the droplet touched it "
              "(180 deg, not in the mean), %zu without a fit\n",
              o.surface_y, wt.size(), not_touching, skipped);
  say("theta_mean over %.6g..%.6g s: %.2f deg (sd %.2f, drift %+.2f deg over the window)\n", wt.front(),
              wt.back(), ma, sd, drift);
  if (unreliable > 0) {
    say("%zu of the %zu fitted snapshots have an unreliable fit (kept in the mean)\n", unreliable, wt.size());
    warnings.add(fmt::format("{} of the {} snapshots in the mean have an unreliable fit (kept in the mean; the last, at "
                             "t = {:.6g} s: {})",
                             unreliable, wt.size(), unreliable_last_t, unreliable_last));
  }
  if (!c.csv.empty()) write_output(c.csv, table);
  if (!c.json.empty()) {
    nlohmann::json j = {{"run", run.dir},        {"surface_y", o.surface_y}, {"t_from", wt.front()},
                              {"t_to", wt.back()},     {"n_fitted", wt.size()},   {"n_not_touching", not_touching}, {"n_without_fit", skipped},
                              {"n_unreliable", unreliable},
                              {"theta_mean_deg", ma},  {"theta_sd_deg", sd},      {"drift_deg", drift},
                              {"series", rows}};
    warnings.into(j);
    write_output(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

// pfsph analyze front: fluid-front tracking in a fracture over a run's snapshots (Eq. 5.24-5.27).
#include "analyze/commands.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "analysis/front_tracking.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "cli_checks.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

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

}  // namespace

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
  // (the defaults are a fracture's: its walls' upstream end; elsewhere, say what was taken)
  if (fractures.empty() && !std::isfinite(c.origin))
    std::fprintf(stderr,
                 "pfsph: warning: the run has no fracture body: the inlet is taken at the upstream-most %s "
                 "(%s = %.6g m); pass --origin (and --plane) for the inlet and outlet you mean\n",
                 solids ? "solid particle" : "fluid particle", coord_name.c_str(), origin);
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

}  // namespace pfsph::cli

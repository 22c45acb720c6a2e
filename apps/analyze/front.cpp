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
#include "io/series_csv.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

// The run's fracture bodies (run.json case.body[] of shape "fracture"): their frames.
struct FractureFrame {
  std::string name;
  double inclination_deg = 0;
  Vec3 origin;
  double aperture = NAN;  // b, m (NaN: not in run.json)
  // v, up the fracture plane (docs/case-format.md, [body.fracture]): v = e_v . (r - origin).
  Vec3 e_v() const {
    const double a = inclination_deg * M_PI / 180;
    return {0, std::cos(a), -std::sin(a) + 0.0};  // (+ 0.0: no -0 at 0 deg)
  }
  // w, the walls' normal (across the aperture): w = e_w . (r - origin).
  Vec3 e_w() const {
    const double a = inclination_deg * M_PI / 180;
    return {0, std::sin(a), std::cos(a)};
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
    if (f.contains("aperture")) {
      if (!f["aperture"].is_number() || !(f["aperture"].get<double>() > 0))
        bad_key(r, "body.fracture.aperture", "a number > 0");
      fr.aperture = f["aperture"].get<double>();
    }
    v.push_back(fr);
  }
  return v;
}

// The run's inflows (run.json case.inflow[]): their boxes, `within` and Q schedules.
struct InflowBox {
  std::string name, within;
  Vec3 lo, hi;
  std::vector<std::pair<double, double>> schedule;  // (t, Q); a constant Q is one point
};
std::vector<InflowBox> case_inflows(const RunSeries& r) {
  std::vector<InflowBox> v;
  const nlohmann::json inflows = r.cas.is_object() ? r.cas.value("inflow", nlohmann::json()) : nullptr;
  for (const auto& in : inflows.is_array() ? inflows : nlohmann::json::array()) {
    InflowBox b;
    bool ok_lo = false, ok_hi = false;
    b.lo = in.is_object() ? vec3_of(in.value("lo", nlohmann::json()), ok_lo) : Vec3{};
    b.hi = in.is_object() ? vec3_of(in.value("hi", nlohmann::json()), ok_hi) : Vec3{};
    if (!ok_lo || !ok_hi) bad_key(r, "inflow.lo/hi", "arrays of three numbers");
    const nlohmann::json name = in.value("name", nlohmann::json("")), within = in.value("within", nlohmann::json(""));
    b.name = name.is_string() ? name.get<std::string>() : "";
    b.within = within.is_string() ? within.get<std::string>() : "";
    const nlohmann::json sched = in.value("schedule", nlohmann::json::array());
    if (!sched.is_array()) bad_key(r, "inflow.schedule", "an array of [time, Q] points");
    for (const auto& pt : sched) {
      if (!pt.is_array() || pt.size() != 2 || !pt[0].is_number() || !pt[1].is_number())
        bad_key(r, "inflow.schedule", "an array of [time, Q] points");
      b.schedule.emplace_back(pt[0].get<double>(), pt[1].get<double>());
    }
    v.push_back(b);
  }
  return v;
}

// The run's sinks (run.json case.outflow[]): a box, or the half-space beyond a plane.
struct Sink {
  std::string name, shape;
  Vec3 lo, hi;           // box
  int axis = 1;          // plane
  double position = 0;
  bool below = true;
  // Whether r lies in the region or on its boundary (within tol).
  bool holds(const Vec3& r, double tol) const {
    if (shape == "plane") return below ? r[axis] <= position + tol : r[axis] >= position - tol;
    for (int a = 0; a < 3; ++a)
      if (!(r[a] >= lo[a] - tol && r[a] <= hi[a] + tol)) return false;
    return true;
  }
};
std::vector<Sink> case_sinks(const RunSeries& r) {
  std::vector<Sink> v;
  const nlohmann::json outflows = r.cas.is_object() ? r.cas.value("outflow", nlohmann::json()) : nullptr;
  for (const auto& out : outflows.is_array() ? outflows : nlohmann::json::array()) {
    if (!out.is_object()) bad_key(r, "outflow", "an array of objects");
    Sink s;
    const nlohmann::json name = out.value("name", nlohmann::json("")), shape = out.value("shape", nlohmann::json("box"));
    s.name = name.is_string() ? name.get<std::string>() : "";
    s.shape = shape.is_string() ? shape.get<std::string>() : "";
    if (s.shape == "plane") {
      const nlohmann::json axis = out.value("axis", nlohmann::json()), pos = out.value("position", nlohmann::json()),
                           side = out.value("side", nlohmann::json());
      if (!(axis == "x" || axis == "y" || axis == "z")) bad_key(r, "outflow.axis", "\"x\", \"y\" or \"z\"");
      if (!pos.is_number()) bad_key(r, "outflow.position", "a number");
      if (!(side == "below" || side == "above")) bad_key(r, "outflow.side", "\"below\" or \"above\"");
      s.axis = axis.get<std::string>()[0] - 'x';
      s.position = pos.get<double>();
      s.below = side == "below";
    } else if (s.shape == "box") {
      bool ok_lo = false, ok_hi = false;
      s.lo = vec3_of(out.value("lo", nlohmann::json()), ok_lo);
      s.hi = vec3_of(out.value("hi", nlohmann::json()), ok_hi);
      if (!ok_lo || !ok_hi) bad_key(r, "outflow.lo/hi", "arrays of three numbers");
    } else {
      bad_key(r, "outflow.shape", "\"box\" or \"plane\"");
    }
    v.push_back(s);
  }
  return v;
}

}  // namespace

int analyze_front(const FrontCli& c) {
  check_window(c.t_from, c.t_to);
  const RunSeries run = load_run_series(c.run);
  check_outputs({{"--csv", c.csv}, {"--json", c.json}, {"--fronts-csv", c.fronts_csv}, {"--tips-csv", c.tips_csv}},
                run.inputs());
  // The window's snapshots (v_sec is a fit over them: two at least), said against the run's
  // snapshot times before any snapshot is read.
  require_snapshots_in_window(run, c.run, c.t_from, c.t_to);
  {
    std::vector<double> in_window;
    for (const auto& ts : run.snapshots)
      if (ts.first >= c.t_from && ts.first <= c.t_to) in_window.push_back(ts.first);
    if (in_window.size() < 2) {
      std::string window;
      if (std::isfinite(c.t_from)) window = fmt::format("--from {:.6g} s", c.t_from);
      if (std::isfinite(c.t_to)) window += fmt::format("{}--to {:.6g} s", window.empty() ? "" : " ", c.t_to);
      throw std::runtime_error(fmt::format("{}: {} 1 snapshot (t = {:.6g} s), and the section velocities are fits "
                                           "over two or more: {}",
                                           c.run, window.empty() ? "the run holds" : "the window (" + window + ") holds",
                                           in_window[0], run_times_text(run)));
    }
  }
  FrontOptions o;
  o.flow = axis_direction_option("--flow-axis", c.flow);
  o.width_axis = axis_option("--width-axis", c.width);
  o.sections = c.sections;
  o.t_from = c.t_from;
  o.t_to = c.t_to;
  o.front_from = c.front_from;
  o.front_to = c.front_to;
  const bool by_front = std::isfinite(c.front_from) || std::isfinite(c.front_to);
  if (std::isfinite(c.front_from) && std::isfinite(c.front_to) && !(c.front_from < c.front_to))
    throw std::runtime_error(fmt::format("--from-front {:g} is not before --to-front {:g}: expected --from-front < "
                                         "--to-front (fractions of the way to the arrival plane)",
                                         c.front_from, c.front_to));
  if (by_front && c.no_plane)
    throw std::runtime_error("--from-front/--to-front choose the fit window by the front's share of the way to the "
                             "arrival plane, and --no-plane leaves it out: drop --no-plane (the plane defaults to "
                             "the walls' downstream end), or pass --plane");
  o.min_cluster = c.min_cluster;
  o.tip_min_particles = c.tip_min;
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
  // The axes against the fracture's frame: a coordinate axis along the walls' normal runs
  // across the aperture, not along the fracture (its sections would cut the gap into slices).
  if (frac) {
    const Vec3 n = frac->e_w();
    const std::string b_text = std::isfinite(frac->aperture) ? fmt::format(", b = {:g} m,", frac->aperture) : "";
    const std::string walls = fmt::format("fracture '{}' (inclination_deg = {:g}) has its walls normal to {}: its "
                                          "aperture{} lies along {}",
                                          frac->name, frac->inclination_deg, "xyz"[o.width_axis], b_text,
                                          "xyz"[o.width_axis]);
    if (std::abs(n[o.width_axis]) > 1 - 1e-9)
      throw std::runtime_error(fmt::format(
          "--width-axis {}: {}, so the sections would cut across the aperture instead of the fracture's width; "
          "expected an axis in the fracture's plane: leave --width-axis out (x, the fracture's width)",
          c.width, walls));
    if (c.flow_given && std::abs(n[o.flow.axis]) > 1 - 1e-9) {
      const std::string w2 = fmt::format("fracture '{}' (inclination_deg = {:g}) has its walls normal to {}: its "
                                         "aperture{} lies along {}",
                                         frac->name, frac->inclination_deg, "xyz"[o.flow.axis], b_text,
                                         "xyz"[o.flow.axis]);
      throw std::runtime_error(fmt::format(
          "--flow-axis {}: {}, so the flow would run across the aperture, not along the fracture; expected a "
          "direction in the fracture's plane: {}",
          c.flow, w2,
          frac->inclination_deg == 0 ? "--flow-axis -y (down its length), or leave --flow-axis out"
                                     : "leave --flow-axis out to follow its plane downhill"));
    }
  }
  const bool along_plane = !c.flow_given && frac && frac->inclination_deg != 0;
  if (!along_plane && o.flow.axis == o.width_axis)
    throw std::runtime_error(fmt::format(
        "--width-axis {} is the flow axis ({}): the width axis must differ from the flow axis; pass a --width-axis "
        "across the fracture's width ({}), or another --flow-axis",
        c.width,
        c.flow_given ? "--flow-axis " + c.flow : std::string("-y, the default without --flow-axis"),
        frac ? "x" : o.width_axis == 0 ? "y or z" : o.width_axis == 1 ? "x or z" : "x or y"));
  if (along_plane && std::abs(frac->e_v()[o.width_axis]) > 1e-9)
    throw std::runtime_error(fmt::format(
        "--width-axis {}: the front runs down the plane of fracture '{}' (inclination_deg = {:g}, along "
        "(0, {:.4g}, {:.4g})), which is not perpendicular to {}: leave --width-axis out (x, the fracture's "
        "width), or pass --flow-axis",
        c.width, frac->name, frac->inclination_deg, frac->e_v().y, frac->e_v().z, "xyz"[o.width_axis]));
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
  // the direction of flow (+ 0.0: no -0 components, "(-1, 0, 0)" not "(-1, -0, -0)")
  const Vec3 e_flow = o.flow.sign * a_unit + Vec3{0.0, 0.0, 0.0};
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
  Warnings warnings;  // (on stderr as they arise, and in the JSON's `warning`)
  // Positions along a coordinate axis of an inclined fracture: cos phi of those along its plane.
  if (c.flow_given && frac && frac->inclination_deg != 0) {
    const double along = std::abs(dot(a_unit, frac->e_v()));
    if (along < 1 - 1e-9)
      warnings.add(fmt::format(
          "fracture '{}' is inclined (inclination_deg = {:g}) but the front is measured along --flow-axis {}: "
          "positions, velocities and tip lengths are their components along {} ({:.4g} of those along the "
          "fracture's plane); leave --flow-axis out to measure down the plane",
          frac->name, frac->inclination_deg, c.flow, c.flow, along));
    // (a width axis partly across the aperture: the sections are slanted slices of the gap)
    if (const double across = std::abs(frac->e_w()[o.width_axis]); across > 1e-9)
      warnings.add(fmt::format("--width-axis {} is not in the plane of fracture '{}' (inclination_deg = {:g}): it runs "
                       "{:.4g} across the aperture (the walls' normal), so the sections slice the gap obliquely; "
                       "--width-axis x is the fracture's width",
                       c.width, frac->name, frac->inclination_deg, across));
  }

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
  const Snapshot first = read_listed_snapshot(run, 0);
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
  origin += 0.0;  // (no -0)
  const std::string origin_from = std::isfinite(c.origin) ? "--origin"
                                  : solids ? "the walls' upstream end, the upstream-most solid particle"
                                           : "the upstream-most fluid particle";
  // (the defaults are a fracture's: its walls' upstream end; elsewhere, say what was taken)
  if (fractures.empty() && !std::isfinite(c.origin))
    warnings.add(fmt::format("the run has no fracture body: the inlet is taken at the upstream-most {} ({} = {:.6g} m); "
                     "pass --origin (and --plane) for the inlet and outlet you mean",
                     solids ? "solid particle" : "fluid particle", coord_name, origin + 0.0));
  if (!c.no_plane) plane = std::isfinite(c.plane) ? c.plane : (solids ? o.flow.sign * down : NAN);
  plane += 0.0;
  o.origin = origin + off;
  o.plane = plane + off;
  if (by_front && !std::isfinite(plane))
    throw std::runtime_error(fmt::format("{}: --from-front/--to-front need the arrival plane, and the first snapshot "
                                         "has no solid particles to take its default (the walls' downstream end) "
                                         "from: pass --plane",
                                         run.snapshots[0].second));
  // The run's inflow boxes: water joined to a source is not a detached fingertip.
  const std::vector<InflowBox> inflows = case_inflows(run);
  for (const InflowBox& in : inflows) o.sources.push_back({in.lo, in.hi});
  // Distance from the inlet along the flow of a point.
  auto s_of = [&](const Vec3& r) { return o.flow.sign * (coord(r) - origin); };

  // The inlet (docs/analysis.md, "Arrival"): by default the walls' upstream end, not the source.
  // A source inside the fracture feeds water below that: say where, and how to measure from it.
  std::string inlet_note;
  double inflow_face = NAN;  // its downstream face, along the flow coordinate
  if (!std::isfinite(c.origin) && solids)
    for (const InflowBox& in : inflows) {
      double smin = INFINITY, smax = -INFINITY;
      for (int k = 0; k < 8; ++k) {
        const Vec3 r{(k & 1 ? in.hi : in.lo).x, (k & 2 ? in.hi : in.lo).y, (k & 4 ? in.hi : in.lo).z};
        smin = std::min(smin, s_of(r)), smax = std::max(smax, s_of(r));
      }
      bool within = false;
      for (const FractureFrame& f : fractures) within = within || (!in.within.empty() && in.within == f.name);
      const double walls_len = down - up;
      if (!(smax > 1e-9 * o.dx) || !(within || smin < walls_len)) continue;
      inflow_face = origin + o.flow.sign * smax + 0.0;
      inlet_note = fmt::format(
          "inflow '{}'{} feeds from {} = {:.6g} .. {:.6g} m: its downstream face, {} = {:.6g} m, lies {:.6g} m "
          "downstream of the inlet; --origin {:.6g} measures from it",
          in.name, within ? " (within '" + in.within + "')" : "", coord_name,
          std::min(origin + o.flow.sign * smin, inflow_face) + 0.0,
          std::max(origin + o.flow.sign * smin, inflow_face) + 0.0,
          coord_name, inflow_face, smax, inflow_face);
      break;
    }

  // The fracture numbers' inputs: b, given or the run's one fracture's; Q, given or the run's
  // one inflow's constant rate (or its Q schedule's mean over the fit window, below).
  std::string b_from, Q_from, q_note;
  std::string schedule_inflow;  // the run's one inflow, whose Q varies in time (q from its mean over the window)
  std::string rate_change;      // how a restart's --set changed that inflow's Q within the window ("": none)
  if (std::isfinite(c.aperture)) {
    o.aperture = c.aperture;
    b_from = "--aperture";
    std::string list;
    bool near = fractures.empty();
    for (const FractureFrame& f : fractures) {
      if (!std::isfinite(f.aperture)) {
        near = true;
        continue;
      }
      near = near || (c.aperture <= 2 * f.aperture && c.aperture >= 0.5 * f.aperture);
      list += fmt::format("{}'{}' b = {:g} m", list.empty() ? "" : ", ", f.name, f.aperture);
    }
    if (!near)
      warnings.add(fmt::format("--aperture {:g} m differs by more than a factor of 2 from the aperture of the run's "
                       "fracture ({}, run.json): --aperture is in m (leave it out to take the fracture's)",
                       c.aperture, list));
  } else if (fractures.size() == 1 && std::isfinite(fractures[0].aperture)) {
    o.aperture = fractures[0].aperture;
    b_from = fmt::format("fracture '{}' in run.json", fractures[0].name);
  }

  // d of q = Q/(b d) (Eq. 5.26): the width the source feeds, the run's one inflow box's
  // extent across the width clipped to the fracture's (the default width range), not the
  // range analysed: a --width-lo/--width-hi over half the width is fed the whole Q only
  // over the half of it. Without one inflow box (none, or several with --Q): the width range.
  double d_q = o.width_hi - o.width_lo;
  std::string d_from = "the width range";
  if (inflows.size() == 1) {
    const InflowBox& in = inflows[0];
    const double lo = std::max(std::min(in.lo[o.width_axis], in.hi[o.width_axis]), wlo);
    const double hi = std::min(std::max(in.lo[o.width_axis], in.hi[o.width_axis]), whi);
    if (hi > lo) {
      d_q = hi - lo;
      d_from = fmt::format("the width inflow '{}' feeds, {} = {:.6g} .. {:.6g} m", in.name, "xyz"[o.width_axis],
                           lo + 0.0, hi + 0.0);
    }
  }

  // (the third direction, across the width in the plane normal to the flow: the aperture's)
  Vec3 e_width;
  e_width[o.width_axis] = 1;
  const Vec3 e_third = cross(a_unit, e_width);
  double third_lo = INFINITY, third_hi = -INFINITY;  // the fluid's extent along it, all snapshots

  FrontTracker tr(o);
  for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
    const std::string& path = run.snapshots[k].second;
    const Snapshot s = k == 0 ? first : read_listed_snapshot(run, k);
    auto [idx, fluid] = fluid_of(s);
    for (const Vec3& r : fluid) {
      const double t = dot(e_third, r);
      third_lo = std::min(third_lo, t), third_hi = std::max(third_hi, t);
    }
    const std::vector<Vec3> vel = field_vec3(s, path, "velocity", idx);
    try {
      tr.add(s.time, fluid, vel.empty() ? nullptr : &vel);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(path + ": " + e.what());
    }
  }
  // An arrival plane inside a sink (run.json case.outflow[]) is never reached: the fluid is
  // removed there before it could cross. Inside: the plane's rectangle over the width range
  // and the fluid's extent across (its corners; the regions are convex) lies in the region.
  if (std::isfinite(o.plane) && std::isfinite(third_lo))
    for (const Sink& sk : case_sinks(run)) {
      bool all = true;
      for (int k = 0; k < 4 && all; ++k) {
        const Vec3 r = o.plane * a_unit + (k & 1 ? o.width_hi : o.width_lo) * e_width +
                       (k & 2 ? third_hi : third_lo) * e_third;
        all = sk.holds(r, 1e-9 * o.dx);
      }
      if (!all) continue;
      const std::string region =
          sk.shape == "plane"
              ? fmt::format("the region {} {} {:g} m", "xyz"[sk.axis], sk.below ? "<" : ">", sk.position)
              : fmt::format("the box ({:g}, {:g}, {:g}) .. ({:g}, {:g}, {:g}) m", sk.lo.x, sk.lo.y, sk.lo.z, sk.hi.x,
                            sk.hi.y, sk.hi.z);
      warnings.add(fmt::format("{} {} = {:.6g} m lies in outflow '{}' ({}, its boundary included), where fluid particles "
                       "are removed before they could cross it: it is never reached; pass a --plane upstream of the "
                       "sink, or --no-plane",
                       std::isfinite(c.plane) ? "--plane: the arrival plane"
                                              : "the arrival plane (default: the walls' downstream end)",
                       coord_name, plane, sk.name, region));
    }

  FrontResult r;
  try {
    r = tr.finish();
  } catch (const std::exception& e) {
    throw std::runtime_error(run.dir + ": " + e.what());
  }
  // Two snapshots: each v_sec is the chord between them, and s/v_mean no measure of a
  // spread that single-snapshot noise could not give.
  if (r.n_window < 3)
    warnings.add(fmt::format("the fit window t = {:.6g} .. {:.6g} s holds only {} snapshots: each section's v_sec is "
                             "the chord between two fronts (no fit), and s/v_mean = {:.4g} cannot tell a spread of the "
                             "front from the noise of one snapshot; widen the window (--from, --to) to 3 snapshots or "
                             "more ({})",
                             r.t0, r.t1, r.n_window, r.s_rel, run_times_text(run)));
  // Q, given or the run's one inflow's rate over the fit window (known only now: by the
  // front's position it is found with the fronts).
  if (std::isfinite(c.Q)) {
    o.Q = c.Q;
    Q_from = "--Q";
    if (!(o.aperture > 0))
      warnings.add(fmt::format("--Q {:g} without --aperture: q = Q/(b d) needs the aperture b, and the run has {}: pass "
                       "--aperture",
                       c.Q,
                       fractures.empty() ? std::string("no fracture body")
                                         : fmt::format("{} fracture bodies", fractures.size())));
  } else if (inflows.size() == 1) {
    // (the rate in force over the fit window: a restart's --set may change it, so the case at
    // the window's first and last snapshot, not run.json's, which is the last restart's)
    const double t_first = r.t0, t_last = r.t1;
    const std::vector<InflowBox> at_start = case_inflows(case_at(run, t_first));
    const std::vector<InflowBox> at_end = case_inflows(case_at(run, t_last));
    const InflowBox& in = at_start.size() == 1 ? at_start[0] : inflows[0];
    bool constant = true;
    for (const auto& pt : in.schedule) constant = constant && pt.second == in.schedule[0].second;
    const bool changed = at_end.size() == 1 && at_end[0].schedule != in.schedule;
    if (changed) {
      // When: the first restart inside the window (overrides.txt's markers) after which the
      // inflow's schedule is no longer the one at the window's start.
      double t_change = NAN;
      const fs::path dir = run.dir.empty() ? fs::path(".") : fs::path(run.dir);
      std::vector<std::pair<double, double>> after;
      for (const OverrideSegment& seg : read_override_segments((dir / "overrides.txt").string(), false)) {
        if (!(seg.t_after >= t_first && seg.t_after < t_last)) continue;
        const std::vector<InflowBox> then_in = case_inflows(case_at(run, std::nextafter(seg.t_after, INFINITY)));
        if (then_in.size() == 1 && then_in[0].schedule != in.schedule) {
          t_change = seg.t_after;
          after = then_in[0].schedule;
          break;
        }
      }
      std::string when, sides;
      if (std::isfinite(t_change)) {
        // (a snapshot at the restart's time was written before it: --from the next one)
        double t_next = NAN;
        for (const auto& ts : run.snapshots)
          if (ts.first > t_change && !(ts.first >= t_next)) t_next = ts.first;
        const std::string rates = in.schedule.size() == 1 && after.size() == 1
                                      ? fmt::format(": Q {:g} -> {:g} m^3/s", in.schedule[0].second, after[0].second)
                                      : "";
        when = fmt::format(" at t = {:.6g} s (a restart's --set{})", t_change, rates);
        sides = fmt::format(" (--to {:.6g}{})", t_change,
                            std::isfinite(t_next) ? fmt::format(" or --from {:.6g}", t_next) : std::string());
      } else {
        when = " (a restart's --set)";
      }
      // (as for a schedule: Q the requested volume's mean over the window, q the delivered
      // rate's, below, where series.csv has them; else no q)
      schedule_inflow = in.name;
      rate_change = fmt::format("it changed its rate{} within the window", when);
      q_note = fmt::format("no q: inflow '{}' changed its rate{} within the window t = {:.6g} .. {:.6g} s and "
                           "series.csv gives no requested volume over the window: pass --Q, the rate over the fit "
                           "window, or a window on one side of the change{}",
                           in.name, when, t_first, t_last, sides);
    } else if (in.schedule.empty()) {
      // (no rate in run.json: nothing to take, nor to say)
    } else if (constant && in.schedule[0].second > 0) {
      o.Q = in.schedule[0].second;
      Q_from = fmt::format("inflow '{}' in run.json", in.name);
    } else if (constant) {
      q_note = fmt::format("no q: inflow '{}' has Q = 0; pass --Q", in.name);
    } else {
      // (replaced by the schedule's mean over the fit window where series.csv has it, below)
      schedule_inflow = in.name;
      q_note = fmt::format("no q: inflow '{}' has a Q schedule (its rate changes in time) and series.csv gives no "
                           "requested volume over the window: pass --Q, the rate over the fit window", in.name);
    }
  } else if (inflows.size() > 1) {
    q_note = fmt::format("no q: the run has {} inflows: pass --Q, the rate into the fracture", inflows.size());
  }
  // The injected and requested volumes over the fit window (series.csv's injected_volume and
  // requested_volume, all inflows together, interpolated at the window's ends); false where
  // the series lacks them or does not cover the window.
  const fs::path series_path = fs::path(run.dir.empty() ? "." : run.dir) / "series.csv";
  double injected_window = NAN, requested_window = NAN;
  auto window_volumes = [&]() {
    if (!(r.t1 > r.t0) || !fs::exists(series_path)) return false;
    try {
      const SeriesTable t = read_series(series_path.string());
      if (t.column("time") < 0 || t.column("injected_volume") < 0 || t.column("requested_volume") < 0 ||
          t.rows.empty())
        return false;
      const std::vector<double> tt = t.values("time"), inj = t.values("injected_volume"),
                                req = t.values("requested_volume");
      auto at = [&](const std::vector<double>& v, double x) {
        const std::size_t k = std::size_t(std::upper_bound(tt.begin(), tt.end(), x) - tt.begin());
        if (k == 0) return v.front();
        if (k >= tt.size()) return v.back();
        const double f = (x - tt[k - 1]) / (tt[k] - tt[k - 1]);
        return v[k - 1] + f * (v[k] - v[k - 1]);
      };
      const double tol = 1e-9 * std::max(std::abs(r.t0), std::abs(r.t1));
      if (!(tt.front() <= r.t0 + tol && tt.back() >= r.t1 - tol)) return false;
      injected_window = at(inj, r.t1) - at(inj, r.t0);
      requested_window = at(req, r.t1) - at(req, r.t0);
      return true;
    } catch (const std::exception& e) {
      warnings.add(fmt::format("{}: no delivered rate: {}", series_path.string(), e.what()));
      return false;
    }
  };
  const bool have_volumes = o.aperture > 0 && (o.Q > 0 || !schedule_inflow.empty()) && window_volumes();
  // A Q schedule: Q is its mean over the fit window (the requested volume over it), and q,
  // below, the delivered rate's as for a constant Q.
  if (!schedule_inflow.empty() && have_volumes && requested_window > 0) {
    o.Q = requested_window / (r.t1 - r.t0);
    Q_from = rate_change.empty()
                 ? fmt::format("inflow '{}' in run.json, its Q schedule's mean over the fit window", schedule_inflow)
                 : fmt::format("inflow '{}' in run.json, its requested mean over the fit window: {}", schedule_inflow,
                               rate_change);
    q_note.clear();
  }
  if (o.aperture > 0 && o.Q > 0) {
    r.q = o.Q / (o.aperture * d_q);  // Eq. 5.26, d the width fed
    r.q_over_Ks_cos_phi = r.q / (r.K_s * o.cos_phi);  // Eq. 5.22
  }
  // What the sources delivered over the fit window (series.csv's injected_volume and
  // requested_volume, all inflows together, interpolated at the window's ends): a pour source
  // in a narrow fracture may place much less than its Q. With Q from the run's inflow, q is
  // the delivered rate's; with --Q it stays --Q's. Either way a share below 90 % (as
  // `analyze infiltration` warns) is warned of, and the other q printed beside.
  double Q_delivered = NAN, delivered_share = NAN, q_nominal = NAN, q_delivered = NAN;
  bool q_from_delivered = false;
  if (have_volumes && o.Q > 0) Q_delivered = injected_window / (r.t1 - r.t0);
  if (std::isfinite(Q_delivered)) {
    q_nominal = r.q;
    q_delivered = Q_delivered / (o.aperture * d_q);
    const bool given = Q_from == "--Q";
    delivered_share = given ? Q_delivered / o.Q : requested_window > 0 ? injected_window / requested_window : NAN;
    if (!given && requested_window > 0) {
      q_from_delivered = true;
      r.q = q_delivered;
      r.q_over_Ks_cos_phi = r.q / (r.K_s * o.cos_phi);
    }
    // (--Q: the sources may also have fallen short of their own schedule, whatever --Q says)
    if (given && requested_window > 0 && injected_window < 0.9 * requested_window)
      warnings.add(fmt::format("the sources delivered {:.4g} of the {:.4g} m^3 they were requested over the fit window "
                               "t = {:.6g} .. {:.6g} s ({} %, less than 90 %; series.csv injected_volume, "
                               "requested_volume): a --Q taken from the case's Q is more than the fracture was fed "
                               "(the delivered rate: {:.4g} m^3/s)",
                               injected_window, requested_window, r.t0, r.t1,
                               percent_text(100 * injected_window / requested_window, 90), Q_delivered));
    if (delivered_share < 0.9)
      warnings.add(
          given ? fmt::format("the sources delivered {:.4g} m^3 over the fit window t = {:.6g} .. {:.6g} s, {} % (less "
                              "than 90 %) of --Q {:g} m^3/s over it (series.csv injected_volume): q = {:.4g} m/s is "
                              "--Q's, the delivered rate {:.4g} m^3/s gives q = {:.4g} m/s (run.json's warnings say "
                              "which source fell short)",
                              injected_window, r.t0, r.t1, percent_text(100 * delivered_share, 90), o.Q, r.q,
                              Q_delivered, q_delivered)
                : fmt::format("{} delivered {:.4g} of the {:.4g} m^3 requested over the fit window t = {:.6g} .. "
                              "{:.6g} s ({} %, less than 90 %; series.csv injected_volume, requested_volume): q = "
                              "{:.4g} m/s is the delivered rate's, {:.4g} m^3/s; the requested Q = {:g} m^3/s would "
                              "give {:.4g} m/s (run.json's warnings say why the source fell short)",
                              Q_from.substr(0, Q_from.find(" in run.json")), injected_window,
                              requested_window, r.t0, r.t1, percent_text(100 * delivered_share, 90), r.q,
                              Q_delivered, o.Q, q_nominal));
  }
  // (--aperture and --Q are any numbers > 0: their products must still be numbers)
  if (o.aperture > 0 && !(std::isfinite(r.K_s) && std::isfinite(r.v_norm)))
    throw std::runtime_error(fmt::format("b = {} (from {}): K_s = (b^2/12) rho g/mu = {} is not a finite number",
                                         o.aperture, b_from, r.K_s));
  if (o.aperture > 0 && o.Q > 0 && !(std::isfinite(r.q) && std::isfinite(r.q_over_Ks_cos_phi)))
    throw std::runtime_error(fmt::format("Q = {} (from {}) with b = {} (from {}): q = Q/(b d) = {} is not a finite "
                                         "number",
                                         o.Q, Q_from, o.aperture, b_from, r.q));

  // The Eq. 5.22 verdict against the front measured: where they disagree, what the
  // measurement shows (the bounds of docs/validation.md section 6's criterion: s/v_mean below
  // 0.05 a flat front, above 0.1 a spread, fingering one).
  std::string measured_note;
  if (o.aperture > 0 && o.Q > 0 && std::isfinite(r.q_over_Ks_cos_phi) && std::isfinite(r.s_rel)) {
    const double sr = std::abs(r.s_rel);
    if (r.q_over_Ks_cos_phi < 1 && sr < 0.05)
      measured_note = fmt::format(
          "the measured front is flat here (s/v_mean = {:.4g}, below the 0.05 of a flat front): Eq. 5.22 expects "
          "fingers at q/(K_s cos phi) < 1, but in a short fracture (or a short window) the water can fill the "
          "aperture as a plug before any finger grows; see docs/validation.md, sections 6 and 15 (short fractures)",
          r.s_rel);
    else if (r.q_over_Ks_cos_phi >= 1 && sr > 0.1)
      measured_note = fmt::format(
          "the measured front is not flat here (s/v_mean = {:.4g}, above the 0.1 of a spread, fingering front): "
          "Eq. 5.22 expects a flat front at q/(K_s cos phi) >= 1; see docs/validation.md, sections 6 and 15, for "
          "where the measured fronts depart from it",
          r.s_rel);
  }
  const char* ax = coord_name.c_str();
  const char wx = "xyz"[o.width_axis];
  say("run: %s (%zu snapshots, t = %.6g .. %.6g s; fit window %.6g .. %.6g s, %zu snapshots)\n",
              run.dir.c_str(), r.samples.size(), r.samples.front().time, r.samples.back().time, r.t0,
              r.t1, r.n_window);
  // (by the front: the shares asked for, and those of the window's first and last snapshot)
  auto share = [&](double z) { return (std::isnan(z) ? 0.0 : z) / r.plane_distance; };
  if (by_front)
    say("fit window by the front: %s to %s of the way to the plane (%.6g m from the inlet); the front is "
                "%.3g of the way at t = %.6g s and %.3g at t = %.6g s\n",
                std::isfinite(c.front_from) ? fmt::format("{:g}", c.front_from).c_str() : "0",
                std::isfinite(c.front_to) ? fmt::format("{:g}", c.front_to).c_str() : "1", r.plane_distance,
                share(r.front_t0), r.t0, share(r.front_t1), r.t1);
  if (along_plane)
    say("fracture '%s' inclined by %g deg: positions along its plane, v = %.6g (y - %.6g) %c %.6g (z - %.6g)\n",
                frac->name.c_str(), frac->inclination_deg, a_unit.y, zero.y, a_unit.z < 0 ? '-' : '+',
                std::abs(a_unit.z), zero.z);
  say("flow: %s from the inlet at %s = %.6g m (%s); width: %c in [%.6g, %.6g] m (d = %.6g m), %d sections\n",
              flow_text.c_str(), ax, origin, origin_from.c_str(), wx, o.width_lo, o.width_hi, r.width, o.sections);
  if (!inlet_note.empty()) say("inlet: %s\n", inlet_note.c_str());
  say("phi = %.6g deg (cos phi = %.6g), from %s\n", phi_deg, o.cos_phi, phi_from.c_str());
  say("%4s %11s %11s %11s %11s %11s %5s %11s\n", "sec", "lo [m]", "hi [m]", "v_sec", "v_chord",
              "front [m]", "wet", "arrival [s]");
  bool any_at_first = false;
  for (std::size_t k = 0; k < r.sections.size(); ++k) {
    const SectionStats& st = r.sections[k];
    say("%4zu %11.5g %11.5g %11.5g %11.5g %11.5g %5zu %11.5g%s\n", k + 1, st.lo, st.hi, st.v_sec,
                st.v_chord, st.front_last, st.n_wet, st.arrival, st.arrived_at_first ? " *" : "");
    any_at_first = any_at_first || st.arrived_at_first;
  }
  if (any_at_first)
    say("(* already at or past the plane in the first snapshot: its arrival is that snapshot's time)\n");
  say("v_mean (Eq. 5.25): %.6g m/s; s: %.6g m/s (s/v_mean %.4g); from window ends: %.6g m/s, s %.6g m/s\n",
              r.v_mean, r.s, r.s_rel, r.v_chord_mean, r.s_chord);
  if (std::isfinite(o.plane)) {
    if (std::isfinite(r.arrival))
      say("arrival at %s = %.6g m (%.6g m from the inlet): t = %.6g s%s\n", ax, plane,
                  r.plane_distance, r.arrival, r.arrived_at_first ? " (already there in the first snapshot)" : "");
    else
      say("arrival at %s = %.6g m (%.6g m from the inlet): not reached\n", ax, plane, r.plane_distance);
    // (the last window snapshot's: the flow as established)
    const FrontSample* last = nullptr;
    for (const FrontSample& s : r.samples)
      if (s.time >= r.t0 && s.time <= r.t1) last = &s;
    if (last && std::isfinite(last->wet_fraction))
      say("wetted sections at t = %.6g s: %.3g of the %d (%zu or more fluid particles between %.3g and %.3g m "
                  "from the inlet, the middle half of the way to the plane)\n",
                  last->time, last->wet_fraction, o.sections, o.wet_min_particles, 0.25 * r.plane_distance,
                  0.75 * r.plane_distance);
  }
  if (o.aperture > 0 || !q_note.empty()) {
    std::string in = o.aperture > 0 ? fmt::format("b = {:g} m (from {})", o.aperture, b_from) : "no b (--aperture)";
    if (o.Q > 0) in += fmt::format(", Q = {:g} m^3/s (from {})", o.Q, Q_from);
    if (std::isfinite(Q_delivered))
      in += fmt::format("; delivered over the fit window {:.4g} m^3/s ({} % of {}; series.csv)", Q_delivered,
                        std::isfinite(delivered_share) ? percent_text(100 * delivered_share, 90) : std::string("nan"),
                        Q_from == "--Q" ? "--Q" : "the requested");
    if (!q_note.empty()) in += "; " + q_note;
    say("fracture numbers: %s\n", in.c_str());
  }
  if (o.aperture > 0) {
    say("v* = v_mean/b (Eq. 5.27): %.6g 1/s; K_s = (b^2/12) rho g/mu (Eq. 5.23): %.6g m/s\n",
                r.v_norm, r.K_s);
    if (o.Q > 0)
      say("q = Q/(b d) (Eq. 5.26; d = %.6g m, %s): %.6g m/s%s; q/(K_s cos phi) = %.4g (%s, Eq. 5.22)\n",
                  d_q, d_from.c_str(), r.q,
                  q_from_delivered        ? fmt::format(" from the delivered rate (the requested Q: {:.6g} m/s)",
                                                        q_nominal).c_str()
                  : std::isfinite(q_delivered) ? fmt::format(" from --Q (the delivered rate: {:.6g} m/s)",
                                                             q_delivered).c_str()
                                               : "",
                  r.q_over_Ks_cos_phi,
                  r.q_over_Ks_cos_phi >= 1 ? ">= 1: stable, flat front expected" : "< 1: unstable front, fingering expected");
    if (!measured_note.empty()) say("measured: %s\n", measured_note.c_str());
  }
  if (o.want_tips && o.link > 0)
    say("fingertips (detached clusters >= %zu particles, window): %zu observations; mean L_tip %.5g m, "
                "mean v %.5g m/s, mean v_hat %s\n",
                std::max(o.tip_min_particles, o.min_cluster), r.tips.size(), r.tip_mean_length,
                r.tip_mean_velocity,
                std::isfinite(r.tip_mean_v_hat) ? fmt::format("{:.5g}", r.tip_mean_v_hat).c_str()
                : r.tips.empty()                ? "n/a (no fingertip observed)"
                                                : "n/a (v/(K_s cos phi) needs --aperture)");

  if (!c.csv.empty()) {
    std::string t = "section,lo,hi,v_sec,v_chord,front_first,front_last,n_wet,arrival,arrived_at_first\n";
    for (std::size_t k = 0; k < r.sections.size(); ++k) {
      const SectionStats& st = r.sections[k];
      t += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", k + 1, num(st.lo), num(st.hi), num(st.v_sec),
                       num(st.v_chord), num(st.front_first), num(st.front_last), st.n_wet, num(st.arrival),
                       st.arrived_at_first ? 1 : 0);
    }
    write_output(c.csv, t);
  }
  if (!c.fronts_csv.empty()) {
    std::string t = "time,front_max,n_fluid,n_counted,wet_fraction";
    for (int k = 1; k <= o.sections; ++k) t += fmt::format(",z_{}", k);
    t += "\n";
    for (const FrontSample& s : r.samples) {
      t += fmt::format("{},{},{},{},{}", num(s.time), num(s.front_max), s.n_fluid, s.n_counted, num(s.wet_fraction));
      for (double z : s.front) t += "," + num(z);
      t += "\n";
    }
    write_output(c.fronts_csv, t);
  }
  if (!c.tips_csv.empty()) {
    std::string t = "time,n,lead,trail,length,width,centre_width,velocity,v_hat,length_cos_phi\n";
    for (const Fingertip& f : r.tips)
      t += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", num(f.time), f.n, num(f.lead), num(f.trail),
                       num(f.length), num(f.width), num(f.centre_width), num(f.velocity), num(f.v_hat),
                       num(f.length_cos_phi));
    write_output(c.tips_csv, t);
  }
  if (!c.json.empty()) {
    using nlohmann::json;
    auto jn = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    json j = {{"run", run.dir}, {"flow_axis", along_plane ? (o.flow.sign < 0 ? "-v" : "+v") : flow_text},
              {"flow_coordinate", coord_name}, {"flow_direction", {e_flow.x, e_flow.y, e_flow.z}},
              {"width_axis", c.width}, {"sections", o.sections},
              {"origin", origin}, {"width_lo", o.width_lo}, {"width_hi", o.width_hi}, {"width", r.width},
              {"t0", r.t0}, {"t1", r.t1}, {"n_snapshots", r.samples.size()}, {"n_window", r.n_window},
              {"from_front", jn(c.front_from)}, {"to_front", jn(c.front_to)},
              {"t_from", r.t0}, {"t_to", r.t1},  // (t0, t1 under the other run-mode JSONs' names)
              {"v_mean", r.v_mean}, {"s", r.s}, {"s_rel", jn(r.s_rel)}, {"v_chord_mean", r.v_chord_mean},
              {"s_chord", r.s_chord}, {"plane", jn(plane)}, {"plane_distance", jn(r.plane_distance)},
              {"arrival", jn(r.arrival)}, {"arrived_at_first", r.arrived_at_first},
              {"aperture", o.aperture}, {"Q", o.Q > 0 ? nlohmann::json(o.Q) : nlohmann::json()},  // (null: none given or found)
              {"aperture_from", b_from}, {"Q_from", Q_from},
              {"origin_from", origin_from}, {"inflow_face", jn(inflow_face)}, {"q", jn(r.q)}, {"q_from", o.aperture > 0 && o.Q > 0 ? json(q_from_delivered ? "delivered" : "Q") : json()},
              {"q_nominal", jn(std::isfinite(q_nominal) ? q_nominal : r.q)}, {"q_delivered", jn(q_delivered)},
              {"Q_delivered", jn(Q_delivered)}, {"delivered_share", jn(delivered_share)}, {"d_q", d_q}, {"d_q_from", d_from}, {"v_norm", jn(r.v_norm)},
              {"K_s", jn(r.K_s)}, {"q_over_Ks_cos_phi", jn(r.q_over_Ks_cos_phi)}, {"cos_phi", o.cos_phi},
              {"measured_note", measured_note.empty() ? json() : json(measured_note)},
              {"phi_deg", phi_deg}, {"phi_from", phi_from},
              {"min_cluster", o.min_cluster}, {"link", o.link}, {"n_tips", r.tips.size()},
              {"tip_mean_length", jn(r.tip_mean_length)}, {"tip_mean_velocity", jn(r.tip_mean_velocity)},
              {"tip_mean_v_hat", jn(r.tip_mean_v_hat)}};
    warnings.into(j);
    j["section"] = json::array();
    for (const SectionStats& st : r.sections)
      j["section"].push_back({{"lo", st.lo}, {"hi", st.hi}, {"v_sec", st.v_sec}, {"v_chord", st.v_chord},
                              {"front_first", jn(st.front_first)}, {"front_last", jn(st.front_last)},
                              {"n_wet", st.n_wet}, {"arrival", jn(st.arrival)},
                              {"arrived_at_first", st.arrived_at_first}});
    j["series"] = json::array();
    for (const FrontSample& s : r.samples) {
      json z = json::array();
      for (double v : s.front) z.push_back(jn(v));
      j["series"].push_back({{"time", s.time}, {"front_max", jn(s.front_max)}, {"n_fluid", s.n_fluid},
                             {"n_counted", s.n_counted}, {"front", z}, {"wet_fraction", jn(s.wet_fraction)}});
    }
    j["tips"] = json::array();
    for (const Fingertip& f : r.tips)
      j["tips"].push_back({{"time", f.time}, {"n", f.n}, {"lead", f.lead}, {"trail", f.trail},
                           {"length", f.length}, {"width", f.width}, {"velocity", jn(f.velocity)},
                           {"v_hat", jn(f.v_hat)}, {"length_cos_phi", f.length_cos_phi},
                           {"centre_width", jn(f.centre_width)}});
    write_output(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

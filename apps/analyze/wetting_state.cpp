// pfsph analyze wetting-state: Cassie or Wenzel, from how much of the gaps under a droplet on a
// rough surface holds fluid (Chapter 4.5-4.9), in one snapshot or over a run.
#include "analyze/commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "analysis/wetting_state.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "cli_checks.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

// The roughness measured against: its tops and gap depth, and where they came from.
struct Roughness {
  double top = 0, depth = 0;
  std::string source;  // "body 'surface' (blocks)", "--surface-y and --depth", ...
};

// The tops and depth of the case's rough surface body (bars, blocks: base and H; sinusoids:
// crest and crest-to-trough), each replaced by --surface-y / --depth where given; both given:
// no body needed. `where` (the snapshot or run) prefixes the errors.
Roughness roughness_of(const CaseConfig& cfg, const WettingStateCli& c, const std::string& where) {
  const bool top_given = std::isfinite(c.surface_y), depth_given = std::isfinite(c.depth);
  Roughness r;
  if (top_given && depth_given) {
    r.top = c.surface_y, r.depth = c.depth, r.source = "--surface-y and --depth";
    return r;
  }
  const std::string pass = "pass --surface-y Y (the roughness tops) and --depth H (the gaps' depth)";
  std::vector<const BodySpec*> rough, flat;
  for (const BodySpec& b : cfg.bodies)
    if (b.kind == "solid" && b.shape == "surface") (b.surface.type == "flat" ? flat : rough).push_back(&b);
  if (rough.empty()) {
    if (!flat.empty())
      throw std::runtime_error(fmt::format(
          "{}: body '{}' is a flat surface: no gaps under a droplet to fill, so no Cassie or Wenzel state (wetting-state "
          "is for rough surfaces: bars, blocks, sinusoidal, Chapter 4.5); for roughness built of other bodies {}",
          where, flat.front()->name, pass));
    throw std::runtime_error(fmt::format("{}: the case has no surface body to take the roughness from; {}", where, pass));
  }
  if (rough.size() > 1) {
    std::string names;
    for (const BodySpec* b : rough) names += (names.empty() ? "'" : ", '") + b->name + "'";
    throw std::runtime_error(fmt::format("{}: the case has {} rough surface bodies ({}); {} of the one the droplet sits on",
                                         where, rough.size(), names, pass));
  }
  const BodySpec& b = *rough.front();
  const SurfaceSpec& s = b.surface;
  if (s.type == "self-affine")
    throw std::runtime_error(fmt::format(
        "{}: body '{}' is a self-affine surface: it has no one top and gap depth (its highest point is one node); {}",
        where, b.name, pass));
  if (s.inclination_deg != 0)
    throw std::runtime_error(fmt::format(
        "{}: body '{}' is inclined by {:g} deg: the gaps are measured in horizontal layers of y, not along the "
        "incline (for a droplet on a tilted rough surface keep the surface horizontal and tilt gravity, as "
        "validation/cases/droplet-sliding.toml does)",
        where, b.name, s.inclination_deg));
  r.top = surface_highest(s);
  r.depth = surface_highest(s) - surface_lowest(s);
  r.source = fmt::format("body '{}', {}", b.name, s.type);
  if (!(r.depth > 0) && !depth_given)
    throw std::runtime_error(fmt::format(
        "{}: body '{}' ({}) has no depth ({}): a flat surface, no gaps under a droplet to fill, so no Cassie or "
        "Wenzel state",
        where, b.name, s.type, s.type == "bars" || s.type == "blocks" ? "H = 0" : "A = 0"));
  if (top_given) r.top = c.surface_y, r.source += "; tops from --surface-y";
  if (depth_given) r.depth = c.depth, r.source += "; depth from --depth";
  return r;
}

WettingStateOptions options_of(const CaseConfig& cfg, const Roughness& r) {
  WettingStateOptions o;
  o.top = r.top;
  o.depth = r.depth;
  o.dx = cfg.dx;
  for (int a = 0; a < 3; ++a) {
    o.lattice_site[a] = cfg.lo[a] + 0.5 * cfg.dx;
    o.periodic.lo[a] = cfg.lo[a];
    o.periodic.L[a] = a != 1 && cfg.periodic[a] ? cfg.hi[a] - cfg.lo[a] : 0.0;
  }
  return o;
}

// A snapshot's fluid and solid positions (its solids from the run's first snapshot where a
// run writes them only there).
struct Split {
  std::vector<Vec3> fluid, solid;
};
Split split(Snapshot& s, const std::string& path, const CaseConfig& cfg, FirstSnapshotCache* cache) {
  add_first_snapshot_solids(s, path, cfg, cache);
  Split p;
  for (std::size_t i = 0; i < s.position.size(); ++i) (s.type[i] == 0 ? p.fluid : p.solid).push_back(s.position[i]);
  return p;
}

std::string rule_text(const WettingState& w) {
  if (w.state == "Cassie")
    return fmt::format("fill_lower {:.3g} < {:g}: the liquid rests on the tops", w.lower.fill, kCassieBelow);
  if (w.state == "Wenzel")
    return fmt::format("fill_lower {:.3g} >= {:g}: the liquid fills the gaps", w.lower.fill, kWenzelFrom);
  return fmt::format("{:g} <= fill_lower {:.3g} < {:g}: the liquid has entered the gaps' lower half", kCassieBelow,
                     w.lower.fill, kWenzelFrom);
}

// Fewer gap sites than this in the lower half: one particle moves the fill by more than 5 %.
constexpr std::size_t kFewSites = 20;

std::string few_sites_warning(const WettingState& w) {
  if (w.lower.n_sites >= kFewSites) return "";
  return fmt::format("only {} gap sites in the lower half of the gaps under the droplet: one particle moves fill_lower "
                     "by {:.2g}, so a state near a threshold is uncertain",
                     w.lower.n_sites, 1.0 / double(w.lower.n_sites));
}

nlohmann::json values_of(const WettingState& w) {
  return {{"n_droplet", w.n_droplet},         {"n_left_out", w.n_fluid - w.n_droplet},
          {"n_contact", w.n_contact},         {"n_footprint_columns", w.n_columns},
          {"n_gap_columns", w.n_gap_columns}, {"footprint_x_lo", w.x_lo},
          {"footprint_x_hi", w.x_hi},         {"footprint_z_lo", w.z_lo},
          {"footprint_z_hi", w.z_hi},         {"n_fluid_upper", w.upper.n_fluid},
          {"n_sites_upper", w.upper.n_sites}, {"fill_upper", w.upper.fill},
          {"n_fluid_lower", w.lower.n_fluid}, {"n_sites_lower", w.lower.n_sites},
          {"fill_lower", w.lower.fill},       {"n_below_top", w.n_below_top},
          {"state", w.state}};
}

const std::vector<std::string> kColumns = {
    "n_droplet",      "n_left_out",     "n_contact",      "n_footprint_columns", "n_gap_columns",
    "footprint_x_lo", "footprint_x_hi", "footprint_z_lo", "footprint_z_hi",      "n_fluid_upper",
    "n_sites_upper",  "fill_upper",     "n_fluid_lower",  "n_sites_lower",       "fill_lower",
    "n_below_top",    "state"};

// A snapshot of a run without a state (no fluid, a droplet before landing): its row all the
// same, the state and the numbers empty (null in the JSON) and the reason given.
void add_stateless_row(double time, const std::string& reason, std::string& table, nlohmann::json& rows) {
  nlohmann::json row = {{"time", time}, {"reason", reason}};
  std::string line = num(time);
  for (const std::string& k : kColumns) {
    row[k] = nullptr;
    line += ",";
  }
  table += line + "," + csv_field(reason) + "\n";
  rows.push_back(row);
}

void print_roughness(const Roughness& r) {
  say("roughness: tops at y = %.6g m, gaps %.6g m deep (floors at y = %.6g m; %s)\n", r.top, r.depth,
              r.top - r.depth, r.source.c_str());
}

}  // namespace

int analyze_wetting_state(const WettingStateCli& c) {
  const std::string& snap_path = c.input;
  check_outputs({{"--json", c.json}, {"--csv", c.csv}}, snapshot_inputs(snap_path, c.case_path));
  Snapshot s = read_snapshot(snap_path);
  const CaseConfig cfg = case_of_snapshot(snap_path, c.case_path, s.time);
  const Roughness r = roughness_of(cfg, c, snap_path);
  const Split p = split(s, snap_path, cfg, nullptr);
  if (p.fluid.empty())
    throw std::runtime_error(fmt::format("{}: no fluid particles ({} solid particles): no droplet to measure",
                                         snap_path, p.solid.size()));
  if (p.solid.empty())
    throw std::runtime_error(fmt::format("{}: no solid particles (nor in the run's first snapshot): the gaps are read "
                                         "from the solid particles of the roughness",
                                         snap_path));
  WettingState w;
  try {
    w = measure_wetting_state(p.fluid, p.solid, options_of(cfg, r));
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: {} (roughness: tops at y = {:.6g} m, gaps {:.6g} m deep; {})", snap_path,
                                         e.what(), r.top, r.depth, r.source));
  }
  Warnings warnings;
  warnings.add(missing_time_warning(s, snap_path));
  warnings.add(few_sites_warning(w));
  say("snapshot: %s (t = %.6g s)\n", snap_path.c_str(), s.time);
  print_roughness(r);
  say("droplet: %zu fluid particles (the largest cluster; %zu other fluid particles left out)\n", w.n_droplet,
              w.n_fluid - w.n_droplet);
  say("footprint: %zu columns, %zu over gaps (x %.6g .. %.6g m, z %.6g .. %.6g m; from its %zu particles "
              "within dx of the tops)\n",
              w.n_columns, w.n_gap_columns, w.x_lo, w.x_hi, w.z_lo, w.z_hi, w.n_contact);
  for (const auto& [name, g] :
       std::initializer_list<std::pair<const char*, const GapHalf*>>{{"upper", &w.upper}, {"lower", &w.lower}})
    say("gaps, %s half (y %.6g .. %.6g m): %zu fluid particles / %zu sites, fill %.4g\n", name, g->y_lo,
                g->y_hi, g->n_fluid, g->n_sites, g->fill);
  say("fluid below the tops: %zu particles\n", w.n_below_top);
  say("state: %s (%s)\n", w.state.c_str(), rule_text(w).c_str());
  nlohmann::json j = values_of(w);
  j["snapshot"] = snap_path;
  j["time"] = s.time;
  j["surface_y"] = r.top;
  j["depth"] = r.depth;
  j["roughness"] = r.source;
  warnings.into(j);
  std::vector<std::string> columns = {"snapshot", "time", "surface_y", "depth"};
  columns.insert(columns.end(), kColumns.begin(), kColumns.end());
  write_outputs(j, c.json, c.csv, columns);
  return 0;
}

// Over a run: every snapshot of the window, the state at the last one measured and when the
// state changed (a droplet that lands in a Cassie state and collapses into the gaps later).
int analyze_wetting_state_series(const WettingStateCli& c) {
  check_window(c.t_from, c.t_to);
  const RunSeries run = load_run_series(c.input);
  std::vector<std::pair<std::string, std::string>> in = run.inputs();
  in.emplace_back("--case", c.case_path);
  check_outputs({{"--json", c.json}, {"--csv", c.csv}}, in);
  require_snapshots_in_window(run, c.input, c.t_from, c.t_to);
  RunCases cases(run.snapshots[0].second, c.case_path);
  const CaseConfig& cfg = cases.at(run.snapshots[0].first);  // (the geometry does not change on a restart)
  const Roughness r = roughness_of(cfg, c, c.input);
  const WettingStateOptions o = options_of(cfg, r);
  say("run: %s (%zu snapshots)\n", run.dir.c_str(), run.snapshots.size());
  print_roughness(r);
  say("%12s %9s %8s %11s %11s %10s  %s\n", "t_s", "n_droplet", "columns", "fill_upper", "fill_lower",
              "below_top", "state");
  std::string table = "time";
  for (const std::string& k : kColumns) table += "," + k;
  table += ",reason\n";  // (why a row has no state: empty where it has one)
  nlohmann::json rows = nlohmann::json::array(), changes = nlohmann::json::array();
  FirstSnapshotCache first;
  std::size_t in_window = 0, no_fluid = 0, no_state = 0, measured = 0;
  double first_t = NAN, last_fill_lower = NAN, last_fill_upper = NAN;  // (of the snapshots with a state)
  std::string last_reason, last_state;
  double last_reason_t = NAN, last_t = NAN;
  Warnings warnings;
  std::size_t few = 0;
  std::string few_text;
  for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
    const auto& [t_listed, path] = run.snapshots[k];
    if (t_listed < c.t_from || t_listed > c.t_to) continue;
    ++in_window;
    Snapshot s = read_listed_snapshot(run, k);
    const Split p = split(s, path, cfg, &first);
    if (p.fluid.empty()) {
      ++no_fluid;
      say("%12.6g (no fluid particles)\n", s.time);
      add_stateless_row(s.time, "no fluid particles", table, rows);
      continue;
    }
    WettingState w;
    try {
      if (p.solid.empty()) throw std::runtime_error("no solid particles (nor in the run's first snapshot)");
      w = measure_wetting_state(p.fluid, p.solid, o);
    } catch (const std::exception& e) {  // e.g. a droplet before landing
      ++no_state;
      last_reason = e.what();
      last_reason_t = s.time;
      say("%12.6g (no state: %s)\n", s.time, e.what());
      add_stateless_row(s.time, e.what(), table, rows);
      continue;
    }
    say("%12.6g %9zu %8zu %11.4g %11.4g %10zu  %s\n", s.time, w.n_droplet, w.n_columns, w.upper.fill,
                w.lower.fill, w.n_below_top, w.state.c_str());
    nlohmann::json row = values_of(w);
    row["time"] = s.time;
    std::string line = num(s.time);
    for (const std::string& k : kColumns)
      line += "," + (row[k].is_string() ? row[k].get<std::string>()
                     : row[k].is_number_float() ? num(row[k].get<double>())
                                                : row[k].dump());
    table += line + ",\n";
    row["reason"] = nullptr;
    rows.push_back(row);
    ++measured;
    last_fill_lower = w.lower.fill;
    last_fill_upper = w.upper.fill;
    if (!std::isfinite(first_t)) first_t = s.time;
    if (w.state != last_state) changes.push_back({{"time", s.time}, {"state", w.state}});
    last_state = w.state;
    last_t = s.time;
    if (const std::string f = few_sites_warning(w); !f.empty()) {
      if (few == 0) few_text = f;
      ++few;
    }
  }
  if (measured == 0) {
    const std::string window = fmt::format("the window's {} snapshot{}", in_window, in_window == 1 ? "" : "s");
    if (no_fluid == in_window)
      throw std::runtime_error(fmt::format("{}: no fluid particles in {}: no droplet to measure", c.input, window));
    throw std::runtime_error(fmt::format(
        "{}: no snapshot in {} gave a wetting state ({} without one{}); the last, at t = {:.6g} s: {} (roughness: "
        "tops at y = {:.6g} m, gaps {:.6g} m deep; {})",
        c.input, window, no_state, no_fluid > 0 ? fmt::format(", {} without fluid particles", no_fluid) : "",
        last_reason_t, last_reason, r.top, r.depth, r.source));
  }
  if (few > 0) warnings.add(few > 1 ? fmt::format("{} (at the first of {} snapshots that gave it)", few_text, few) : few_text);
  say("state at t = %.6g s (the last snapshot measured): %s (fill_lower %.4g, fill_upper %.4g); %zu snapshots "
              "measured, %zu without a state, %zu without fluid\n",
              last_t, last_state.c_str(), last_fill_lower, last_fill_upper, measured, no_state, no_fluid);
  std::string became;
  for (const auto& ch : changes)
    became += fmt::format("{}{} from t = {:.6g} s", became.empty() ? "" : ", ", ch["state"].get<std::string>(),
                          ch["time"].get<double>());
  say("states: %s\n", became.c_str());
  if (!c.csv.empty()) write_output(c.csv, table);
  if (!c.json.empty()) {
    nlohmann::json j = {{"run", run.dir},
                        {"surface_y", r.top},
                        {"depth", r.depth},
                        {"roughness", r.source},
                        {"t_from", first_t},
                        {"t_to", last_t},
                        {"n_measured", measured},
                        {"n_without_state", no_state},
                        {"n_without_fluid", no_fluid},
                        {"state", last_state},
                        {"fill_lower", last_fill_lower},
                        {"fill_upper", last_fill_upper},
                        {"changes", changes},
                        {"series", rows}};
    warnings.into(j);
    write_output(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

// pfsph analyze head-profile: the pressure-head profile of the matrix by layer, and the water table (Ch. 6.3.1).
#include "analyze/commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "analysis/head_profile.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

int analyze_head_profile_cli(const HeadProfileCli& c) {
  const RunSeries run = load_run_with_case(c.run);
  check_outputs({{"--csv", c.csv}, {"--json", c.json}}, run.inputs());
  HeadProfileOptions o;
  o.dx = case_number(run, "particles", "dx", 0, /*positive=*/true);
  o.up = axis_or_gravity(c.axis, run, /*up=*/true);
  Warnings warnings;
  warnings.add(axis_gravity_warning(
          c.axis, run, /*up=*/true, "the up direction, against gravity",
          "elevations grow downward, so H = psi + e is not the total head and the water table (where psi crosses 0 "
          "going up the axis) is not the water table",
          "the layers are vertical slices, so H = psi + e is not the total head and the water table is not the "
          "water table"));
  std::vector<std::size_t> picked;  // snapshot indices
  if (c.at.empty()) {
    for (std::size_t k = 0; k < run.snapshots.size(); ++k) picked.push_back(k);
  } else {
    // Each --at time: the nearest snapshot, within the run's snapshot times (beyond half a
    // snapshot interval outside them: an error); two times that pick the same snapshot give it once.
    std::vector<double> times;
    for (const auto& sn : run.snapshots) times.push_back(sn.first);
    std::vector<double> picked_by;  // the --at time that picked each
    for (double t : c.at) {
      clamp_to_times("--at", t, times, "the snapshots of " + run.pvd);
      std::size_t best = 0;
      for (std::size_t k = 1; k < run.snapshots.size(); ++k)
        if (std::abs(run.snapshots[k].first - t) < std::abs(run.snapshots[best].first - t)) best = k;
      const auto same = std::find(picked.begin(), picked.end(), best);
      if (same != picked.end()) {
        warnings.add(fmt::format("--at {:g} and --at {:g} pick the same snapshot, {} (t = {:g} s): it is listed once",
                         picked_by[same - picked.begin()], t, run.snapshots[best].second, run.snapshots[best].first));
        continue;
      }
      picked.push_back(best);
      picked_by.push_back(t);
    }
  }
  // (before the table's head: a run without a porous material has no matrix to profile)
  bool any_porous = false;
  if (const auto m = run.cas.find("material"); m != run.cas.end() && m->is_array())
    for (const auto& e : *m) any_porous = any_porous || (e.is_object() && e.value("porous", false) == true);
  if (!any_porous)
    throw std::runtime_error(run.json_path + ": the run's case has no porous [[material]]: head-profile reads the "
                                             "matrix's psi, theta and saturation");
  const char ax = "xyz"[o.up.axis];
  const std::string axis_name = fmt::format("{}{}", o.up.sign > 0 ? "+" : "-", ax);
  say("run: %s (%zu of %zu snapshots); elevation e along %s, layers of dx = %.6g m\n", run.dir.c_str(),
              picked.size(), run.snapshots.size(), axis_name.c_str(), o.dx);
  say("%11s %7s %11s %11s %15s %11s\n", "time [s]", "layers", "e_low [m]", "e_high [m]", "psi range [m]", "water table");
  std::string csv = "time,elevation_m,n,psi_mean_m,psi_sd_m,theta_mean,saturation_mean,head_mean_m\n";
  nlohmann::json snaps = nlohmann::json::array();
  for (std::size_t k : picked) {
    const std::string& path = run.snapshots[k].second;
    const Snapshot s = read_listed_snapshot(run, k);
    const std::vector<std::uint8_t> porous = porous_flags(s, run, path);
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
    say("%11.6g %7zu %11.6g %11.6g %15s %11s\n", s.time, p.layers.size(), p.layers.front().elevation,
                p.layers.back().elevation, range.c_str(), table.c_str());
    snaps.push_back({{"time", s.time}, {"snapshot", path},
                     {"water_table", std::isfinite(p.water_table) ? nlohmann::json(p.water_table) : nlohmann::json()},
                     {"layers", layers}});
  }
  say("water table: the lowest e where the layer-mean psi crosses 0 going up (none: no such crossing)\n");
  if (!c.csv.empty()) write_output(c.csv, csv);
  if (!c.json.empty()) {
    nlohmann::json j = {{"run", run.dir}, {"up_axis", axis_name}, {"dx", o.dx}, {"snapshots", snaps}};
    warnings.into(j);
    write_output(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

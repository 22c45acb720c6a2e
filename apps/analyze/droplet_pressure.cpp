// pfsph analyze droplet-pressure: the virial pressure (Eq. 4.15) and radius of a droplet in a snapshot.
#include "analyze/commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "analysis/droplet_pressure.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "cli_checks.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

// Fewer particles than this in the virial sphere: P_virial, a sum over them, is noisy.
constexpr std::size_t kFewCore = 100;

}  // namespace

namespace {

// One snapshot measured: the droplet, and what its numbers need said (solids near it, a
// small virial sphere, solids missing from a later snapshot).
// (each warning with its kind, so that a series says each kind once: their numbers differ)
enum class WarningKind { missing_solids, near_solids, small_core };
struct Measured {
  DropletPressure d;
  std::vector<std::pair<WarningKind, std::string>> warnings;
};

Measured measure_snapshot(Snapshot s, const std::string& snap_path, CaseConfig cfg, double fraction,
                          double core_radius, FirstSnapshotCache* first = nullptr) {
  Measured m;
  evaluate_schedules(cfg, s.time);  // (s_ff, c at the snapshot's time)
  // (the solids' materials give their s_sf: without the array, material 0)
  require_materials(s, snap_path, cfg.materials.size(), "the s_sf of their wall forces");
  if (const std::string w = add_first_snapshot_solids(s, snap_path, cfg, first); !w.empty())
    m.warnings.emplace_back(WarningKind::missing_solids, w);
  for (std::size_t i = 0; i < s.material.size(); ++i)
    if (s.type[i] != 0 && s.material[i] >= cfg.materials.size())
      throw std::runtime_error(fmt::format("{}: particle {} has material index {}, but the case has {} [[material]]",
                                           snap_path, i, s.material[i], cfg.materials.size()));
  DropletPressureOptions o;
  o.core_fraction = fraction;
  o.core_radius = core_radius;
  try {
    m.d = measure_droplet_pressure(particles_of(s), cfg, o);
  } catch (const NoDropletError& e) {  // (a series leaves such a snapshot out)
    throw NoDropletError(snap_path + ": " + e.what());
  } catch (const EmptyVirialSphereError& e) {
    throw std::runtime_error(fmt::format(
        "{} (t = {:.6g} s): {} ({}): no P_virial to measure; {} takes in more particles (100 or more for a steady "
        "P_virial)",
        snap_path, s.time, e.what(),
        core_radius > 0 ? fmt::format("--core-radius {:g}", core_radius) : fmt::format("--core-fraction {:g}", fraction),
        core_radius > 0 ? "a larger --core-radius (at most R_eq)"
                        : "a larger --core-fraction (default 0.5, at most 1) or a --core-radius (m, at most R_eq)"));
  } catch (const std::exception& e) {
    throw std::runtime_error(snap_path + ": " + e.what());
  }
  const DropletPressure& d = m.d;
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
    m.warnings.emplace_back(WarningKind::near_solids, fmt::format("{} solid particles lie within {:.4g} m of the droplet's centre: Eq. 4.15 and "
                                     "Young-Laplace are for a free droplet (no solid, no gravity; Chapter 4.3.1), so "
                                     "P_virial and sigma here include the wall's forces",
                                     touching, reach));
  if (d.n_core < kFewCore)
    m.warnings.emplace_back(WarningKind::small_core, fmt::format("the virial sphere (r_v = {:.4g} m, {}) holds {} particles, fewer than {}: "
                                     "P_virial (Eq. 4.15), a sum over them, is noisy, and so is sigma; a larger "
                                     "{} averages over more",
                                     d.r_v,
                                     core_radius > 0 ? fmt::format("--core-radius {:g}", core_radius)
                                                     : fmt::format("{:g} R_eq", fraction),
                                     d.n_core, kFewCore,
                                     core_radius > 0 ? "--core-radius (at most R_eq)"
                                                     : "--core-fraction (default 0.5, at most 1)"));
  return m;
}

nlohmann::json values_of(const DropletPressure& d) {
  return {{"n_fluid", d.n_fluid}, {"n_left_out", d.n_left_out}, {"R_eq", d.R_eq},
          {"R_volume", d.R_volume}, {"r_v", d.r_v}, {"n_core", d.n_core},
          {"P_virial", d.P_virial}, {"P_eos_mean", d.P_eos_mean},
          {"rho_mean_core", d.rho_mean_core}, {"sigma_estimate", d.sigma_estimate}};
}

// A series stopped by one snapshot's error: the error, then that the table printed above is
// cut short there and that no output file was written.
std::string stopped_series_text(const std::string& error, std::size_t rows, std::size_t in_window,
                                const DropletPressureSeriesCli& c) {
  const bool files = !c.csv.empty() || !c.json.empty();
  return fmt::format("{} [the series stopped there: the table above holds {} rows, of the window's {} snapshots{}]", error,
                     rows, in_window, files ? "; no --csv or --json was written" : "");
}

}  // namespace

int analyze_droplet_pressure(const std::string& snap_path, const std::string& case_path, double fraction,
                             double core_radius, const std::string& json, const std::string& csv) {
  check_outputs({{"--json", json}, {"--csv", csv}}, snapshot_inputs(snap_path, case_path));
  Snapshot s = read_snapshot(snap_path);
  const double t = s.time;
  Snapshot s_time;  // (whether it has its TIME, for the warning: s is moved)
  s_time.has_time = s.has_time;
  const Measured m = measure_snapshot(std::move(s), snap_path, case_of_snapshot(snap_path, case_path, t), fraction,
                                      core_radius);  // (the case with the overrides in force at its time)
  const DropletPressure& d = m.d;
  say("snapshot: %s (t = %.6g s)\n", snap_path.c_str(), t);
  say("droplet: %zu fluid particles (the largest cluster; %zu other fluid particles left out), centre "
              "(%.6g, %.6g, %.6g) m\n",
              d.n_fluid, d.n_left_out, d.centre[0], d.centre[1], d.centre[2]);
  say("R_eq (from the radius of gyration): %.5g m; volume-equivalent radius: %.5g m\n", d.R_eq, d.R_volume);
  say("virial sphere r_v: %.5g m (%zu particles)\n", d.r_v, d.n_core);
  say("P_virial (Eq. 4.15): %.2f Pa; mean EOS pressure: %.1f Pa; mean density %.1f kg/m^3\n",
              d.P_virial, d.P_eos_mean, d.rho_mean_core);
  say("sigma = R_eq P/2 (single droplet): %.4g N/m\n", d.sigma_estimate);
  Warnings warnings;
  warnings.add(missing_time_warning(s_time, snap_path));
  for (const auto& kind_text : m.warnings) warnings.add(kind_text.second);
  nlohmann::json j = values_of(d);
  j["snapshot"] = snap_path;
  j["time"] = t;
  warnings.into(j);
  // (the CSV in the order of docs/analysis.md, "One snapshot")
  write_outputs(j, json, csv,
                {"snapshot", "time", "n_fluid", "n_left_out", "R_eq", "R_volume", "r_v", "n_core", "P_virial",
                 "P_eos_mean", "rho_mean_core", "sigma_estimate"});
  return 0;
}

// Over a run: the droplet of every snapshot in the window, and the window's mean P_virial,
// its scatter and drift, and sigma from the means (Young-Laplace, Eq. 4.14). One snapshot of a
// breathing droplet is one phase of its oscillation (docs/validation.md, section 1): the
// young-laplace study averages 16.
int analyze_droplet_pressure_series(const DropletPressureSeriesCli& c) {
  check_window(c.t_from, c.t_to);
  const RunSeries run = load_run_series(c.run);
  std::vector<std::pair<std::string, std::string>> in = run.inputs();
  in.emplace_back("--case", c.case_path);
  check_outputs({{"--json", c.json}, {"--csv", c.csv}}, in);
  std::vector<std::size_t> window;  // (indices into run.snapshots)
  for (std::size_t k = 0; k < run.snapshots.size(); ++k)
    if (run.snapshots[k].first >= c.t_from && run.snapshots[k].first <= c.t_to) window.push_back(k);
  require_snapshots_in_window(run, c.run, c.t_from, c.t_to);
  RunCases cases(run.snapshots[0].second, c.case_path);
  say("run: %s (%zu snapshots, %zu in the window)\n", run.dir.c_str(), run.snapshots.size(), window.size());
  say("%12s %8s %11s %11s %7s %12s %12s %12s\n", "t_s", "n_fluid", "R_eq_m", "r_v_m", "n_core",
              "P_virial_Pa", "P_eos_Pa", "sigma_N_m");
  std::string table = "time,n_fluid,n_left_out,R_eq,R_volume,r_v,n_core,P_virial,P_eos_mean,rho_mean_core,"
                      "sigma_estimate\n";
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> ts, ps, rs, sigmas;
  // (each kind of warning once: its first text, and how many snapshots gave it)
  std::vector<std::tuple<WarningKind, std::string, std::size_t>> warned;
  FirstSnapshotCache first;  // (the solids of the run's first snapshot, read once)
  std::size_t no_droplet = 0;  // (snapshots without a droplet of at least 10 particles)
  std::size_t measured = 0;    // (rows printed)
  for (const std::size_t k : window) {
    const std::string& path = run.snapshots[k].second;
    Snapshot s = read_listed_snapshot(run, k);
    const double t = s.time;
    // (a run fed by a source has no droplet yet in its first snapshots: left out, counted, as
    // contact-angle leaves out those before the droplet lands; so is one whose fluid holds no
    // cluster of 10 particles, spray or scattered drops)
    if (std::count(s.type.begin(), s.type.end(), 0) < 10) {
      ++no_droplet;
      continue;
    }
    Measured m;
    try {
      m = measure_snapshot(std::move(s), path, cases.at(t), c.fraction, c.core_radius, &first);
    } catch (const NoDropletError&) {
      ++no_droplet;
      continue;
    } catch (const std::exception& e) {  // (the table printed so far is cut short: say so)
      throw std::runtime_error(stopped_series_text(e.what(), measured, window.size(), c));
    }
    const DropletPressure& d = m.d;
    say("%12.6g %8zu %11.5g %11.5g %7zu %12.2f %12.1f %12.5g\n", t, d.n_fluid, d.R_eq, d.r_v, d.n_core,
                d.P_virial, d.P_eos_mean, d.sigma_estimate);
    table += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", num(t), d.n_fluid, d.n_left_out, num(d.R_eq),
                         num(d.R_volume), num(d.r_v), d.n_core, num(d.P_virial), num(d.P_eos_mean),
                         num(d.rho_mean_core), num(d.sigma_estimate));
    nlohmann::json row = values_of(d);
    row["time"] = t;
    row["snapshot"] = path;
    rows.push_back(row);
    ts.push_back(t);
    ps.push_back(d.P_virial);
    ++measured;
    rs.push_back(d.R_eq);
    sigmas.push_back(d.sigma_estimate);
    for (const auto& [kind, w] : m.warnings) {
      auto it = std::find_if(warned.begin(), warned.end(), [&](const auto& e) { return std::get<0>(e) == kind; });
      if (it == warned.end()) warned.emplace_back(kind, w, 1);
      else ++std::get<2>(*it);
    }
  }
  const std::size_t n = ps.size();
  if (n == 0)
    throw std::runtime_error(fmt::format("{}: no snapshot of the {} in the window holds a droplet: none has a "
                                         "cluster of at least 10 fluid particles ({}, or a run that has its water)",
                                         c.run, window.size(),
                                         std::isfinite(c.t_to) ? "a later --to" : "a later --from"));
  if (no_droplet > 0)
    say("left out: %zu snapshot%s without a droplet of at least 10 fluid particles (no droplet yet, or "
                "scattered fluid)\n",
                no_droplet, no_droplet == 1 ? "" : "s");
  auto mean = [](const std::vector<double>& v) {
    double a = 0;
    for (double x : v) a += x;
    return a / double(v.size());
  };
  const double p_mean = mean(ps), r_mean = mean(rs), t_mean = mean(ts);
  double var = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < n; ++k) {
    var += (ps[k] - p_mean) * (ps[k] - p_mean);
    sxx += (ts[k] - t_mean) * (ts[k] - t_mean);
    sxy += (ts[k] - t_mean) * (ps[k] - p_mean);
  }
  // The standard error over snapshots that the droplet's breathing correlates (period ~0.3 ms
  // against snapshots every 0.04 ms in the young-laplace study): sd / sqrt(n_eff), n_eff from
  // the lag-1 autocorrelation (effective_sample_size), not sd / sqrt(n).
  const double n_eff = effective_sample_size(ps);
  const double p_sd = n > 1 ? std::sqrt(var / double(n - 1)) : NAN, p_se = n > 1 ? p_sd / std::sqrt(n_eff) : NAN;
  // (the least-squares slope times the window's span: how far P_virial moved over it)
  const double drift = n > 1 && sxx > 0 ? sxy / sxx * (ts.back() - ts.front()) : NAN;
  const double sigma = 0.5 * r_mean * p_mean, sigma_se = 0.5 * r_mean * p_se;
  say("window: t = %.6g .. %.6g s, %zu snapshots\n", ts.front(), ts.back(), n);
  say("P_virial: mean %.2f Pa, standard deviation %.3g Pa, standard error %.3g Pa (over %.3g effective "
              "samples of %zu, from the lag-1 autocorrelation), drift %.3g Pa over the window\n",
              p_mean, p_sd, p_se, n_eff, n, drift);
  say("R_eq: mean %.5g m; sigma = R_eq P/2 (Eq. 4.14) from the means: %.5g N/m (standard error %.2g)\n",
              r_mean, sigma, sigma_se);
  Warnings warnings;
  for (const auto& [kind, w, count] : warned)
    warnings.add(count > 1 ? fmt::format("{} (at the first of {} snapshots that gave it)", w, count) : w);
  if (n > 1 && std::abs(drift) > 2 * p_sd)
    warnings.add(fmt::format("P_virial drifts by {:.3g} Pa over the window, more than twice its scatter "
                             "({:.3g} Pa): the droplet is not at rest there; a later --from",
                             drift, p_sd));
  if (!c.csv.empty()) write_output(c.csv, table);
  if (!c.json.empty()) {
    nlohmann::json j = {{"run", run.dir},          {"t_from", ts.front()},   {"t_to", ts.back()},
                        {"n_snapshots", n},        {"n_without_droplet", no_droplet},        {"P_virial_mean", p_mean}, {"P_virial_sd", p_sd},
                        {"P_virial_se", p_se},     {"P_virial_n_eff", n_eff}, {"P_virial_drift", drift}, {"R_eq_mean", r_mean},
                        {"sigma", sigma},          {"sigma_se", sigma_se},    {"series", rows}};
    warnings.into(j);
    write_outputs(j, c.json, "");
  }
  return 0;
}

}  // namespace pfsph::cli

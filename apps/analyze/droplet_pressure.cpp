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
#include <vector>

#include "analysis/droplet_pressure.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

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


// Fewer particles than this in the virial sphere: P_virial, a sum over them, is noisy.
constexpr std::size_t kFewCore = 100;

}  // namespace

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
  if (d.n_core < kFewCore)
    warnings.push_back(fmt::format("the virial sphere (r_v = {:.4g} m, {}) holds {} particles, fewer than {}: "
                                   "P_virial (Eq. 4.15), a sum over them, is noisy, and so is sigma; a larger "
                                   "{} averages over more",
                                   d.r_v,
                                   core_radius > 0 ? fmt::format("--core-radius {:g}", core_radius)
                                                   : fmt::format("{:g} R_eq", fraction),
                                   d.n_core, kFewCore,
                                   core_radius > 0 ? "--core-radius (at most R_eq)"
                                                   : "--core-fraction (default 0.5, at most 1)"));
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
  // (the CSV in the order of docs/analysis.md, "One snapshot")
  write_outputs(j, json, csv,
                {"snapshot", "time", "n_fluid", "n_left_out", "R_eq", "R_volume", "r_v", "n_core", "P_virial",
                 "P_eos_mean", "rho_mean_core", "sigma_estimate"});
  return 0;
}

}  // namespace pfsph::cli

// pfsph analyze velocity-bands: the fluid velocity of a snapshot in bands of distance from a plane.
#include "analyze/commands.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "analysis/velocity_bands.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

int analyze_velocity_bands(const BandsCli& c) {
  check_outputs({{"--json", c.json}, {"--csv", c.csv}}, snapshot_inputs(c.snapshot, ""));
  const Snapshot s = read_snapshot(c.snapshot);
  Warnings warnings;
  warnings.add(missing_time_warning(s, c.snapshot));  // (its time, reported, is 0 then)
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
  say("snapshot: %s (t = %.6g s), %zu fluid particles, fastest %.4g m/s\n", c.snapshot.c_str(), s.time,
              r.size(), fastest);
  say("bands %s the plane %s = %.6g m; v_away: mean velocity away from the plane; v_across: mean speed along it\n",
              c.side.c_str(), c.axis.c_str(), c.plane);
  say("%12s %12s %9s %12s %12s %12s\n", "near_m", "far_m", "n", "v_away", "v_across", "speed_max");
  nlohmann::json jb = nlohmann::json::array();
  std::string table = "near_m,far_m,n,v_away,v_across,speed_max\n";
  for (const VelocityBand& b : bands) {
    say("%12.5g %12.5g %9zu %12.5g %12.5g %12.5g\n", b.near, b.far, b.n, b.v_away, b.v_across, b.speed_max);
    jb.push_back({{"near_m", b.near}, {"far_m", b.far}, {"n", b.n}, {"v_away", b.v_away},
                  {"v_across", b.v_across}, {"speed_max", b.speed_max}});
    table += fmt::format("{},{},{},{},{},{}\n", b.near, b.far, b.n, b.v_away, b.v_across,
                         b.speed_max);
  }
  if (!c.json.empty()) {
    nlohmann::json j = {{"snapshot", c.snapshot}, {"time", s.time}, {"axis", c.axis}, {"plane", c.plane},
                        {"side", c.side}, {"n_fluid", r.size()}, {"speed_max", fastest}, {"bands", jb}};
    warnings.into(j);
    write_output(c.json, json_text(j));
  }
  if (!c.csv.empty()) write_output(c.csv, table);
  return 0;
}

}  // namespace pfsph::cli

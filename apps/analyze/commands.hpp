#pragma once
// The `pfsph analyze` commands: each one's options (filled by main's CLI wiring) and the
// function that runs it (one file each in apps/analyze/; 0 on success, an error throws).
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace pfsph::cli {

// analyze contact-angle of one snapshot (contact_angle.cpp).
int analyze_contact_angle(const std::string& snap_path, const std::string& case_path, double surface_y,
                          bool surface_given, const std::string& json, const std::string& csv);

// analyze contact-angle over a run: the angle's history (contact_angle.cpp).
struct ContactAngleSeriesCli {
  std::string run, case_path, json, csv;
  double surface_y = 0, t_from = -INFINITY, t_to = INFINITY;
  bool surface_given = false;
};
int analyze_contact_angle_series(const ContactAngleSeriesCli& c);

// analyze droplet-pressure (droplet_pressure.cpp).
int analyze_droplet_pressure(const std::string& snap_path, const std::string& case_path, double fraction,
                             double core_radius, const std::string& json, const std::string& csv);
// analyze droplet-pressure over a run: each snapshot's, and the window's means (droplet_pressure.cpp).
struct DropletPressureSeriesCli {
  std::string run, case_path, json, csv;
  double fraction = 0.5, core_radius = 0;
  double t_from = -INFINITY, t_to = INFINITY;
};
int analyze_droplet_pressure_series(const DropletPressureSeriesCli& c);

// analyze velocity-bands (velocity_bands.cpp).
struct BandsCli {
  std::string snapshot, axis = "y", side = "below", json, csv;
  double plane = 0;
  std::vector<double> edges;
};
int analyze_velocity_bands(const BandsCli& c);

// analyze front (front.cpp).
struct FrontCli {
  std::string run, flow = "-y", width = "x", csv, json, fronts_csv, tips_csv;
  int sections = 20;
  double origin = NAN, plane = NAN, width_lo = NAN, width_hi = NAN;
  double aperture = NAN, Q = NAN;  // NaN: not given (the run's fracture's b, its one inflow's Q)
  double t_from = -INFINITY, t_to = INFINITY, link = 0, phi_deg = NAN;
  double front_from = NAN, front_to = NAN;  // fit window by the front: fractions of the way to the plane
  double mu = NAN, rho = NAN, g = NAN, dx = NAN;
  std::size_t min_cluster = 1, tip_min = 8;
  bool no_plane = false, no_tips = false, flow_given = false;
};
int analyze_front(const FrontCli& c);

// analyze sliding (sliding.cpp).
struct SlidingCli {
  std::string run, direction, csv, json;
  double sigma = 0.07314, mu = NAN, rho = NAN, g = NAN, alpha = NAN, dx = NAN;
  double t_from = -INFINITY, t_to = INFINITY;
  bool largest = false;
};
int analyze_sliding_cli(const SlidingCli& c);

// analyze roughness (roughness.cpp).
struct RoughnessCli {
  std::string file, format = "auto", normal = "y", face = "first", type, json;
  double dx = 0;
  bool no_periodic = false;
};
int analyze_roughness_cli(const RoughnessCli& c);

// analyze head-profile (head_profile.cpp).
struct HeadProfileCli {
  std::string run, axis, csv, json;
  std::vector<double> at;  // snapshot times (the nearest snapshot each); empty: all
};
int analyze_head_profile_cli(const HeadProfileCli& c);

// analyze infiltration (infiltration.cpp).
struct InfiltrationCli {
  std::string run, axis, csv, series_csv, json;
  double surface = NAN, wet = 0.5, at = NAN, Q = 0;
  std::vector<double> lat_lo, lat_hi;  // two values each, or empty
  bool no_snapshots = false;
};
int analyze_infiltration_cli(const InfiltrationCli& c);

// analyze wetting-state: Cassie or Wenzel from the gaps' fill under a droplet on a rough
// surface, of one snapshot or over a run (wetting_state.cpp).
struct WettingStateCli {
  std::string input, case_path, json, csv;   // input: a snapshot, or a run directory (or its .pvd)
  double surface_y = NAN, depth = NAN;       // NaN: not given (the case's surface body's)
  double t_from = -INFINITY, t_to = INFINITY;
};
int analyze_wetting_state(const WettingStateCli& c);
int analyze_wetting_state_series(const WettingStateCli& c);

}  // namespace pfsph::cli

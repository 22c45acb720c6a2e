#pragma once
// What the dissertation's matrix studies report (Chapter 6.3.3-6.5), measured from a run's
// snapshots and series.csv (`pfsph analyze infiltration`):
//
// Per snapshot (porous particles: solids of a porous material):
//   - the matrix-saturation summary: water in the matrix V0 sum Theta (water_matrix_theta:
//     not series.csv's water_matrix, V0 sum W), the mean and largest
//     effective saturation Se, the fraction of porous particles wetted (Se >= a threshold);
//   - the infiltration depth of the wetting front: the depth below the matrix surface of the
//     deepest wetted porous particle's lower face (its centre + dx/2), overall (depth_max)
//     and as the mean over lateral columns of width dx (depth_mean; a column with no wetted
//     particle counts 0), measured along a depth axis pointing into the matrix;
//   - the water level above the surface: the water of the fluid particles above the surface
//     and over the plan, V0 sum Theta_f / A (the ponded depth of Fig. 6.8), and the top of
//     the highest such particle (its centre + dx/2) above the surface; the water above the
//     surface beside the plan apart.
// Per series.csv row:
//   - the outflow volume (sinks, `removed_volume`) and mass (rho0 times it);
//   - the outflow ratio eta = 1 - Q_out/Q (Eq. 6.29), Q_out the volume that left divided by
//     the time, i.e. eta = 1 - V_out/(Q t) with Q t the volume the sources were asked for
//     (`requested_volume`), or Q t from a given Q;
//   - the arrival time at the outlet: the first row with an outflow (the arrival lies
//     between the row before and this one).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "analysis/front_tracking.hpp"  // AxisDirection
#include "core/vec3.hpp"

namespace pfsph {

struct InfiltrationOptions {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  AxisDirection down{1, -1};     // into the matrix; depth s = sign * x[axis] - surface
  double surface = nan;          // s of the matrix surface (required)
  double dx = 0;                 // particle spacing, m (required)
  double v0 = 0;                 // particle volume m0/rho0, m^3 (required)
  double wet_saturation = 0.5;   // Se at or above which a porous particle is wetted
  // Plan extent across the depth axis (the two other axes in increasing order): columns and
  // the area A of the water level. Required.
  double lateral_lo[2] = {nan, nan}, lateral_hi[2] = {nan, nan};
  // A periodic lateral axis: its period (> 0) and lower face. Particles are wrapped into
  // [face, face + period) first: between neighbour rebuilds a run holds them up to a skin's
  // drift outside the domain (README, the snapshots). 0: not periodic.
  double lateral_period[2] = {0, 0}, lateral_face[2] = {0, 0};
};

// One snapshot's particles as the analysis needs them.
struct InfiltrationFrame {
  double time = 0;
  const std::vector<Vec3>* position = nullptr;
  const std::vector<std::uint8_t>* type = nullptr;     // 0 fluid, else solid
  const std::vector<std::uint8_t>* porous = nullptr;   // per particle: 1 porous solid
  const std::vector<float>* theta = nullptr;           // Theta (fluid: Theta_f)
  const std::vector<float>* saturation = nullptr;      // Se (porous)
};

struct InfiltrationSample {
  double time = 0;
  std::size_t n_fluid = 0, n_porous = 0, n_wet = 0;
  double water_fluid = 0;        // V0 sum Theta_f, m^3
  double water_matrix_theta = 0;  // V0 sum Theta over porous particles, m^3 (series.csv's water_matrix is V0 sum W)
  double saturation_mean = 0;    // mean Se of the porous particles (NaN without any)
  double saturation_max = 0;
  double wet_fraction = 0;       // n_wet / n_porous
  double depth_max = 0;          // m below the surface; 0 when nothing is wetted
  double depth_mean = 0;         // m, mean over the lateral columns
  double level = 0;              // m, water above the surface over the plan area
  double level_max = 0;          // m, top of the highest fluid particle above the surface over the plan; 0 if none
  double water_above = 0;        // m^3, water of the fluid particles above the surface, over the plan
  double water_above_outside = 0;  // m^3, that of those above the surface beside the plan (not in level)
};

// Throws std::invalid_argument naming the option when the options are incomplete.
InfiltrationSample measure_infiltration(const InfiltrationFrame& f, const InfiltrationOptions& o);

struct OutflowSample {
  double time = 0;
  double requested = 0;       // m^3 the sources were asked for (Q t)
  double injected = 0;        // m^3 inserted
  double outflow = 0;         // m^3 removed at sinks
  double eta = std::numeric_limits<double>::quiet_NaN();  // Eq. 6.29; NaN while nothing was requested
  double water_fluid = 0, water_matrix = 0, drift = 0;
};

struct OutflowResult {
  std::vector<OutflowSample> samples;
  double arrival = std::numeric_limits<double>::quiet_NaN();         // first row with outflow
  double arrival_after = std::numeric_limits<double>::quiet_NaN();   // the row before it
  double max_abs_drift = 0;
};

// From the series columns (equal lengths). `Q` > 0 replaces the requested volume by Q t.
OutflowResult outflow_series(const std::vector<double>& time, const std::vector<double>& requested,
                             const std::vector<double>& injected, const std::vector<double>& outflow,
                             const std::vector<double>& water_fluid, const std::vector<double>& water_matrix,
                             const std::vector<double>& drift, double Q = 0);

// Linear interpolation of eta at time t over the samples (NaN outside their range).
double eta_at(const OutflowResult& r, double t);

}  // namespace pfsph

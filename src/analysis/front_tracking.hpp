#pragma once
// Fluid-front tracking in a fracture (dissertation §5.3.1, Eq. 5.22–5.27; §5.3.3, Eq. 5.31–5.36).
// Plain data in (snapshot times, fluid positions and velocities), numbers out; no I/O.
//
// Frame: the flow axis (with its sign, e.g. -y: fluid runs towards smaller y) and a width axis
// across the fracture plane. The travel distance of a point r is  s = sign (a . r - origin),
// a the flow axis's unit vector (the coordinate axis, or `flow_vector` for an inclined
// fracture's in-plane length direction), origin the inlet coordinate along it. The width
// [width_lo, width_hi) is split into n equal sections.
//
// Front (Eq. 5.24): per snapshot and section, z = the largest s of the fluid particles in the
// section ("the maximum fluid front position into the direction of flow"). A section without
// fluid has its front at the inlet, z = 0. With min_cluster > 1, particles of clusters smaller
// than min_cluster (spray, single detached particles; linked at distance `link`) are ignored;
// the default 1 counts every particle, as the dissertation does. Clusters are linked across the
// periodic faces of `periodic` (minimum image).
//
// Section velocity v_sec^i: the least-squares slope of z_i(t) over the snapshots in
// [t_from, t_to] (Eq. 5.24 applied over the window, robust to snapshot noise); v_chord^i is
// Eq. 5.24 taken literally over the window ends, (z(t1) - z(t0)) / (t1 - t0).
// Mean (Eq. 5.25): v_mean = (1/n) sum_i v_sec^i. Spread: s = sqrt((1/n) sum_i (v_sec^i - v_mean)^2)
// (population standard deviation over the n sections; the dissertation does not say 1/n or
// 1/(n-1)); s_rel = s / v_mean.
//
// Arrival at a plane (coordinate along the flow axis): the first time the front reaches it,
// linearly interpolated between the last snapshot before and the first at or past it; per
// section and for the whole fracture (largest front). A front already at or past the plane in
// the first frame arrives at that frame's time, flagged (arrived_at_first).
//
// Periodic axes along the flow: when the flow direction has a component along a periodic axis,
// fluid leaving through the face comes back in upstream; add() refuses a frame (naming the axis
// and domain.periodic) with fluid within max(link, dx) of that face, where its distance from
// the inlet is unknown. Clear of the face, the positions are the unwrapped ones.
//
// Fracture numbers (given aperture b > 0; Q > 0 for q): width d = width_hi - width_lo,
// specific discharge q = Q / (b d) (Eq. 5.26; the transcript's "h" is the aperture: Q = 5.06e-4
// m^3/s gives q = 2.53 m/s at b = 2 mm, d = 10 cm), normalised velocity v* = v_mean / b
// (Eq. 5.27, 1/s), parallel-plate permeability k = b^2/12 and K_s = k rho g / mu (Eq. 5.23);
// the front is expected unstable for q < K_s cos(phi) (Eq. 5.22).
//
// Fingertips (§5.3.3, the inputs of Eq. 5.31–5.36): "finger tips ... elongated droplets or
// slugs". Per snapshot in the window, every cluster of at least tip_min_particles fluid
// particles whose trailing end is detached from the inlet (trail s > link) is one fingertip
// observation: its length along the flow L_tip = lead - trail + dx (the particle-centre extent
// plus one cell), its width extent, and its velocity v = the mean flow-direction velocity of
// its particles (when velocities are given). A cluster straddling a periodic face is measured
// contiguous (unwrap_at_widest_gap): its width extent and centre are those of the one body, the
// centre within the period; one that wraps all the way round the periodic width has the
// period as its width and no centre (NaN). Scaled for Fig. 5.8: v_hat = v / (K_s k_r cos phi)
// with k_r = 1 (fully saturated tips) and L_tip cos(phi). Fluid still joined to the inlet
// (fingers, films) has no delimited tip and is not counted. The dissertation does not state
// how it measured L_tip; this is the definition used here.
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "analysis/clusters.hpp"
#include "core/vec3.hpp"

namespace pfsph {

struct AxisDirection {
  int axis = 1;       // 0 x, 1 y, 2 z
  double sign = -1;   // +1 or -1
};

// "x", "+x", "-y", ... Throws std::invalid_argument naming the text otherwise.
AxisDirection parse_axis_direction(const std::string& text);
// "x", "y" or "z"; throws std::invalid_argument otherwise.
int parse_axis(const std::string& text);

struct FrontOptions {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  static constexpr double inf = std::numeric_limits<double>::infinity();
  AxisDirection flow{1, -1};
  // The flow axis's direction when it is not a coordinate axis (an inclined fracture's
  // in-plane length direction, unit or not; flow.sign still gives the direction of flow along
  // it); zero: the coordinate axis flow.axis. Must be perpendicular to the width axis.
  Vec3 flow_vector{};
  int width_axis = 0;
  PeriodicLengths periodic;       // the run's periodic axes: clusters link across their faces
  int sections = 20;              // n (the dissertation: 20 sections of 0.5 cm)
  double width_lo = nan, width_hi = nan;  // section range along width_axis, m (required)
  double origin = nan;            // inlet coordinate along the flow axis, m (required)
  double plane = nan;             // arrival-plane coordinate along the flow axis, m; NaN: none
  double t_from = -inf, t_to = inf;  // fit window, s
  // Fit window by the front's position (needs the plane): fractions of the way from the inlet
  // to the plane, NaN for none. The window starts at the first frame (of those in
  // [t_from, t_to]) whose front (front_max; a dry fracture's is 0) has reached front_from of
  // the way, and ends at the last frame before the first one whose front is past front_to.
  // Fingertips are then found in every frame of [t_from, t_to] and kept for the window's.
  double front_from = nan, front_to = nan;
  std::size_t min_cluster = 1;    // front ignores clusters with fewer particles (needs link)
  double link = 0;                // cluster linking distance, m; 0: no clusters (no fingertips)
  bool want_tips = true;          // fingertips (with link > 0); false: link serves min_cluster only
  // The run's inflow boxes (lo, hi): a cluster with a particle within `link` of one is joined to
  // its source, not a detached fingertip (a pour source fills its box from the bottom up).
  std::vector<std::pair<Vec3, Vec3>> sources;
  double dx = 0;                  // particle spacing, m (fingertip length offset)
  std::size_t tip_min_particles = 8;
  // A section holds water (FrontSample::wet_fraction) with at least this many fluid particles
  // between 25 % and 75 % of the way from the inlet to the plane.
  std::size_t wet_min_particles = 5;
  // Fracture numbers (Eq. 5.22, 5.23, 5.26, 5.27); used where > 0.
  double aperture = 0;            // b, m
  double Q = 0;                   // injection rate, m^3/s
  double mu = 1.296e-3, rho = 1000, g = 9.81;  // Pa s, kg/m^3, m/s^2
  double cos_phi = 1;             // phi: fracture inclination from the vertical
};

struct FrontSample {
  double time = 0;
  std::vector<double> front;      // per section: z_i (m from the inlet); NaN where dry
  double front_max = FrontOptions::nan;  // largest z over all sections (NaN if all dry)
  std::size_t n_fluid = 0;        // fluid particles given
  std::size_t n_counted = 0;      // of which inside the width range and not filtered out
  // Share of the sections holding water (wet_min_particles or more) in the middle half of the
  // way to the plane, away from the inlet's film and the outlet's pool: Chapter 5.3.1's "about
  // 50 % of the fracture is saturated" at the unstable flux. NaN without a plane.
  double wet_fraction = FrontOptions::nan;
};

struct SectionStats {
  double lo = 0, hi = 0;          // width range of the section, m
  double v_sec = 0;               // least-squares slope of z(t) over the window, m/s
  double v_chord = 0;             // (z(t1) - z(t0)) / (t1 - t0), m/s
  double arrival = FrontOptions::nan;  // s; NaN: front never reached the plane
  bool arrived_at_first = false;  // the section's front was already at/past the plane at frame 0
                                  // (arrival is then that frame's time, not a crossing)
  std::size_t n_wet = 0;          // window snapshots in which the section holds fluid
  double front_first = FrontOptions::nan, front_last = FrontOptions::nan;  // z at the window ends (NaN if dry), m
};

struct Fingertip {
  double time = 0;
  std::size_t n = 0;              // particles
  double lead = 0, trail = 0;     // s of the leading and trailing particle, m
  double length = 0;              // L_tip = lead - trail + dx, m
  double width = 0;               // extent along the width axis + dx, m
  double centre_width = 0;        // mean width coordinate, m
  double velocity = FrontOptions::nan;  // mean flow-direction velocity, m/s
  double v_hat = FrontOptions::nan;     // velocity / (K_s cos phi)
  double length_cos_phi = 0;      // L_tip cos(phi), m
};

struct FrontResult {
  std::vector<FrontSample> samples;   // every frame, in time order
  std::vector<SectionStats> sections;
  std::size_t n_window = 0;           // frames in the fit window
  double t0 = 0, t1 = 0;              // first and last window time, s
  double front_t0 = FrontOptions::nan, front_t1 = FrontOptions::nan;  // front_max at t0 and t1, m
  double v_mean = 0, s = 0, s_rel = 0;             // Eq. 5.25 and spread, from v_sec
  double v_chord_mean = 0, s_chord = 0;            // the same from v_chord
  double plane_distance = FrontOptions::nan;       // plane's s, m
  double arrival = FrontOptions::nan;              // whole fracture, s
  bool arrived_at_first = false;      // the front was already at/past the plane at frame 0
  double width = 0;                   // d, m
  double q = FrontOptions::nan;       // Eq. 5.26, m/s
  double v_norm = FrontOptions::nan;  // Eq. 5.27, 1/s
  double K_s = FrontOptions::nan;     // Eq. 5.23 with k = b^2/12, m/s
  double q_over_Ks_cos_phi = FrontOptions::nan;    // < 1: unstable front expected (Eq. 5.22)
  std::vector<Fingertip> tips;        // window frames only
  double tip_mean_length = FrontOptions::nan, tip_mean_velocity = FrontOptions::nan,
         tip_mean_v_hat = FrontOptions::nan;
};

// Feed frames in increasing time order, then finish(). Memory: one FrontSample per frame plus
// the fingertips; positions are not kept.
class FrontTracker {
 public:
  // Throws std::invalid_argument for bad options (sections < 1, width_hi <= width_lo, origin
  // not finite, flow axis == width axis or a flow_vector not perpendicular to it, min_cluster >
  // 1 without link, t_to < t_from, a period not a finite number >= 0, a flow along a periodic
  // axis with neither link nor dx, front_from/front_to outside [0, 1], front_to <= front_from,
  // or either without a plane).
  explicit FrontTracker(const FrontOptions& opt);
  // velocity: per fluid particle (same size as fluid) or nullptr. Throws std::invalid_argument
  // for a time not after the previous frame's, mismatched sizes, or fluid at the periodic face
  // of an axis the flow runs along (see above).
  void add(double time, const std::vector<Vec3>& fluid, const std::vector<Vec3>* velocity = nullptr);
  // Throws std::runtime_error when fewer than two frames lie in the window (by time, and by the
  // front where front_from/front_to are given) or no frame held any counted fluid.
  FrontResult finish() const;
  const FrontOptions& options() const { return opt_; }
  // The flow coordinate a . r of a point (s = flow.sign (coordinate - origin)).
  double coordinate(const Vec3& r) const { return dot(axis_, r); }

 private:
  std::vector<const FrontSample*> front_window(const std::vector<const FrontSample*>& win, double to_plane) const;
  FrontOptions opt_;
  std::vector<FrontSample> samples_;
  std::vector<Fingertip> tips_;
  Vec3 axis_;                // unit vector of the flow coordinate
  double K_s_ = FrontOptions::nan;
  std::size_t n_small_ = 0;  // particles in the width range dropped by min_cluster
};

// Least-squares slope of y over x; throws std::invalid_argument for < 2 points or constant x.
double least_squares_slope(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace pfsph

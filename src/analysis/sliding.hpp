#pragma once
// Sliding droplets on an inclined surface (dissertation §4.10, Eq. 4.28–4.30). Plain data in
// (snapshot times, fluid positions, velocities, densities), numbers out; no I/O.
//
// Per snapshot: centroid c(t) of the fluid (equal particle masses) and the mean particle
// velocity u(t). Along the downhill unit vector e: position x = c . e, velocity by central
// differences of x between neighbouring snapshots (one-sided at the ends) and from the
// particles, u . e.
// The window: the snapshots in [t_from, t_to] on which the droplet touches a solid (SlidingSample::gap
// within contact_reach, the pairwise force's reach h); snapshots with the droplet in the air (a fall
// before it lands, a bounce) are left out of it and counted.
// Over the window: v = the mean of u . e over its snapshots (of the differenced velocity when no
// particle velocities are given); also the least-squares slope of x(t), the drift dv/dt
// (least-squares slope of u . e) over the window and over its later half (drift_late), with
// drift_rel = drift (t1 - t0) / v, the relative change of v across the window, and v_end, the
// mean velocity of its last quarter of snapshots.
// Steadiness (SlidingState): pinned when the droplet moves less than half a particle spacing
// over the window at v, or when it has come to rest by the window's end (|v_end| <= 0.2 |v|: it
// moved, then stopped: e.g. fell, landed and pinned); else steady when the acceleration, the larger
// of |drift| and |drift_late| (the later half: a velocity that rises, then falls, has a small
// drift), is at most 0.1 g_along (g_along the gravity along e that drives the slide; under a drag
// linear in v, dv/dt = g_along (1 - v/v_inf), that is v within 10 % of its terminal velocity: a
// bound on the acceleration itself, not on its product with the window's length, so that neither
// a shorter nor a later window makes an accelerating droplet steady) and the velocity changes by
// at most 30 % across the window at that acceleration (drift_rel_max <= 0.3: a slow droplet,
// creeping, against a large g_along). Without g_along (no gravity along e) the latter alone.
// Otherwise accelerating or decelerating, by the sign of that acceleration.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "analysis/clusters.hpp"
#include "core/vec3.hpp"

namespace pfsph {

struct SlidingSample {
  double time = 0;
  std::size_t n = 0;
  Vec3 centroid;
  Vec3 mean_velocity;
  bool has_velocity = false;
  double volume_measured = std::numeric_limits<double>::quiet_NaN();  // N m0/rho_core, m^3
  // The smallest distance from a fluid particle to a solid particle (SolidProximity::nearest):
  // +inf when none lies within its reach, NaN when not known (no solids given).
  double gap = std::numeric_limits<double>::quiet_NaN();
};

// velocity, density: per particle (same size as positions) or nullptr. particle_mass m0 (kg)
// is needed with density. Throws std::invalid_argument for no particles or size mismatches.
SlidingSample sliding_sample(double time, const std::vector<Vec3>& positions,
                             const std::vector<Vec3>* velocity = nullptr,
                             const std::vector<double>* density = nullptr, double particle_mass = 0);

// PeriodicLengths (analysis/clusters.hpp): a periodic domain's lengths. unwrap_near moves each
// position to its periodic image nearest `reference`, so that a droplet that has crossed a
// periodic face is one contiguous body and its centroid moves on past the face;
// periodic_centre gives a reference for a first snapshot (the circular mean on each periodic axis).
void unwrap_near(std::vector<Vec3>& positions, Vec3 reference, const PeriodicLengths& p);
Vec3 periodic_centre(const std::vector<Vec3>& positions, const PeriodicLengths& p);

// The solid particles of a run (they do not move), for the distance of the fluid to them: a
// hashed cell grid of cell size `reach`; on the periodic axes of `p` the distance is the
// minimum image's. Throws std::invalid_argument for reach <= 0.
class SolidProximity {
 public:
  SolidProximity() = default;
  SolidProximity(const std::vector<Vec3>& solids, double reach, const PeriodicLengths& p = {});
  bool empty() const { return pts_.empty(); }
  double reach() const { return reach_; }
  // The smallest distance from any of `points` to a solid when it is at most reach(), else +inf.
  double nearest(const std::vector<Vec3>& points) const;

 private:
  double reach_ = 0;
  PeriodicLengths p_;
  std::vector<Vec3> pts_;  // (the solids, wrapped into the period, with their images near the faces)
  std::vector<std::uint32_t> start_, index_;  // (cells: a hash of the cell's indices to a range of index_)
  std::size_t buckets_ = 0;
  std::size_t bucket(long i, long j, long k) const;
};

struct SlidingOptions {
  static constexpr double inf = std::numeric_limits<double>::infinity();
  Vec3 direction{1, 0, 0};        // downhill; normalised by analyze_sliding
  double sigma = 0.07314;         // surface tension, N/m
  double mu = 1.296e-3;           // Pa s
  double rho = 1000;              // kg/m^3
  double g = 9.81;                // m/s^2
  double alpha_deg = 0;           // inclination from the horizontal
  double particle_volume = 0;     // m0 / rho0 = dx^3, m^3 (> 0)
  double t_from = -inf, t_to = inf;
  // Snapshots whose gap exceeds contact_reach (m; the pairwise force's reach h) show the droplet
  // in the air and are left out of the window; 0: no such check.
  double contact_reach = 0;
  // The run's gravity along e (m/s^2), the drive of the slide, for the steadiness test; <= 0: none.
  double g_along = 0;
};

// The steadiness test's bounds (see the top of this file).
inline constexpr double kSteadyAccelFraction = 0.1;  // |dv/dt| <= this g_along
inline constexpr double kSteadyDriftRel = 0.3;       // |dv/dt| (t1 - t0) <= this |v|
inline constexpr double kStoppedFraction = 0.2;      // |v_end| <= this |v|: come to rest

enum class SlidingState { steady, accelerating, decelerating, pinned };
const char* to_string(SlidingState s);

struct SlidingPoint {
  double time = 0;
  std::size_t n = 0;
  Vec3 centroid;
  double position = 0;            // c . e, m
  double v_centroid = 0;          // d(c . e)/dt by differences, m/s
  double v_particles = std::numeric_limits<double>::quiet_NaN();  // u . e, m/s
  double v_cross = std::numeric_limits<double>::quiet_NaN();      // |u - (u . e) e|, m/s
  double gap = std::numeric_limits<double>::quiet_NaN();          // SlidingSample::gap, m
  bool airborne = false;          // gap > contact_reach: the droplet touches no solid
};

struct SlidingResult {
  std::vector<SlidingPoint> series;
  std::size_t n_window = 0;
  double t0 = 0, t1 = 0;
  double v = 0;                   // the mean velocity over the window (steady: the steady velocity), m/s
  double v_centroid_fit = 0;      // least-squares slope of c . e over the window, m/s
  double drift = 0;               // dv/dt over the window, m/s^2
  double drift_rel = 0;
  double drift_late = 0;          // dv/dt over the window's later half (t >= (t0 + t1)/2), m/s^2
  double accel = 0;               // drift or drift_late, the larger in magnitude, m/s^2
  double accel_rel = std::numeric_limits<double>::quiet_NaN();  // accel / g_along (NaN: no g_along)
  double drift_rel_max = 0;       // |accel| (t1 - t0) / |v|
  double v_end = 0;               // mean velocity of the window's last n_end snapshots, m/s
  std::size_t n_end = 0;          // max(1, ceil(n_window / 4))
  // Under a drag linear in v, dv/dt = g_along - v/tau: tau = v / (g_along - accel), where
  // 0 < accel < g_along (NaN otherwise), s
  double tau = std::numeric_limits<double>::quiet_NaN();
  SlidingState state = SlidingState::steady;
  bool moves_little = false;      // pinned because |v| (t1 - t0) < dx/2 (else, if pinned, come to rest)
  // Snapshots in [t_from, t_to] with the droplet in the air, left out of the window: their times.
  std::vector<double> airborne_times;
  std::size_t n_particles = 0;    // N in the first window snapshot
  double volume = 0;              // N m0 / rho0, m^3
  double volume_measured = std::numeric_limits<double>::quiet_NaN();
  double Ca = 0, Bo = 0, Bo_measured = std::numeric_limits<double>::quiet_NaN();
  double sin_alpha = 0, Bo_sin_alpha = 0;
};

// Throws std::invalid_argument for a zero direction or non-positive sigma, mu, rho, g,
// particle_volume; std::runtime_error for fewer than two snapshots in the window (with fluid,
// and with the droplet on the surface), times not increasing.
SlidingResult analyze_sliding(const std::vector<SlidingSample>& samples, const SlidingOptions& opt);

// Downhill direction and inclination from gravity g and the surface's outward normal n: the
// tangential part of g, e = (g - (g.n) n)/|...|, and alpha = asin(|g - (g.n) n| / |g|).
// Returns false (and leaves the outputs) when the surface is horizontal (|tangential g| tiny).
bool downhill_from_gravity(Vec3 g, Vec3 normal, Vec3& direction, double& alpha_deg);

}  // namespace pfsph

#pragma once
// Sliding droplets on an inclined surface (dissertation §4.10, Eq. 4.28–4.30). Plain data in
// (snapshot times, fluid positions, velocities, densities), numbers out; no I/O.
//
// Per snapshot: centroid c(t) of the fluid (equal particle masses) and the mean particle
// velocity u(t). Along the downhill unit vector e: position x = c . e, velocity by central
// differences of x between neighbouring snapshots (one-sided at the ends) and from the
// particles, u . e.
// Steady velocity over the window [t_from, t_to]: v = the mean of u . e over the window
// snapshots (of the differenced velocity when no particle velocities are given); also the
// least-squares slope of x(t) and the drift dv/dt (least-squares slope of u . e), with
// drift_rel = drift (t1 - t0) / v, the relative change of v across the window (steady: ~0).
// Ca = mu v / sigma (Eq. 4.29); Bo = rho g V^(2/3) / sigma (Eq. 4.30) with V the equilibrium
// droplet volume N m0 / rho0 = N dx^3 (N fluid particles in the first window snapshot); Bo_measured
// uses V = N m0 / rho_core of that snapshot instead (when densities are given), rho_core the
// mean density of the particles within R_g/2 of the centroid (R_g = sqrt(5/3 <|r - c|^2>)):
// the interior's, since the summation density is deficient at the free surface. Eq. 4.28 is
// linear in Bo sin(alpha), alpha the inclination from the horizontal.
#include <cstddef>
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
};

struct SlidingPoint {
  double time = 0;
  std::size_t n = 0;
  Vec3 centroid;
  double position = 0;            // c . e, m
  double v_centroid = 0;          // d(c . e)/dt by differences, m/s
  double v_particles = std::numeric_limits<double>::quiet_NaN();  // u . e, m/s
  double v_cross = std::numeric_limits<double>::quiet_NaN();      // |u - (u . e) e|, m/s
};

struct SlidingResult {
  std::vector<SlidingPoint> series;
  std::size_t n_window = 0;
  double t0 = 0, t1 = 0;
  double v = 0;                   // steady velocity, m/s
  double v_centroid_fit = 0;      // least-squares slope of c . e over the window, m/s
  double drift = 0;               // dv/dt over the window, m/s^2
  double drift_rel = 0;
  std::size_t n_particles = 0;    // N in the first window snapshot
  double volume = 0;              // N m0 / rho0, m^3
  double volume_measured = std::numeric_limits<double>::quiet_NaN();
  double Ca = 0, Bo = 0, Bo_measured = std::numeric_limits<double>::quiet_NaN();
  double sin_alpha = 0, Bo_sin_alpha = 0;
};

// Throws std::invalid_argument for a zero direction or non-positive sigma, mu, rho, g,
// particle_volume; std::runtime_error for fewer than two snapshots in the window, times not
// increasing.
SlidingResult analyze_sliding(const std::vector<SlidingSample>& samples, const SlidingOptions& opt);

// Downhill direction and inclination from gravity g and the surface's outward normal n: the
// tangential part of g, e = (g - (g.n) n)/|...|, and alpha = asin(|g - (g.n) n| / |g|).
// Returns false (and leaves the outputs) when the surface is horizontal (|tangential g| tiny).
bool downhill_from_gravity(Vec3 g, Vec3 normal, Vec3& direction, double& alpha_deg);

}  // namespace pfsph

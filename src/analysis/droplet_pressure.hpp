#pragma once
// Pressure inside a droplet from the virial (Eq. 4.15, spec §3):
//   P_T = 1/(2 d V_r) sum_i sum_j r_ij . f_ij,   d = 3,  V_r = 4/3 pi r_v^3
// over particles i within r_v of the droplet centre, f_ij the pair forces of the pressure
// and pairwise-force terms (viscosity vanishes at rest). The transcript prints
// 1/(8 r_v^3); 2 d V_r = 8 pi r_v^3 — the pi is lost in the transcript.
// The EOS pressure alone is no measure of the Laplace pressure in this model (spec §3,
// "What to expect"), so both are reported.
#include <stdexcept>
#include <vector>

#include "core/particles.hpp"
#include "io/case_config.hpp"

namespace pfsph {

struct DropletPressureOptions {
  double core_fraction = 0.5;  // r_v = core_fraction * R_eq (the spec's advice: well inside the skin)
  double core_radius = 0;      // if > 0: r_v in m, overrides core_fraction
  // (r_v must lie in (0, R_eq]: std::invalid_argument otherwise)
};

struct DropletPressure {
  double centre[3] = {0, 0, 0};
  std::size_t n_fluid = 0;     // the droplet's particles: the largest cluster (linked at 1.5 dx)
  std::size_t n_left_out = 0;  // fluid particles outside it (other droplets, shed particles)
  double R_gyration = 0;      // sqrt(5/3 <|r-c|^2>): the radius of a uniform sphere, m
  double R_volume = 0;        // (3 N m / (4 pi rho_c))^(1/3), rho_c the mean density within R_g/2, m
  double R_eq = 0;            // the radius used: R_gyration
  double r_v = 0;             // virial sphere radius, m
  std::size_t n_core = 0;     // particles inside r_v
  double P_virial = 0;        // Pa
  double P_eos_mean = 0;      // mean EOS pressure inside r_v, Pa
  double rho_mean_core = 0;   // kg/m^3
  double sigma_estimate = 0;  // R_eq P_virial / 2 (Young–Laplace, Eq. 4.14), N/m
};

// No droplet to measure: fewer than 10 fluid particles, or no cluster of at least 10.
struct NoDropletError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// No particle of the droplet within the virial sphere r_v of its centre (a sphere smaller
// than the particle spacing): the message gives r_v and R_eq; the caller names the options.
struct EmptyVirialSphereError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The droplet is the largest connected cluster of the fluid (links of 1.5 dx, across the
// periodic faces of the case's domain by the minimum image); its centre is the mean of its
// particles on their unwrapped positions (the droplet's alone: other fluid does not move the
// cut), and the distances from it are minimum-image ones. Throws NoDropletError when the
// largest cluster has fewer than 10 particles, EmptyVirialSphereError when no particle lies
// within r_v.
// `p` holds local particles only (e.g. read from a snapshot); densities are recomputed
// from the positions.
DropletPressure measure_droplet_pressure(const Particles& p, const CaseConfig& cfg,
                                         const DropletPressureOptions& opt = {});

// Effective number of independent samples of a series x_1..x_n (a droplet's breathing makes
// neighbouring snapshots correlated): n_eff = n (1 - r1) / (1 + r1), r1 the lag-1
// autocorrelation sum_k (x_k - m)(x_k+1 - m) / sum_k (x_k - m)^2, clamped to [1, n]; n for a
// constant series (and for n < 3, where r1 says nothing). The standard error of the mean is
// then sd / sqrt(n_eff).
double effective_sample_size(const std::vector<double>& x);

}  // namespace pfsph

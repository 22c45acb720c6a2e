#pragma once
// Roughness statistics of a height field h(x, z) on an nx x nz node lattice (index i + nx k,
// x fastest, spacing dx): the Hurst exponent from the power spectrum, and the
// height-difference correlation.
//
// measure_hurst: radially averaged power spectrum. The mean is removed, the 2-D DFT taken
// (core/fft.hpp, any size), and ln |H(q)|^2 averaged in 20 logarithmic bins of |q|; a straight
// line fitted to (mean ln |q|, mean ln |H|^2) over the bins, each weighted by its number of
// modes, gives the slope -(2 + 2 zeta) of a self-affine surface's spectrum
// C(q) ~ q^-(2 + 2 zeta), so zeta = -slope / 2 - 1.
// Scaling range fitted: 4 <= |k| <= n / 4 with |k| = |q| n dx / (2 pi) the ring number and
// n = min(nx, nz) (256 x 256: wavelengths from 64 dx down to 4 dx). The three lowest rings
// (few modes, hence noisy, and the ones a finite or windowed sample distorts) and the upper
// half of the band (lattice and interpolation effects near the Nyquist wavenumber, the corners
// of the Brillouin zone) are left out. The averaging of ln |H|^2 (not |H|^2) has a constant
// bias (Euler's gamma for exponentially distributed periodograms) that drops out of the slope.
//
// By default h is taken as one period of a periodic surface (what self_affine_field makes and
// the walls of a periodic domain are). For a non-periodic sample set `periodic = false`: a
// separable Hann window then suppresses the leakage of the edge discontinuity (which would
// otherwise add a q^-3-like background and pull zeta towards 0.5), at the cost of a noisier
// estimate.
//
// Why not the height-difference correlation: on a finite lattice its log-log slope is biased
// by the finite size for large zeta (the correction decays only like (r / L)^(2 - 2 zeta)) and
// by the lattice cut-off for small zeta; on 256 x 256 fields the slope over r = 2..16 dx is
// about 0.53 / 0.72 / 0.81 for zeta = 0.5 / 0.75 / 0.9. hdc_hurst() fits it anyway, for
// comparison with the literature's real-space estimates.
#include <string>
#include <vector>

namespace pfsph {

struct RoughnessOptions {
  bool periodic = true;          // false: Hann window against edge leakage
  double k_min = 4;              // lowest ring fitted (in units of the fundamental 2 pi / (n dx))
  double k_max_fraction = 0.25;  // highest ring fitted, as a fraction of n = min(nx, nz)
};

struct HurstFit {
  double zeta = 0;         // -slope / 2 - 1 (spectrum) or the slope (height differences)
  double slope = 0;        // fitted log-log slope
  double lo = 0, hi = 0;   // fitted range: |q| in 1/m (spectrum) or lag r in m (differences)
  int points = 0;          // bins / lags in the fit
};

// Throws std::invalid_argument when h.size() != nx nz, nx or nz < 16 (too small for a
// scaling range), dx <= 0, or h is constant.
HurstFit fit_hurst_spectrum(const std::vector<double>& h, int nx, int nz, double dx,
                            const RoughnessOptions& opt = {});

// Hurst exponent of h (periodic, default options): fit_hurst_spectrum(h, nx, nz, dx).zeta.
double measure_hurst(const std::vector<double>& h, int nx, int nz, double dx);

// Height-difference correlation C(r) = <(h(p + r e) - h(p))^2>^(1/2), lag r in nodes, over
// both lattice directions e = x, z: with `periodic`, every node pairs with the node r further
// on, wrapping around; without, only pairs inside the field (lag r < nx, nz).
double height_difference_rms(const std::vector<double>& h, int nx, int nz, int r,
                             bool periodic = false);

// Log-log slope of C(r) over (about 12) logarithmically spaced lags r_min..r_max nodes,
// non-periodic pairs. See the caveat above.
HurstFit hdc_hurst(const std::vector<double>& h, int nx, int nz, double dx, int r_min,
                   int r_max);

// A height field read off a set of particles on a cubic lattice (an exported surface or
// fracture body, `pfsph analyze roughness`): the particles are binned into columns along
// `normal_axis` (0, 1, 2 = x, y, z) on the lattice of spacing dx spanned by the two other axes
// (the lower-numbered one is the field's x, i fastest), and each column's run of particles is
// walked from the low end. `face` "first": the upper face (largest coordinate) of the first
// contiguous run from below (neighbours closer than 1.5 dx), e.g. a surface body's top or the
// lower wall of a fracture; "last": the lower face (smallest coordinate) of the last run, e.g.
// a fracture's upper wall. Heights are particle-centre coordinates, so they are multiples of
// dx. Throws std::invalid_argument for an empty set, dx <= 0, an unknown face, or a column of
// the lattice rectangle without particles (the field must be complete).
struct HeightField {
  std::vector<double> h;     // nx * nz heights (m), index i + nx k
  int nx = 0, nz = 0;
  double dx = 0;
  double x0 = 0, z0 = 0;     // coordinates of node (0, 0) along the field's two axes
};

HeightField height_field_from_points(const std::vector<double>& x, const std::vector<double>& y,
                                     const std::vector<double>& z, int normal_axis, double dx,
                                     const std::string& face = "first");

}  // namespace pfsph

#include "geometry/self_affine.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>
#include <string>

#include "core/fft.hpp"

namespace pfsph {

namespace {

using cplx = std::complex<double>;

// Uniform in (0, 1]: the top 53 bits of one draw, shifted off zero.
double uniform_open0(std::mt19937_64& rng) {
  return (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;
}

}  // namespace

std::vector<double> self_affine_field(const SelfAffineSpec& spec, int nx, int nz, double dx) {
  if (nx < 1 || nz < 1)
    throw std::invalid_argument("self_affine_field: nx and nz must be >= 1, got " +
                                std::to_string(nx) + " x " + std::to_string(nz));
  if (!(spec.zeta > 0 && spec.zeta < 1))
    throw std::invalid_argument("self_affine_field: zeta must lie in (0, 1), got " +
                                std::to_string(spec.zeta));
  if (!(dx > 0)) dx = 1.0;
  const std::size_t n = static_cast<std::size_t>(nx) * nz;

  // 1. White noise, standard normal by Box-Muller (both outputs used).
  std::mt19937_64 rng(spec.seed);
  std::vector<cplx> a(n);
  for (std::size_t i = 0; i < n; i += 2) {
    const double r = std::sqrt(-2.0 * std::log(uniform_open0(rng)));
    const double t = 2 * M_PI * uniform_open0(rng);
    a[i] = r * std::cos(t);
    if (i + 1 < n) a[i + 1] = r * std::sin(t);
  }

  // 2.-4. Filter the spectrum by |q|^-(1 + zeta).
  dft2(a, nx, nz, false);
  const double qx0 = 2 * M_PI / (nx * dx), qz0 = 2 * M_PI / (nz * dx);
  for (int k = 0; k < nz; ++k) {
    const int kz = k <= nz / 2 ? k : k - nz;
    for (int i = 0; i < nx; ++i) {
      const int kx = i <= nx / 2 ? i : i - nx;
      const double qx = kx * qx0, qz = kz * qz0, q2 = qx * qx + qz * qz;
      a[i + static_cast<std::size_t>(k) * nx] *= q2 > 0 ? std::pow(q2, -(1 + spec.zeta) / 2) : 0.0;
    }
  }
  dft2(a, nx, nz, true);

  // 5. Zero mean, max |h| = delta.
  std::vector<double> h(n);
  double mean = 0;
  for (std::size_t i = 0; i < n; ++i) mean += (h[i] = a[i].real());
  mean /= static_cast<double>(n);
  double peak = 0;
  for (double& v : h) peak = std::max(peak, std::abs(v -= mean));
  const double scale = peak > 0 ? spec.delta / peak : 0.0;
  for (double& v : h) v *= scale;
  return h;
}

double periodic_bilinear(const std::vector<double>& h, int nx, int nz, double u, double w) {
  const double fu = std::floor(u), fw = std::floor(w);
  const double tu = u - fu, tw = w - fw;
  auto wrap = [](double f, int n) {
    long long i = static_cast<long long>(f) % n;
    return static_cast<std::size_t>(i < 0 ? i + n : i);
  };
  const std::size_t i0 = wrap(fu, nx), i1 = (i0 + 1) % nx;
  const std::size_t k0 = wrap(fw, nz), k1 = (k0 + 1) % nz;
  const std::size_t sx = static_cast<std::size_t>(nx);
  const double h00 = h[i0 + sx * k0], h10 = h[i1 + sx * k0];
  const double h01 = h[i0 + sx * k1], h11 = h[i1 + sx * k1];
  return (1 - tw) * ((1 - tu) * h00 + tu * h10) + tw * ((1 - tu) * h01 + tu * h11);
}

}  // namespace pfsph

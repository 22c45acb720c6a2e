#include "analysis/roughness.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "core/fft.hpp"

namespace pfsph {

namespace {

void check_field(const std::vector<double>& h, int nx, int nz, double dx) {
  if (nx < 16 || nz < 16)
    throw std::invalid_argument("roughness: the field must have at least 16 x 16 nodes, got " +
                                std::to_string(nx) + " x " + std::to_string(nz));
  if (h.size() != static_cast<std::size_t>(nx) * nz)
    throw std::invalid_argument("roughness: h has " + std::to_string(h.size()) +
                                " values, expected nx * nz = " +
                                std::to_string(static_cast<std::size_t>(nx) * nz));
  if (!(dx > 0)) throw std::invalid_argument("roughness: dx must be positive");
}

// Weighted least-squares slope of y(x) (unit weights when w is empty).
double slope_of(const std::vector<double>& x, const std::vector<double>& y,
                const std::vector<double>& w = {}) {
  auto wt = [&](std::size_t i) { return w.empty() ? 1.0 : w[i]; };
  double sw = 0, mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sw += wt(i), mx += wt(i) * x[i], my += wt(i) * y[i];
  mx /= sw, my /= sw;
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    sxy += wt(i) * (x[i] - mx) * (y[i] - my), sxx += wt(i) * (x[i] - mx) * (x[i] - mx);
  return sxy / sxx;
}

}  // namespace

HurstFit fit_hurst_spectrum(const std::vector<double>& h, int nx, int nz, double dx,
                            const RoughnessOptions& opt) {
  check_field(h, nx, nz, dx);
  const int n = std::min(nx, nz);
  const double k_lo = opt.k_min, k_hi = opt.k_max_fraction * n;
  if (!(k_lo >= 1 && k_hi > k_lo))
    throw std::invalid_argument("roughness: empty fit range of rings " + std::to_string(k_lo) +
                                ".." + std::to_string(k_hi));
  const std::size_t N = h.size();

  // Mean (periodic) or least-squares plane (non-periodic) removed; Hann window if non-periodic.
  std::vector<std::complex<double>> a(N);
  double mean = 0;
  for (double v : h) mean += v;
  mean /= static_cast<double>(N);
  double gx = 0, gz = 0;
  if (!opt.periodic) {
    double sx = 0, sz = 0, xx = 0, zz = 0;
    for (int k = 0; k < nz; ++k)
      for (int i = 0; i < nx; ++i) {
        const double u = i - (nx - 1) / 2.0, w = k - (nz - 1) / 2.0, d = h[i + std::size_t(nx) * k] - mean;
        sx += u * d, sz += w * d, xx += u * u, zz += w * w;
      }
    gx = sx / xx, gz = sz / zz;
  }
  double variance = 0;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      double d = h[i + std::size_t(nx) * k] - mean;
      if (!opt.periodic) {
        d -= gx * (i - (nx - 1) / 2.0) + gz * (k - (nz - 1) / 2.0);
        d *= (0.5 - 0.5 * std::cos(2 * M_PI * (i + 0.5) / nx)) *
             (0.5 - 0.5 * std::cos(2 * M_PI * (k + 0.5) / nz));
      }
      variance += d * d;
      a[i + std::size_t(nx) * k] = d;
    }
  if (!(variance > 0)) throw std::invalid_argument("roughness: the height field is flat");
  dft2(a, nx, nz, false);

  // ln |H|^2 averaged in logarithmic bins of the ring number.
  constexpr int kBins = 20;
  const double l0 = std::log(k_lo), l1 = std::log(k_hi);
  std::vector<double> sum_lk(kBins, 0), sum_lp(kBins, 0);
  std::vector<int> count(kBins, 0);
  for (int k = 0; k < nz; ++k) {
    const double kz = (k <= nz / 2 ? k : k - nz) * double(n) / nz;
    for (int i = 0; i < nx; ++i) {
      const double kx = (i <= nx / 2 ? i : i - nx) * double(n) / nx;
      const double ring = std::sqrt(kx * kx + kz * kz);
      if (ring < k_lo || ring > k_hi) continue;
      const double p = std::norm(a[i + std::size_t(nx) * k]);
      if (!(p > 0)) continue;
      const double lk = std::log(ring);
      const int b = std::min(kBins - 1, static_cast<int>((lk - l0) / (l1 - l0) * kBins));
      sum_lk[b] += lk, sum_lp[b] += std::log(p), ++count[b];
    }
  }
  // Each bin weighted by its number of modes: the variance of a bin's mean ln |H|^2 is
  // (pi^2 / 6) / count for exponentially distributed periodogram values.
  std::vector<double> x, y, w;
  for (int b = 0; b < kBins; ++b)
    if (count[b] > 0)
      x.push_back(sum_lk[b] / count[b]), y.push_back(sum_lp[b] / count[b]), w.push_back(count[b]);
  if (x.size() < 3) throw std::invalid_argument("roughness: fewer than 3 spectral bins to fit");
  HurstFit f;
  f.slope = slope_of(x, y, w);
  f.zeta = -f.slope / 2 - 1;
  f.lo = 2 * M_PI * k_lo / (n * dx);
  f.hi = 2 * M_PI * k_hi / (n * dx);
  f.points = static_cast<int>(x.size());
  return f;
}

double measure_hurst(const std::vector<double>& h, int nx, int nz, double dx) {
  return fit_hurst_spectrum(h, nx, nz, dx).zeta;
}

double height_difference_rms(const std::vector<double>& h, int nx, int nz, int r, bool periodic) {
  if (h.size() != static_cast<std::size_t>(nx) * nz || r < 1 ||
      (!periodic && (r >= nx || r >= nz)))
    throw std::invalid_argument("height_difference_rms: bad field size or lag");
  const std::size_t sx = static_cast<std::size_t>(nx);
  double sum = 0;
  std::size_t pairs = 0;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      if (periodic || i + r < nx) {
        const double d = h[(i + r) % nx + sx * k] - h[i + sx * k];
        sum += d * d, ++pairs;
      }
      if (periodic || k + r < nz) {
        const double d = h[i + sx * ((k + r) % nz)] - h[i + sx * k];
        sum += d * d, ++pairs;
      }
    }
  return std::sqrt(sum / static_cast<double>(pairs));
}

HurstFit hdc_hurst(const std::vector<double>& h, int nx, int nz, double dx, int r_min,
                   int r_max) {
  check_field(h, nx, nz, dx);
  if (r_min < 1 || r_max <= r_min || r_max >= std::min(nx, nz))
    throw std::invalid_argument("hdc_hurst: expected 1 <= r_min < r_max < min(nx, nz)");
  std::vector<double> x, y;
  int last = 0;
  constexpr int kLags = 12;
  for (int j = 0; j < kLags; ++j) {
    const int r = static_cast<int>(std::lround(r_min * std::pow(double(r_max) / r_min, j / (kLags - 1.0))));
    if (r == last) continue;
    last = r;
    const double c = height_difference_rms(h, nx, nz, r, false);
    if (!(c > 0)) throw std::invalid_argument("hdc_hurst: the height field is flat");
    x.push_back(std::log(r * dx)), y.push_back(std::log(c));
  }
  HurstFit f;
  f.slope = f.zeta = slope_of(x, y);
  f.lo = r_min * dx, f.hi = r_max * dx;
  f.points = static_cast<int>(x.size());
  return f;
}

namespace {
std::string shortest(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

HeightField height_field_from_points(const std::vector<double>& x, const std::vector<double>& y,
                                     const std::vector<double>& z, int normal_axis, double dx,
                                     const std::string& face) {
  if (x.empty() || x.size() != y.size() || x.size() != z.size())
    throw std::invalid_argument("roughness: no particles (or coordinate arrays of unequal length)");
  if (!(dx > 0)) throw std::invalid_argument("roughness: dx must be positive");
  if (normal_axis < 0 || normal_axis > 2) throw std::invalid_argument("roughness: normal axis must be 0, 1 or 2");
  if (face != "first" && face != "last")
    throw std::invalid_argument("roughness: face must be \"first\" or \"last\", got \"" + face + "\"");
  const std::vector<double>* c[3] = {&x, &y, &z};
  const int a = normal_axis == 0 ? 1 : 0, b = normal_axis == 2 ? 1 : 2;
  const std::vector<double>&u = *c[a], &w = *c[b], &n = *c[normal_axis];
  const double u0 = *std::min_element(u.begin(), u.end()), w0 = *std::min_element(w.begin(), w.end());
  const double u1 = *std::max_element(u.begin(), u.end()), w1 = *std::max_element(w.begin(), w.end());
  HeightField f;
  f.dx = dx, f.x0 = u0, f.z0 = w0;
  // Every column must hold a particle: a lattice of more columns than particles cannot be
  // covered, so it is refused before its columns are made (or the cast to int overflows).
  const double nx = std::round((u1 - u0) / dx) + 1, nz = std::round((w1 - w0) / dx) + 1;
  if (!(nx * nz <= double(u.size())))
    throw std::invalid_argument("the coordinates span " + shortest(nx) + " x " + shortest(nz) +
                                " columns at dx = " + shortest(dx) + " m: expected at most " +
                                std::to_string(u.size()) + " columns (one particle each at least)");
  f.nx = static_cast<int>(nx);
  f.nz = static_cast<int>(nz);
  std::vector<std::vector<double>> col(static_cast<std::size_t>(f.nx) * f.nz);
  for (std::size_t p = 0; p < u.size(); ++p) {
    const long i = std::lround((u[p] - u0) / dx), k = std::lround((w[p] - w0) / dx);
    col[i + static_cast<std::size_t>(f.nx) * k].push_back(n[p]);
  }
  f.h.resize(col.size());
  for (std::size_t q = 0; q < col.size(); ++q) {
    std::vector<double>& v = col[q];
    if (v.empty())
      throw std::invalid_argument("roughness: no particle in column (" + std::to_string(q % f.nx) + ", " +
                                  std::to_string(q / f.nx) + ") of the " + std::to_string(f.nx) + " x " +
                                  std::to_string(f.nz) + " lattice: the surface must cover the rectangle");
    std::sort(v.begin(), v.end());
    if (face == "first") {
      std::size_t j = 0;
      while (j + 1 < v.size() && v[j + 1] - v[j] < 1.5 * dx) ++j;
      f.h[q] = v[j];
    } else {
      std::size_t j = v.size() - 1;
      while (j > 0 && v[j] - v[j - 1] < 1.5 * dx) --j;
      f.h[q] = v[j];
    }
  }
  return f;
}

}  // namespace pfsph


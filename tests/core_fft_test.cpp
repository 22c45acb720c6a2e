// Any-length DFT (radix-2 and Bluestein) against the direct sum.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "core/fft.hpp"

using namespace pfsph;
using cplx = std::complex<double>;

namespace {

std::vector<cplx> direct(const std::vector<cplx>& x, int sign) {
  const std::size_t n = x.size();
  std::vector<cplx> X(n);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j) {
      const double a = sign * 2 * M_PI * static_cast<double>((j * k) % n) / n;
      X[k] += x[j] * cplx(std::cos(a), std::sin(a));
    }
  return X;
}

std::vector<cplx> noise(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<cplx> x(n);
  for (auto& v : x) v = {(rng() >> 11) * 0x1.0p-53 - 0.5, (rng() >> 11) * 0x1.0p-53 - 0.5};
  return x;
}

}  // namespace

TEST(Fft, MatchesTheDirectSumForEveryLength) {
  for (int n : {1, 2, 3, 5, 8, 12, 64, 100, 127, 250}) {
    SCOPED_TRACE(n);
    const std::vector<cplx> x = noise(n, n);
    Dft f(n);
    std::vector<cplx> X = x;
    f.forward(X.data());
    const std::vector<cplx> ref = direct(x, -1);
    for (int k = 0; k < n; ++k) EXPECT_LT(std::abs(X[k] - ref[k]), 1e-11 * n) << k;
    f.backward(X.data());  // unnormalised: n x
    for (int k = 0; k < n; ++k) EXPECT_LT(std::abs(X[k] / double(n) - x[k]), 1e-12 * n) << k;
  }
}

TEST(Fft, TwoDimensionalIsSeparable) {
  const int nx = 6, nz = 10;
  std::vector<cplx> a = noise(nx * nz, 3), b = a;
  dft2(b, nx, nz, false);
  for (int qz = 0; qz < nz; ++qz)
    for (int qx = 0; qx < nx; ++qx) {
      cplx s = 0;
      for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
          const double ang = -2 * M_PI * (double(qx * i) / nx + double(qz * k) / nz);
          s += a[i + nx * k] * cplx(std::cos(ang), std::sin(ang));
        }
      EXPECT_LT(std::abs(b[qx + nx * qz] - s), 1e-11);
    }
  dft2(b, nx, nz, true);
  for (int i = 0; i < nx * nz; ++i) EXPECT_LT(std::abs(b[i] / double(nx * nz) - a[i]), 1e-13);
}

#include "core/fft.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace pfsph {

namespace {

bool is_pow2(int n) { return n > 0 && (n & (n - 1)) == 0; }

void init_radix2(int L, std::vector<Dft::cplx>& tw) {
  tw.resize(L / 2);
  for (int j = 0; j < L / 2; ++j) {
    const double a = -2 * M_PI * j / L;
    tw[j] = {std::cos(a), std::sin(a)};
  }
}

void radix2(Dft::cplx* x, int L, const std::vector<Dft::cplx>& tw) {
  for (int i = 1, j = 0; i < L; ++i) {  // bit-reversal permutation
    int bit = L >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(x[i], x[j]);
  }
  for (int len = 2; len <= L; len *= 2) {
    const int half = len / 2, stride = L / len;
    for (int s = 0; s < L; s += len)
      for (int j = 0; j < half; ++j) {
        const Dft::cplx t = x[s + j + half] * tw[static_cast<std::size_t>(j) * stride];
        x[s + j + half] = x[s + j] - t;
        x[s + j] += t;
      }
  }
}

}  // namespace

Dft::Dft(int n) : n_(n) {
  if (n < 1) throw std::invalid_argument("Dft: length must be >= 1");
  if (is_pow2(n)) {
    init_radix2(n, tw_);
    return;
  }
  L_ = 1;
  while (L_ < 2 * n - 1) L_ *= 2;
  init_radix2(L_, tw_);
  chirp_.resize(n);
  for (int m = 0; m < n; ++m) {
    // exp(i pi m^2 / n), with m^2 reduced mod 2n so that the argument stays small.
    const std::uint64_t m2 =
        (static_cast<std::uint64_t>(m) * m) % (2 * static_cast<std::uint64_t>(n));
    const double a = M_PI * static_cast<double>(m2) / n;
    chirp_[m] = {std::cos(a), std::sin(a)};
  }
  kernel_.assign(L_, 0.0);
  kernel_[0] = chirp_[0];
  for (int m = 1; m < n; ++m) kernel_[m] = kernel_[L_ - m] = chirp_[m];
  radix2(kernel_.data(), L_, tw_);
  work_.resize(L_);
}

void Dft::forward(cplx* x) {
  if (L_ == 0) {
    radix2(x, n_, tw_);
    return;
  }
  // X_k = conj(b_k) sum_j (x_j conj(b_j)) b_(k-j), b_m = exp(i pi m^2 / n).
  std::fill(work_.begin(), work_.end(), 0.0);
  for (int m = 0; m < n_; ++m) work_[m] = x[m] * std::conj(chirp_[m]);
  radix2(work_.data(), L_, tw_);
  for (int m = 0; m < L_; ++m) work_[m] = std::conj(work_[m] * kernel_[m]);
  radix2(work_.data(), L_, tw_);  // inverse by conjugation: conj(FFT(conj(.))) / L
  const double inv_L = 1.0 / L_;
  for (int k = 0; k < n_; ++k) x[k] = std::conj(work_[k]) * inv_L * std::conj(chirp_[k]);
}

void Dft::backward(cplx* x) {
  for (int m = 0; m < n_; ++m) x[m] = std::conj(x[m]);
  forward(x);
  for (int m = 0; m < n_; ++m) x[m] = std::conj(x[m]);
}

void dft2(std::vector<std::complex<double>>& a, int nx, int nz, bool inverse) {
  if (a.size() != static_cast<std::size_t>(nx) * nz)
    throw std::invalid_argument("dft2: array size is not nx * nz");
  Dft fx(nx), fz(nz);
  for (int k = 0; k < nz; ++k) {
    Dft::cplx* row = a.data() + static_cast<std::size_t>(k) * nx;
    inverse ? fx.backward(row) : fx.forward(row);
  }
  std::vector<Dft::cplx> col(nz);
  for (int i = 0; i < nx; ++i) {
    for (int k = 0; k < nz; ++k) col[k] = a[i + static_cast<std::size_t>(k) * nx];
    inverse ? fz.backward(col.data()) : fz.forward(col.data());
    for (int k = 0; k < nz; ++k) a[i + static_cast<std::size_t>(k) * nx] = col[k];
  }
}

}  // namespace pfsph

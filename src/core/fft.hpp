#pragma once
// Discrete Fourier transforms of any length (self-affine surfaces, roughness analysis).
// Powers of two by an iterative radix-2 FFT; other lengths by Bluestein's chirp-z identity
// n k = (n^2 + k^2 - (k - n)^2) / 2, which turns the length-n DFT into a cyclic convolution
// of a power-of-two length L >= 2n - 1. O(n log n) for every n.
#include <complex>
#include <cstddef>
#include <vector>

namespace pfsph {

class Dft {
 public:
  using cplx = std::complex<double>;
  explicit Dft(int n);  // n >= 1
  int size() const { return n_; }
  // In place on n contiguous values: X_k = sum_j x_j exp(-2 pi i j k / n).
  void forward(cplx* x);
  // In place, unnormalised inverse: x_j = sum_k X_k exp(+2 pi i j k / n).
  void backward(cplx* x);

 private:
  int n_;
  int L_ = 0;  // Bluestein convolution length; 0 for a power of two
  std::vector<cplx> tw_, chirp_, kernel_, work_;
};

// 2-D transform of an nx x nz array stored x fastest (index i + nx k), along x then z;
// `inverse` selects the unnormalised backward transform.
void dft2(std::vector<std::complex<double>>& a, int nx, int nz, bool inverse);

}  // namespace pfsph

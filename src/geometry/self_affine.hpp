#pragma once
// Self-affine random height fields (spec §6, dissertation Chapter 5.3.2): rough fracture walls
// with Hurst exponent zeta, periodic in both lateral directions.
//
// Algorithm: Fourier filtering (spectral synthesis) on the exact nx x nz node lattice.
//   1. white noise w(i, k), independent standard normals drawn from std::mt19937_64(seed) in
//      the order i fastest, then k (own Box-Muller transform, so the field is the same with
//      every standard library);
//   2. its discrete Fourier transform W(q) on the nx x nz periodic lattice (core/fft.hpp:
//      radix-2, or Bluestein's algorithm for other lengths, so any nx, nz work exactly);
//   3. H(q) = W(q) |q|^-(1 + zeta), H(0) = 0, with q the physical wave vector
//      (2 pi kx / (nx dx), 2 pi kz / (nz dx)), kx, kz the signed frequencies: the power spectrum
//      is isotropic, C(q) ~ q^-(2 + 2 zeta), the spectrum of a self-affine surface with
//      <(h(r0 + r) - h(r0))^2>^1/2 ~ |r|^zeta;
//   4. h = real inverse transform (exactly real: W is Hermitian and the filter even);
//   5. h -= mean(h); h *= delta / max|h|.
// Because the lattice itself is the period, h(i + nx, k) = h(i, k + nz) = h(i, k): a wall on
// a periodic axis continues across the boundary without a seam.
//
// Delta convention: delta is the largest displacement of the surface from its mean plane,
// max over the nodes of |h| = delta exactly (the thesis' "initial maximum value Delta for the
// random displacement from a planar surface"). So the wall lies within mean +- delta whatever
// the seed, and its amplitude is proportional to delta. The RMS height is a seed- and
// size-dependent fraction of delta: on 256 x 256 nodes about 0.30 / 0.34 / 0.36 for
// zeta = 0.5 / 0.75 / 0.9 (mean of 8 seeds).
//
// This is not random midpoint displacement / successive random additions (Voss): those work
// on 2^n + 1 nodes and are not periodic on an arbitrary n x m lattice, and their "initial
// displacement" sets the amplitude only statistically. Here delta is the realised maximum.
#include <cstdint>
#include <vector>

namespace pfsph {

struct SelfAffineSpec {
  double zeta = 0.75;       // Hurst exponent, 0 < zeta < 1
  double delta = 0.0;       // max |h| (m), see above
  std::uint64_t seed = 1;   // std::mt19937_64 seed
};

// Height field h on nx x nz nodes, index i + nx * k (x fastest), node (i, k) at
// (i + 1/2) dx, (k + 1/2) dx from the field's corner. Zero mean, max |h| = spec.delta
// (all zero when nx = nz = 1). Deterministic in (spec, nx, nz); dx only sets the physical
// wave vectors and does not change h. Throws std::invalid_argument on nx, nz < 1 or
// zeta outside (0, 1). Cost O(nx nz log(nx nz)).
std::vector<double> self_affine_field(const SelfAffineSpec& spec, int nx, int nz, double dx);

// Bilinear interpolation of a periodic nx x nz field at fractional node coordinates (u, w)
// (node (i, k) at u = i, w = k), wrapping both ways: between the nodes the surface is the
// bilinear patch, so it stays within [min h, max h].
double periodic_bilinear(const std::vector<double>& h, int nx, int nz, double u, double w);

}  // namespace pfsph

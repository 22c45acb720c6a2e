#pragma once
// Smoothing kernels (spec §2). Plain-data structs with inline evaluation so that the CPU loop
// driver (and later a CUDA one) call the same code. Float arithmetic: these act on relative
// distances, where float is exact enough; sums over neighbours are accumulated in double.
#include <cmath>

namespace pfsph {

inline constexpr double kPi = 3.14159265358979323846;

// Wendland C2 in 3-D with compact support radius h (h is the cut-off, not h/2).
//   W(r,h) = 21/(2 pi h^3) (1-q)^4 (1+4q),  q = r/h < 1
struct WendlandC2 {
  float h = 0, inv_h = 0, norm = 0;  // norm = 21/(2 pi h^3)

  static WendlandC2 make(double h) {
    return {float(h), float(1.0 / h), float(21.0 / (2.0 * kPi * h * h * h))};
  }
  float W(float r) const {
    const float q = r * inv_h;
    const float a = q < 1.0f ? 1.0f - q : 0.0f;
    const float a2 = a * a;
    return norm * a2 * a2 * (1.0f + 4.0f * q);
  }
  // dW/dr = 21/(2 pi h^3) (-20 q (1-q)^3) / h  (<= 0)
  float dWdr(float r) const {
    const float q = r * inv_h;
    const float a = q < 1.0f ? 1.0f - q : 0.0f;
    return norm * inv_h * (-20.0f) * q * a * a * a;
  }
  // dW/dr / r = -20 norm/h^2 (1-q)^3: the pressure and viscous terms need dW/dr only over r,
  // and this form needs neither q nor a division.
  float dWdr_over_r(float r) const {
    const float q = r * inv_h;
    const float a = q < 1.0f ? 1.0f - q : 0.0f;
    return (-20.0f * norm * inv_h * inv_h) * (a * a * a);
  }
  float W0() const { return norm; }
};

// Cubic M4 spline scaled to W~(0) = 1 with compact support H (force shape of the pairwise
// force, spec §2; the continuous reading with q = 2r/H).
struct ForceSpline {
  float two_over_H = 0;
  static ForceSpline make(double H) { return {float(2.0 / H)}; }
  float eval(float r) const {
    const float q = r * two_over_H;
    const float inner = 1.0f - 1.5f * q * q + 0.75f * q * q * q;
    const float b = q < 2.0f ? 2.0f - q : 0.0f;
    const float outer = 0.25f * b * b * b;
    return q < 1.0f ? inner : outer;
  }
};

}  // namespace pfsph

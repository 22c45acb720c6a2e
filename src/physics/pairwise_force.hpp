#pragma once
// Pairwise (surface-tension and wetting) force, spec §3 (Tartakovsky–Meakin form):
//   F_ij = s_ij ( A W~(r_ij, h/2) + B W~(r_ij, h) ) e_ij,  A = 8, B = -1,  r_ij <= h
// s_ij = s_ff for a fluid partner, s_sf of the partner's material for a solid one.
// Positive F pushes i away from j (short-range repulsion, long-range attraction).
#include "physics/kernels.hpp"

namespace pfsph {

struct PairwiseForce {
  ForceSpline short_range, long_range;  // supports h/2 and h
  float A = 8.0f, B = -1.0f;
  float inv_h = 0;
  static PairwiseForce make(double h) {
    return {ForceSpline::make(0.5 * h), ForceSpline::make(h), 8.0f, -1.0f, float(1.0 / h)};
  }
  // Magnitude along e_ij per unit strength s_ij (N per N): multiply by s_ij. The reference
  // form, term by term as spec §2-3 write it.
  float shape_reference(float r) const { return A * short_range.eval(r) + B * long_range.eval(r); }
  // The same function for A = 8, B = -1 (the only values the model uses), evaluated as one
  // piecewise cubic in u = r/h: with q1 = 4u and q2 = 2u the two splines break at u = 1/4
  // and 1/2, so
  //   u < 1/4:        7 - 186 u^2 + 378 u^3
  //   1/4 <= u < 1/2: 15 - 96 u + 198 u^2 - 134 u^3
  //   1/2 <= u < 1:   -2 (1 - u)^3
  // (half the work of two spline evaluations in the force loop; tests check it against
  // shape_reference).
  float shape(float r) const {
    const float u = r * inv_h;
    const bool first = u < 0.25f;
    const float c1 = first ? 0.0f : -96.0f;
    const float c2 = first ? -186.0f : 198.0f;
    const float c3 = first ? 378.0f : -134.0f;
    const float c0 = first ? 7.0f : 15.0f;
    const float inner = c0 + u * (c1 + u * (c2 + u * c3));
    const float a = u < 1.0f ? 1.0f - u : 0.0f;
    const float outer = -2.0f * (a * a * a);
    return u < 0.5f ? inner : outer;
  }
};

}  // namespace pfsph

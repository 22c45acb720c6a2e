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

  static PairwiseForce make(double h) {
    return {ForceSpline::make(0.5 * h), ForceSpline::make(h), 8.0f, -1.0f};
  }
  // Magnitude along e_ij per unit strength s_ij (N per N): multiply by s_ij.
  float shape(float r) const { return A * short_range.eval(r) + B * long_range.eval(r); }
};

}  // namespace pfsph

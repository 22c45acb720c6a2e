#pragma once
// The pair conductivity of the Richards exchange (spec §4): one symmetric mean of the two
// sides' K_s k_r, so that every pair moves as much water out of one particle as into the
// other. Chosen per case with physics.richards_pair_conductivity.
#include <cmath>
#include <cstdint>

namespace pfsph {

// Which mean of the two sides' conductivities a pair uses (spec §4 allows these; all are
// symmetric in the two sides, so the water balance stays exact).
//   arithmetic (K_i + K_j)/2     — default; the wetter side dominates
//   harmonic   2 K_i K_j/(K_i + K_j) — the drier side dominates (~2 min(K_i, K_j))
//   geometric  sqrt(K_i K_j)     — in between
//   upstream   K of the side with the higher total head (the side water leaves); at equal
//              heads the pair moves nothing, and the arithmetic mean is used for the time step
enum class PairConductivity : std::uint8_t { arithmetic, harmonic, geometric, upstream };

// K_ij of a pair whose sides have conductivities a (of i) and b (of j) and total heads Hi, Hj.
// Swapping (a, Hi) with (b, Hj) gives the same float, bit for bit.
inline float pair_conductivity(PairConductivity mean, float a, float b, double Hi, double Hj) {
  switch (mean) {
    case PairConductivity::arithmetic: return 0.5f * (a + b);
    case PairConductivity::harmonic: {
      const float s = a + b;
      return s > 0.0f ? 2.0f * (a * b) / s : 0.0f;
    }
    case PairConductivity::geometric: return std::sqrt(a * b);
    case PairConductivity::upstream: return Hi > Hj ? a : (Hj > Hi ? b : 0.5f * (a + b));
  }
  return 0.5f * (a + b);
}

inline const char* pair_conductivity_name(PairConductivity mean) {
  switch (mean) {
    case PairConductivity::arithmetic: return "arithmetic";
    case PairConductivity::harmonic: return "harmonic";
    case PairConductivity::geometric: return "geometric";
    case PairConductivity::upstream: return "upstream";
  }
  return "arithmetic";
}

}  // namespace pfsph

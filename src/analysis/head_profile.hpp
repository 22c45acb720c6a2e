#pragma once
// The pressure-head profile of a porous matrix along the vertical (`pfsph analyze
// head-profile`; the psi(z) profiles of Chapter 6.3.1, Fig. 6.3): the porous particles of a
// snapshot binned by lattice layer along an "up" axis, and per layer the number of particles,
// the mean and standard deviation of the head psi, the mean water content Theta, saturation
// Se and total head H = psi + elevation; and the water table, the lowest elevation where the
// layer-mean head crosses 0 going up (saturated below, unsaturated above), linear between the
// two layers' centres.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "analysis/front_tracking.hpp"  // AxisDirection
#include "core/vec3.hpp"

namespace pfsph {

struct HeadProfileOptions {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  AxisDirection up{2, +1};  // elevation e = sign * x[axis]
  double dx = 0;            // layer thickness, the particle spacing (m); required
  double origin = nan;      // e of layer 0's centre; NaN: the lowest porous particle's
};

// One snapshot's particles as the profile needs them (arrays indexed alike).
struct HeadProfileFrame {
  const std::vector<Vec3>* position = nullptr;
  const std::vector<std::uint8_t>* porous = nullptr;  // 1: a porous solid
  const std::vector<float>* psi = nullptr;            // pressure head, m
  const std::vector<float>* theta = nullptr;          // water content Theta
  const std::vector<float>* saturation = nullptr;     // Se
};

struct HeadLayer {
  double elevation = 0;        // e of the layer's centre, m
  std::size_t n = 0;           // porous particles in the layer
  double psi_mean = 0, psi_sd = 0;  // m
  double theta_mean = 0, saturation_mean = 0;
  double head_mean = 0;        // H = psi + e, m
};

struct HeadProfile {
  std::vector<HeadLayer> layers;  // non-empty layers, lowest first
  double water_table = std::numeric_limits<double>::quiet_NaN();  // e; NaN: no crossing
};

// Throws std::invalid_argument when dx is not positive or the arrays are missing or unequal.
HeadProfile measure_head_profile(const HeadProfileFrame& f, const HeadProfileOptions& o);

}  // namespace pfsph

#pragma once
// The two named choices of the wall correction (physics.wall_velocity, physics.wall_penetration;
// physics/wall_treatment.hpp applies them, physics/density.hpp computes the ratio they test).
// A header of its own so that the case reader can name them without the neighbour search.
#include <cstdint>

namespace pfsph {

// What the correction does to a penetrated particle's velocity (Chapter 5.2 prints invert).
enum class WallVelocity : std::uint8_t { invert, approaching, reflect };
// Which fluid particles count as penetrated: phi_i < 0.5 as Chapter 5.2 defines it, or that
// and a wall filling half the kernel.
enum class WallPenetration : std::uint8_t { proximity_ratio, solid_density };

inline const char* wall_velocity_name(WallVelocity rule) {
  switch (rule) {
    case WallVelocity::approaching: return "approaching";
    case WallVelocity::reflect: return "reflect";
    case WallVelocity::invert: return "invert";
  }
  return "invert";
}

inline const char* wall_penetration_name(WallPenetration rule) {
  switch (rule) {
    case WallPenetration::solid_density: return "solid_density";
    case WallPenetration::proximity_ratio: return "proximity_ratio";
  }
  return "proximity_ratio";
}

}  // namespace pfsph

#pragma once
// Fluid velocity in bands of distance from a plane: how fast the liquid moves away from the
// plane and across it, band by band (e.g. below an inflow source: docs/validation.md
// section 16 measures the agitation a poured inlet leaves in the liquid under it).
//
// For the plane x_axis = plane and the side it looks to (side = -1: below, +1: above), a fluid
// particle at distance d = side (x_axis - plane) >= 0 falls into band k when
// edges[k] <= d < edges[k + 1]. Per band:
//   v_away   = mean of side * v_axis  (the mean velocity away from the plane, m/s)
//   v_across = mean of |v - v_axis e_axis|  (the mean speed parallel to the plane, m/s)
//   speed_max = the largest |v|.
#include <cstddef>
#include <vector>

#include "core/vec3.hpp"

namespace pfsph {

struct VelocityBandsOptions {
  int axis = 1;               // 0, 1, 2: x, y, z
  double plane = 0.0;         // m
  int side = -1;              // -1: the bands lie below the plane, +1: above
  std::vector<double> edges;  // distances from the plane, m, increasing, at least 2
};

struct VelocityBand {
  double near = 0, far = 0;  // the band's distances from the plane, m
  std::size_t n = 0;         // fluid particles in the band
  double v_away = 0;         // m/s (nan when n = 0)
  double v_across = 0;       // m/s (nan when n = 0)
  double speed_max = 0;      // m/s
};

// r, v: positions and velocities of the fluid particles. Throws std::invalid_argument on
// bad options (axis, side, edges).
std::vector<VelocityBand> velocity_bands(const std::vector<Vec3>& r, const std::vector<Vec3>& v,
                                         const VelocityBandsOptions& o);

}  // namespace pfsph

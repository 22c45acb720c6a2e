#pragma once
// Height-field surfaces (spec §6, dissertation Chapter 4.5): the solid fills
//   lowest(S) - thickness <= y_local < S(x_local, z_local)
// for lo.x <= x_local < hi.x, lo.z <= z < hi.z, in the frame rotated by inclination_deg
// (SurfaceFrame); lo.y and hi.y are not used. Patterns start at the body's lo corner:
// the first bar/block begins at lo.x (lo.z), the sinusoids have a crest there.
#include "core/vec3.hpp"
#include "io/case_config.hpp"
#include "io/case_file.hpp"

namespace pfsph {

class SurfaceShape {
 public:
  explicit SurfaceShape(const BodySpec& b);
  // S at local coordinates (x_local, z_local), m.
  double height(double x_local, double z_local) const;
  // Whether the global point r is solid.
  bool contains(Vec3 r) const;

 private:
  const BodySpec& b_;
  SurfaceFrame frame_;
  double bottom_;
};

}  // namespace pfsph

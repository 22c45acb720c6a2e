#pragma once
// Height-field surfaces (spec §6, dissertation Chapter 4.5): the solid fills
//   lowest(S) - thickness <= y_local < S(x_local, z_local)
// for lo.x <= x_local < hi.x, lo.z <= z < hi.z, in the frame rotated by inclination_deg
// (SurfaceFrame); lo.y and hi.y are not used. Patterns start at the body's lo corner:
// the first bar/block begins at lo.x (lo.z), the sinusoids have a crest there.
// self-affine: S = base + h, h from self_affine_field (geometry/self_affine.hpp) on
// nx x nz = (hi.x - lo.x) / dx x (hi.z - lo.z) / dx nodes, node (i, k) at local
// (lo.x + (i + 1/2) dx, lo.z + (k + 1/2) dx) -- on the lattice sites when lo is on a lattice
// plane and the surface is not inclined -- and bilinear, periodic in between. The field is
// generated once, when the shape is constructed.
#include <vector>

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
  // self-affine: the height field h (zero mean) on nx_ x nz_ nodes
  std::vector<double> field_;
  int nx_ = 0, nz_ = 0;
};

}  // namespace pfsph

#pragma once
// Fracture bodies (dissertation Chapter 5, Fig. 5.1): two solid walls with an aperture b
// between their nominal planes, each flat or self-affine rough, mated (the facing wall is the
// first one shifted by b: uniform aperture) or independent, tilted by phi from the vertical.
// The frame and the wall equations are those of FractureSpec (io/case_config.hpp) and
// FractureFrame (io/case_file.hpp): in local (u, v, w), for 0 <= u < width, 0 <= v < length,
//   wall 1:  back_1 <= w < h_1(u, v)
//   wall 2:  b + h_2(u, v) <= w < back_2
// backing = "flat":   back_1 = -(delta_1 + thickness), back_2 = b + delta_2 + thickness (a
//                     flat back face: everything beside the aperture is rock);
// backing = "follow": back_1 = h_1 - thickness, back_2 = b + h_2 + thickness (a layer of
//                     constant depth along w that follows the surface: the particle count
//                     does not grow with the roughness amplitude).
// with h = 0 (flat) or a self-affine field (geometry/self_affine.hpp) on
// width/dx x length/dx nodes, node (i, k) at u = (i + 1/2) dx, v = (k + 1/2) dx (on the
// lattice sites when the origin lies on lattice planes and phi = 0), bilinear and periodic in
// between: periodic over the width, so a fracture spanning a periodic x axis has no seam.
// The gap h_1 <= w < b + h_2 is never solid.
#include <vector>

#include "core/vec3.hpp"
#include "io/case_config.hpp"
#include "io/case_file.hpp"

namespace pfsph {

class FractureShape {
 public:
  // dx: the lattice spacing (the height-node spacing). Generates the height fields.
  FractureShape(const FractureSpec& f, double dx);

  // h_1 and b + h_2 at local (u, v): the top of wall 1 and the bottom of wall 2 (local w, m).
  double wall1_top(double u, double v) const;
  double wall2_bottom(double u, double v) const;

  // Which wall (1 or 2) holds local point l, 0 for none.
  int wall_at_local(Vec3 l) const;
  bool contains(Vec3 r) const { return wall_at_local(frame_.to_local(r)) != 0; }
  // Whether global point r lies in the open gap: 0 <= u < width, 0 <= v < length and
  // h_1(u, v) <= w < b + h_2(u, v).
  bool in_gap(Vec3 r) const;

  // For a line of constant (v, w) (a lattice row along x): no site of it can be solid
  // (outside the walls' slabs or inside the open gap), every site with 0 <= u < width is,
  // or it depends on u.
  enum class Row { empty, solid, depends };
  Row classify(double v, double w) const;

  const FractureFrame& frame() const { return frame_; }

 private:
  FractureSpec f_;  // a copy: a shape outlives the case it was built from (inflow `within`)
  FractureFrame frame_;
  double dx_;
  int nu_ = 0, nv_ = 0;
  std::vector<double> h1_, h2_;  // empty when flat; h2_ empty when mated (h_2 = h_1)
  double delta1_ = 0, delta2_ = 0;
  bool follow_ = false;
};

}  // namespace pfsph

#include "geometry/fracture.hpp"

#include <algorithm>
#include <cmath>

#include "geometry/self_affine.hpp"

namespace pfsph {

FractureShape::FractureShape(const FractureSpec& f, double dx)
    : f_(f), frame_(f), dx_(dx), delta1_(fracture_wall_delta(f, 1)),
      delta2_(fracture_wall_delta(f, 2)), follow_(f.backing == "follow") {
  const bool rough1 = f.roughness == "self-affine";
  const bool rough2 = f.facing_roughness == "self-affine";
  if (!rough1 && !rough2) return;
  nu_ = static_cast<int>(std::max(1L, std::lround(f.width / dx)));
  nv_ = static_cast<int>(std::max(1L, std::lround(f.length / dx)));
  if (rough1) h1_ = self_affine_field({f.zeta, f.delta, f.seed}, nu_, nv_, dx);
  if (f.walls == "independent") {
    // h2_ holds the facing wall's field; a flat facing wall is an all-zero field.
    h2_ = rough2 ? self_affine_field({f.zeta, f.delta, f.facing_seed}, nu_, nv_, dx)
                 : std::vector<double>(std::size_t(nu_) * nv_, 0.0);
    if (!rough1) h1_.assign(std::size_t(nu_) * nv_, 0.0);
  }
}

double FractureShape::wall1_top(double u, double v) const {
  if (h1_.empty()) return 0.0;
  return periodic_bilinear(h1_, nu_, nv_, u / dx_ - 0.5, v / dx_ - 0.5);
}

double FractureShape::wall2_bottom(double u, double v) const {
  const std::vector<double>& h = h2_.empty() ? h1_ : h2_;
  if (h.empty()) return f_.aperture;
  return f_.aperture + periodic_bilinear(h, nu_, nv_, u / dx_ - 0.5, v / dx_ - 0.5);
}

FractureShape::Row FractureShape::classify(double v, double w) const {
  const double b = f_.aperture, t = f_.thickness;
  if (v < 0 || v >= f_.length) return Row::empty;
  if (w < -(delta1_ + t) || w >= b + delta2_ + t) return Row::empty;  // beyond both walls
  if (w >= delta1_ && w < b - delta2_) return Row::empty;             // the open gap
  // Inside wall 1 or wall 2 at every u.
  if (follow_) {  // h_1 - t <= w < h_1,  b + h_2 <= w < b + h_2 + t
    if ((w >= delta1_ - t && w < -delta1_) || (w >= b + delta2_ && w < b - delta2_ + t))
      return Row::solid;
  } else if (w < -delta1_ || w >= b + delta2_) {  // flat backs at -(delta_1 + t), b + delta_2 + t
    return Row::solid;
  }
  return Row::depends;
}

int FractureShape::wall_at_local(Vec3 l) const {
  if (l.x < 0 || l.x >= f_.width) return 0;
  if (classify(l.y, l.z) == Row::empty) return 0;
  const double top1 = wall1_top(l.x, l.y);
  const double back1 = follow_ ? top1 - f_.thickness : -(delta1_ + f_.thickness);
  if (l.z >= back1 && l.z < top1) return 1;
  const double bottom2 = wall2_bottom(l.x, l.y);
  const double back2 = follow_ ? bottom2 + f_.thickness : f_.aperture + delta2_ + f_.thickness;
  if (l.z >= bottom2 && l.z < back2) return 2;
  return 0;
}

bool FractureShape::in_gap(Vec3 r) const {
  const Vec3 l = frame_.to_local(r);
  if (l.x < 0 || l.x >= f_.width || l.y < 0 || l.y >= f_.length) return false;
  return l.z >= wall1_top(l.x, l.y) && l.z < wall2_bottom(l.x, l.y);
}

}  // namespace pfsph

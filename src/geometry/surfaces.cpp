#include "geometry/surfaces.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "geometry/self_affine.hpp"

namespace pfsph {

namespace {
// Whether coordinate u (measured from the pattern's start) falls on a bar/block of width l
// in a pattern of period l + d.
bool on_bar(double u, double l, double d) {
  const double period = l + d;
  return u - period * std::floor(u / period) < l;
}
}  // namespace

SurfaceShape::SurfaceShape(const BodySpec& b)
    : b_(b), frame_(b), bottom_(surface_lowest(b.surface) - b.surface.thickness) {
  const SurfaceSpec& s = b.surface;
  if (s.type != "self-affine") return;
  if (!(s.dx > 0))
    throw std::invalid_argument("surface '" + b.name + "': self-affine needs surface.dx > 0");
  nx_ = static_cast<int>(std::max(1L, std::lround((b.hi.x - b.lo.x) / s.dx)));
  nz_ = static_cast<int>(std::max(1L, std::lround((b.hi.z - b.lo.z) / s.dx)));
  field_ = self_affine_field({s.zeta, s.delta, s.seed}, nx_, nz_, s.dx);
}

double SurfaceShape::height(double x_local, double z_local) const {
  const SurfaceSpec& s = b_.surface;
  const double u = x_local - b_.lo.x, w = z_local - b_.lo.z;
  if (s.type == "bars") {
    const bool top = on_bar(s.bars_along == "x" ? w : u, s.l, s.d);
    return top ? s.base : s.base - s.H;
  }
  if (s.type == "blocks") return on_bar(u, s.l, s.d) && on_bar(w, s.l, s.d) ? s.base : s.base - s.H;
  if (s.type == "sinusoidal") return s.base + s.A / 2 * std::cos(2 * M_PI * u / s.T);
  if (s.type == "self-affine")
    return s.base + periodic_bilinear(field_, nx_, nz_, u / s.dx - 0.5, w / s.dx - 0.5);
  if (s.type == "dual-sinusoidal")
    return s.base + s.A / 2 * std::cos(2 * M_PI * u / s.T) + s.A / 2 * std::cos(2 * M_PI * w / s.T);
  return s.base;  // flat
}

bool SurfaceShape::contains(Vec3 r) const {
  if (r.z < b_.lo.z || r.z >= b_.hi.z) return false;
  const Vec3 l = frame_.to_local(r);
  if (l.x < b_.lo.x || l.x >= b_.hi.x || l.y < bottom_) return false;
  return l.y < height(l.x, l.z);
}

}  // namespace pfsph

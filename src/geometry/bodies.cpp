#include "geometry/bodies.hpp"

#include <optional>
#include <unordered_map>

#include <fmt/format.h>

#include "geometry/lattice.hpp"
#include "geometry/surfaces.hpp"
#include "io/case_file.hpp"

namespace pfsph {

namespace {
// Shape test with the per-body set-up (surface frame) done once, not per site.
class BodyShape {
 public:
  explicit BodyShape(const BodySpec& b) : b_(b) {
    if (b.shape == "surface") surface_.emplace(b);
  }
  bool contains(Vec3 r) const {
    if (surface_) return surface_->contains(r);
    if (b_.shape == "sphere") {
      const Vec3 d = r - b_.center;
      return dot(d, d) <= b_.radius * b_.radius;
    }
    return r.x >= b_.lo.x && r.x < b_.hi.x && r.y >= b_.lo.y && r.y < b_.hi.y &&
           r.z >= b_.lo.z && r.z < b_.hi.z;
  }

 private:
  const BodySpec& b_;
  std::optional<SurfaceShape> surface_;
};
}  // namespace

bool inside_body(const BodySpec& b, Vec3 r) { return BodyShape(b).contains(r); }

void build_bodies(const CaseConfig& cfg, Particles& p) {
  const Lattice lat(cfg);
  // Which body took each lattice site: overlaps are found exactly, whatever the shapes.
  std::unordered_map<std::uint64_t, std::uint32_t> owner;
  for (std::uint32_t bi = 0; bi < cfg.bodies.size(); ++bi) {
    const BodySpec& b = cfg.bodies[bi];
    const BodyShape shape(b);
    const Box3 bb = body_bounds(b);
    const auto [i0, i1] = lat.range(0, bb.lo.x, bb.hi.x);
    const auto [j0, j1] = lat.range(1, bb.lo.y, bb.hi.y);
    const auto [k0, k1] = lat.range(2, bb.lo.z, bb.hi.z);
    const Kind kind = b.kind == "solid" ? Kind::solid : Kind::fluid;
    const std::uint16_t mat = kind == Kind::solid ? b.material_index : 0;
    std::size_t added = 0;
    for (auto k = k0; k <= k1; ++k)
      for (auto j = j0; j <= j1; ++j)
        for (auto i = i0; i <= i1; ++i) {
          // The shape is tested at the unwrapped position, so it wraps on periodic axes.
          if (!shape.contains(lat.site(i, j, k))) continue;
          std::int64_t idx[3] = {i, j, k};
          if (!lat.wrap(idx)) continue;
          const auto [it, fresh] = owner.try_emplace(lat.key(idx), bi);
          if (!fresh) {
            if (it->second == bi || b.overlap == "skip") continue;  // own image / allowed
            const BodySpec& other = cfg.bodies[it->second];
            const Vec3 r = lat.site(idx[0], idx[1], idx[2]);
            throw CaseError(fmt::format(
                "{}:{}: body '{}' overlaps body '{}' (line {}) at lattice site ({:.6g}, {:.6g}, "
                "{:.6g}); set overlap = \"skip\" in body '{}' to leave taken sites to '{}'",
                cfg.file, b.source_line, b.name, other.name, other.source_line, r.x, r.y, r.z,
                b.name, other.name));
          }
          const Vec3 r = lat.site(idx[0], idx[1], idx[2]);
          p.add(kind, r.x, r.y, r.z, mat, b.velocity.x, b.velocity.y, b.velocity.z);
          ++added;
        }
    if (added == 0)
      throw CaseError(fmt::format("{}:{}: body '{}' contains no free lattice site (dx = {}): "
                                  "it is smaller than the spacing, outside the domain, or "
                                  "entirely covered by earlier bodies",
                                  cfg.file, b.source_line, b.name, cfg.dx));
  }
}

}  // namespace pfsph

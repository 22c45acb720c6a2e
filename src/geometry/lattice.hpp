#pragma once
// The one global cubic lattice of a case: sites at lo + (i + 0.5) dx per axis, i = 0..n-1,
// anchored at the domain's lo corner. Every body is built on it, so fluid and solid bodies
// interlock without overlaps or gaps.
#include <cstdint>
#include <utility>

#include "core/vec3.hpp"
#include "io/case_config.hpp"

namespace pfsph {

struct Lattice {
  explicit Lattice(const CaseConfig& cfg);

  // Position of site (i, j, k); indices outside 0..n-1 give positions outside the domain
  // (used for periodic images).
  Vec3 site(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return {lo.x + (i + 0.5) * dx, lo.y + (j + 0.5) * dx, lo.z + (k + 0.5) * dx};
  }
  // Indices [first, last] of the sites whose coordinate along `axis` can lie in [a, b],
  // with a one-site margin against round-off. Clamped to the domain on closed axes; on
  // periodic axes left unclamped (the caller wraps).
  std::pair<std::int64_t, std::int64_t> range(int axis, double a, double b) const;
  // Maps idx into 0..n-1 on periodic axes; false when it lies outside on a closed axis.
  bool wrap(std::int64_t idx[3]) const;
  // Linear index of a wrapped site.
  std::uint64_t key(const std::int64_t idx[3]) const {
    return static_cast<std::uint64_t>(idx[0]) +
           static_cast<std::uint64_t>(n[0]) *
               (static_cast<std::uint64_t>(idx[1]) + static_cast<std::uint64_t>(n[1]) * idx[2]);
  }

  Vec3 lo;
  double dx;
  std::int64_t n[3];
  bool periodic[3];
};

}  // namespace pfsph

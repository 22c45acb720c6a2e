#pragma once
// Connected clusters of particles: two particles belong to the same cluster when a chain of
// particles, each within `link` of the next, joins them. Used to tell droplets, slugs and
// fingertips apart (front tracking, sliding droplets). Non-periodic: a cluster that crosses a
// periodic boundary counts as two.
#include <cstdint>
#include <vector>

#include "core/vec3.hpp"

namespace pfsph {

struct Clusters {
  std::vector<std::uint32_t> label;  // per point: its cluster, 0..count-1 by first appearance
  std::vector<std::uint32_t> size;   // per cluster: its number of points
  std::uint32_t count() const { return static_cast<std::uint32_t>(size.size()); }
};

// O(N) with a hashed cell grid of cell size `link`. Throws std::invalid_argument for link <= 0.
Clusters find_clusters(const std::vector<Vec3>& pts, double link);

}  // namespace pfsph

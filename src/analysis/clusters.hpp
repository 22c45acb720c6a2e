#pragma once
// Connected clusters of particles: two particles belong to the same cluster when a chain of
// particles, each within `link` of the next, joins them. Used to tell droplets, slugs and
// fingertips apart (front tracking, sliding droplets). find_clusters(pts, link) is
// non-periodic: a cluster that crosses a periodic boundary counts as two, unless the points are
// first passed through unwrap_at_widest_gap; find_clusters(pts, link, periodic) links across the
// periodic faces itself (minimum image), also where the points fill the period.
#include <array>
#include <cstdint>
#include <vector>

#include "core/vec3.hpp"

namespace pfsph {

struct Clusters {
  std::vector<std::uint32_t> label;  // per point: its cluster, 0..count-1 by first appearance
  std::vector<std::uint32_t> size;   // per cluster: its number of points
  std::uint32_t count() const { return static_cast<std::uint32_t>(size.size()); }
};

// A periodic domain's lengths (0 on a closed axis) and its lower corner.
struct PeriodicLengths {
  double L[3] = {0, 0, 0};
  double lo[3] = {0, 0, 0};  // the domain's lower corner
  bool any() const { return L[0] > 0 || L[1] > 0 || L[2] > 0; }
};

// O(N) with a hashed cell grid of cell size `link`. Throws std::invalid_argument for link <= 0.
Clusters find_clusters(const std::vector<Vec3>& pts, double link);
// The same with minimum-image distances on the periodic axes of `periodic` (points anywhere:
// they are taken modulo the period), so a cluster straddling a periodic face is one cluster.
// Throws std::invalid_argument for link <= 0 or a period that is not a finite number >= 0.
Clusters find_clusters(const std::vector<Vec3>& pts, double link, const PeriodicLengths& periodic);

// Moves points by whole periods along each periodic axis so that the cut lies in the widest
// empty gap of their coordinates along it: when that gap is wider than `link`, no two points
// within `link` of each other (minimum image) are split by the cut, so find_clusters on the
// moved points finds the periodic clusters and each cluster is contiguous (a droplet straddling
// a periodic face is one body; its mean is its centre). The points are then moved together by
// whole periods so that their mean lies in [lo, lo + L). Returns, per axis, false where the
// points leave no gap wider than `link` (they fill the period, e.g. a film): not moved there.
std::array<bool, 3> unwrap_at_widest_gap(std::vector<Vec3>& pts, const PeriodicLengths& p, double link);

}  // namespace pfsph

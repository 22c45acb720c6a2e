#include "analysis/clusters.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace pfsph {

namespace {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) {
    for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<std::uint32_t>(i);
  }
  std::uint32_t find(std::uint32_t i) {
    while (parent[i] != i) {
      parent[i] = parent[parent[i]];
      i = parent[i];
    }
    return i;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

std::int64_t cell_key(std::int64_t i, std::int64_t j, std::int64_t k) {
  constexpr std::int64_t off = std::int64_t{1} << 20;  // 21 bits per axis
  constexpr std::int64_t mask = (std::int64_t{1} << 21) - 1;
  return ((i + off) & mask) << 42 | ((j + off) & mask) << 21 | ((k + off) & mask);
}

}  // namespace

Clusters find_clusters(const std::vector<Vec3>& pts, double link) {
  if (!(link > 0)) throw std::invalid_argument("find_clusters: the linking distance must be > 0");
  Clusters c;
  const std::size_t n = pts.size();
  if (n == 0) return c;
  Vec3 lo = pts[0];
  for (const auto& p : pts)
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], p[d]);
  auto cell_of = [&](const Vec3& p, int d) {
    return static_cast<std::int64_t>(std::floor((p[d] - lo[d]) / link));
  };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> cells;
  cells.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    cells[cell_key(cell_of(pts[i], 0), cell_of(pts[i], 1), cell_of(pts[i], 2))].push_back(
        static_cast<std::uint32_t>(i));

  UnionFind uf(n);
  const double link2 = link * link;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t ci = cell_of(pts[i], 0), cj = cell_of(pts[i], 1), ck = cell_of(pts[i], 2);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const auto it = cells.find(cell_key(ci + di, cj + dj, ck + dk));
          if (it == cells.end()) continue;
          for (std::uint32_t j : it->second) {
            if (j <= i) continue;
            const Vec3 r = pts[i] - pts[j];
            if (dot(r, r) <= link2) uf.unite(static_cast<std::uint32_t>(i), j);
          }
        }
  }
  // Roots are the smallest index of each cluster, so numbering by root order is numbering by
  // first appearance.
  constexpr std::uint32_t none = ~std::uint32_t{0};
  std::vector<std::uint32_t> index_of_root(n, none);
  c.label.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t r = uf.find(static_cast<std::uint32_t>(i));
    if (index_of_root[r] == none) {
      index_of_root[r] = static_cast<std::uint32_t>(c.size.size());
      c.size.push_back(0);
    }
    c.label[i] = index_of_root[r];
    ++c.size[c.label[i]];
  }
  return c;
}

std::array<bool, 3> unwrap_at_widest_gap(std::vector<Vec3>& pts, const PeriodicLengths& p, double link) {
  std::array<bool, 3> done = {true, true, true};
  const std::size_t n = pts.size();
  if (n == 0) return done;
  std::vector<double> w(n);
  for (int a = 0; a < 3; ++a) {
    const double L = p.L[a];
    if (!(L > 0)) continue;
    // Each coordinate's offset from lo within one period, sorted; the gaps between neighbours
    // and the one across the period's end.
    for (std::size_t i = 0; i < n; ++i) {
      const double d = pts[i][a] - p.lo[a];
      w[i] = d - L * std::floor(d / L);
    }
    std::sort(w.begin(), w.end());
    double gap = w[0] + L - w[n - 1], upper = w[0];
    for (std::size_t k = 0; k + 1 < n; ++k)
      if (w[k + 1] - w[k] > gap) {
        gap = w[k + 1] - w[k];
        upper = w[k + 1];
      }
    if (!(gap > link)) {
      done[a] = false;
      continue;
    }
    // Every point into [u, u + L), u the middle of the gap (its ends would leave the points
    // there to rounding); then all by whole periods so that their mean lies in [lo, lo + L).
    const double u = p.lo[a] + upper - 0.5 * gap;
    double mean = 0;
    for (auto& r : pts) {
      r[a] -= L * std::floor((r[a] - u) / L);
      mean += r[a] / double(n);
    }
    const double shift = L * std::floor((mean - p.lo[a]) / L);
    if (shift != 0)
      for (auto& r : pts) r[a] -= shift;
  }
  return done;
}

}  // namespace pfsph

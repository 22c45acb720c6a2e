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
  return find_clusters(pts, link, PeriodicLengths{});
}

Clusters find_clusters(const std::vector<Vec3>& pts, double link, const PeriodicLengths& periodic) {
  if (!(link > 0)) throw std::invalid_argument("find_clusters: the linking distance must be > 0");
  for (int a = 0; a < 3; ++a)
    if (!(std::isfinite(periodic.L[a]) && periodic.L[a] >= 0 && std::isfinite(periodic.lo[a])))
      throw std::invalid_argument("find_clusters: a period must be a finite number >= 0");
  Clusters c;
  const std::size_t n = pts.size();
  if (n == 0) return c;
  // Cells of size `link` from the points' lower corner on a closed axis; on a periodic axis
  // n_cells = floor(L / link) cells (at least one) of size L / n_cells >= link, counted modulo
  // n_cells, so that the neighbours of a cell at a face are the cells at the other face.
  Vec3 lo = pts[0];
  for (const auto& p : pts)
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], p[d]);
  std::int64_t n_cells[3] = {0, 0, 0};  // 0: closed axis
  double size[3] = {link, link, link};
  for (int d = 0; d < 3; ++d) {
    const double L = periodic.L[d];
    if (!(L > 0)) continue;
    n_cells[d] = std::max<std::int64_t>(1, std::min<std::int64_t>(std::int64_t{1} << 20, std::int64_t(L / link)));
    size[d] = L / double(n_cells[d]);
    lo[d] = periodic.lo[d];
  }
  auto cell_of = [&](const Vec3& p, int d) {
    if (n_cells[d] == 0) return static_cast<std::int64_t>(std::floor((p[d] - lo[d]) / link));
    const double L = periodic.L[d], w = (p[d] - lo[d]) - L * std::floor((p[d] - lo[d]) / L);
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(w / size[d]), 0, n_cells[d] - 1);
  };
  // The distinct cells next to cell i along axis d (fewer than three on a periodic axis of one
  // or two cells).
  auto neighbours = [&](std::int64_t i, int d, std::int64_t out[3]) {
    if (n_cells[d] == 0) {
      out[0] = i - 1, out[1] = i, out[2] = i + 1;
      return 3;
    }
    const std::int64_t m = n_cells[d];
    if (m < 3) {
      for (std::int64_t k = 0; k < m; ++k) out[k] = k;
      return int(m);
    }
    out[0] = (i + m - 1) % m, out[1] = i, out[2] = (i + 1) % m;
    return 3;
  };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> cells;
  cells.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    cells[cell_key(cell_of(pts[i], 0), cell_of(pts[i], 1), cell_of(pts[i], 2))].push_back(
        static_cast<std::uint32_t>(i));

  UnionFind uf(n);
  const double link2 = link * link;
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t ni[3], nj[3], nk[3];
    const int mi = neighbours(cell_of(pts[i], 0), 0, ni), mj = neighbours(cell_of(pts[i], 1), 1, nj),
              mk = neighbours(cell_of(pts[i], 2), 2, nk);
    for (int a = 0; a < mi; ++a)
      for (int b = 0; b < mj; ++b)
        for (int e = 0; e < mk; ++e) {
          const auto it = cells.find(cell_key(ni[a], nj[b], nk[e]));
          if (it == cells.end()) continue;
          for (std::uint32_t j : it->second) {
            if (j <= i) continue;
            Vec3 r = pts[i] - pts[j];
            for (int d = 0; d < 3; ++d)
              if (n_cells[d] > 0) r[d] -= periodic.L[d] * std::round(r[d] / periodic.L[d]);  // minimum image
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

#include "core/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <limits>
#include <stdexcept>

namespace pfsph {

int SlabDecomposition::owner(double v) const {
  // bounds[r] <= v < bounds[r+1]; the end slabs reach to +-inf.
  const auto it = std::upper_bound(bounds.begin() + 1, bounds.end() - 1, v);
  return int(it - (bounds.begin() + 1));
}

int SlabDecomposition::lower() const {
  if (!split()) return -1;
  if (rank > 0) return rank - 1;
  return periodic ? ranks - 1 : -1;
}

int SlabDecomposition::upper() const {
  if (!split()) return -1;
  if (rank + 1 < ranks) return rank + 1;
  return periodic ? 0 : -1;
}

Domain SlabDecomposition::local_domain(const Domain& d) const {
  Domain l = d;
  if (!split()) return l;
  l.lo[axis] = lo();
  l.hi[axis] = hi();
  l.periodic[axis] = false;  // (the images across that face come from the neighbour rank)
  return l;
}

int SlabDecomposition::longest_axis(const Domain& d) {
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (d.length(a) > d.length(axis)) axis = a;
  return axis;
}

WorkProfile::WorkProfile(double lo_, double hi_, double bin_width, std::size_t max_bins)
    : lo(lo_), hi(hi_),
      weight(std::clamp<std::size_t>(std::size_t((hi_ - lo_) / bin_width), 1, max_bins), 0.0),
      count(weight.size(), 0), first(weight.size(), std::numeric_limits<double>::infinity()) {}

std::size_t WorkProfile::bin(double v) const {
  const double w = (hi - lo) / double(weight.size());
  return std::size_t(std::clamp((v - lo) / w, 0.0, double(weight.size() - 1)));
}

void WorkProfile::add(double v, float work) {
  const std::size_t b = bin(v);
  weight[b] += work;
  ++count[b];
  first[b] = std::min(first[b], std::clamp(v, lo, hi));
}

SlabDecomposition SlabDecomposition::balanced(const Particles& p, const Domain& d, int ranks,
                                              int rank, double min_width, int axis,
                                              const WorkWeights& weights) {
  if (axis < 0) axis = longest_axis(d);
  WorkProfile work(d.lo[axis], d.hi[axis], 0.25 * min_width);
  const double* c = p.coordinate(axis);
  for (std::size_t i = 0; i < p.n_local; ++i) work.add(d.wrap(axis, c[i]), weights(p.kind[i], p.material[i]));
  return balanced(work, d, ranks, rank, min_width, axis);
}

namespace {
// The axes that would allow more ranks than `most` (the cut axis's), as the refusal's advice:
// ", or set run.decomposition_axis = "z" (z allows 2 ranks)"; "" when none does.
std::string other_axes_allowance(const Domain& d, int axis, int most, double min_width) {
  std::string which;
  for (int a = 0; a < 3; ++a) {
    if (a == axis) continue;
    const int n = int(d.length(a) / min_width);
    if (n > most) which += fmt::format("{}{} allows {} ranks", which.empty() ? "" : ", ", "xyz"[a], n);
  }
  return which.empty() ? "" : fmt::format(" along {}; another axis allows more (run.decomposition_axis: {})",
                                          "xyz"[axis], which);
}
}  // namespace

SlabDecomposition SlabDecomposition::balanced(const WorkProfile& work, const Domain& d, int ranks,
                                              int rank, double min_width, int axis) {
  SlabDecomposition s;
  if (axis < 0) axis = longest_axis(d);
  s.axis = axis;
  s.ranks = ranks;
  s.rank = rank;
  s.periodic = d.periodic[axis];
  s.length = d.length(axis);
  const double lo = d.lo[axis], hi = d.hi[axis];
  s.bounds.resize(std::size_t(ranks) + 1);
  for (int r = 0; r <= ranks; ++r) s.bounds[std::size_t(r)] = lo + (hi - lo) * double(r) / double(ranks);
  s.bounds.back() = hi;
  if (ranks == 1) return s;
  if (double(ranks) * min_width > hi - lo) {
    const int most = std::max(1, int((hi - lo) / min_width));
    throw std::runtime_error(fmt::format(
        "{} ranks: the domain is {:.6g} m long along {} (the axis cut into slabs; run.decomposition_axis "
        "picks another), and each rank's slab must be at least the search radius h (1 + skin) = "
        "{:.6g} m wide: run on at most {} rank{}{}",
        ranks, hi - lo, "xyz"[axis], min_width, most, most == 1 ? "" : "s",
        other_axes_allowance(d, axis, most, min_width)));
  }
  // Each cut at the lowest coordinate of the bin whose work reaches the equal share (the
  // particle there and those above it go to the upper slab): with bins finer than the
  // lattice layers, the cuts of the sorted particles themselves.
  double total = 0;
  for (const double v : work.weight) total += v;
  if (!(total > 0)) return s;  // (equal widths when there is no work)
  const double w = (work.hi - work.lo) / double(work.weight.size());
  double acc = 0;
  std::size_t k = 0;
  for (int r = 1; r < ranks; ++r) {
    const double target = total * double(r) / double(ranks);
    while (k < work.weight.size() && acc + work.weight[k] < target) acc += work.weight[k++];
    // The bin that reaches the share goes to the side it leaves nearer to it (a whole lattice
    // layer always going up made a symmetric case 0.4 / 0.6).
    if (k < work.weight.size() && acc + work.weight[k] - target <= target - acc) acc += work.weight[k++];
    s.bounds[std::size_t(r)] = k == work.weight.size() ? hi : work.count[k] ? work.first[k] : work.lo + double(k) * w;
  }
  // No slab thinner than min_width: push cuts up from the bottom, then down from the top.
  for (int r = 1; r < ranks; ++r)
    s.bounds[std::size_t(r)] = std::max(s.bounds[std::size_t(r)], s.bounds[std::size_t(r) - 1] + min_width);
  for (int r = ranks - 1; r >= 1; --r)
    s.bounds[std::size_t(r)] = std::min(s.bounds[std::size_t(r)], s.bounds[std::size_t(r) + 1] - min_width);
  return s;
}

SlabDecomposition SlabDecomposition::rebalanced(const std::vector<double>& weight, double min_width) const {
  SlabDecomposition s = *this;
  const double lo = bounds.front(), hi = bounds.back(), w = (hi - lo) / double(weight.size());
  double total = 0;
  for (const double v : weight) total += v;
  if (!(total > 0)) return s;
  double acc = 0;
  std::size_t k = 0;
  for (int r = 1; r < ranks; ++r) {
    const double target = total * double(r) / double(ranks);
    while (k < weight.size() && acc + weight[k] <= target) acc += weight[k++];
    s.bounds[std::size_t(r)] = lo + double(k) * w;  // (a bin edge: the bins below hold <= target)
  }
  for (int r = 1; r < ranks; ++r)
    s.bounds[std::size_t(r)] = std::max(s.bounds[std::size_t(r)], s.bounds[std::size_t(r) - 1] + min_width);
  for (int r = ranks - 1; r >= 1; --r)
    s.bounds[std::size_t(r)] = std::min(s.bounds[std::size_t(r)], s.bounds[std::size_t(r) + 1] - min_width);
  return s;
}

std::string SlabDecomposition::state() const {
  std::string b;
  auto put = [&b](const void* v, std::size_t n) { b.append(static_cast<const char*>(v), n); };
  const std::int32_t a = axis, n = ranks;
  const std::uint8_t per = periodic;
  put(&a, 4); put(&n, 4); put(&per, 1); put(&length, 8);
  put(bounds.data(), bounds.size() * 8);
  return b;
}

SlabDecomposition SlabDecomposition::from_state(const std::string& b, int rank) {
  SlabDecomposition s;
  if (b.size() < 17) throw std::runtime_error("checkpoint: decomposition state ends early");
  std::int32_t a, n;
  std::memcpy(&a, b.data(), 4);
  std::memcpy(&n, b.data() + 4, 4);
  s.periodic = b[8] != 0;
  std::memcpy(&s.length, b.data() + 9, 8);
  if (n < 1 || a < 0 || a > 2 || b.size() != 17 + 8 * (std::size_t(n) + 1))
    throw std::runtime_error("checkpoint: decomposition state is malformed");
  s.axis = a;
  s.ranks = n;
  s.rank = rank;
  s.bounds.resize(std::size_t(n) + 1);
  std::memcpy(s.bounds.data(), b.data() + 17, 8 * (std::size_t(n) + 1));
  return s;
}

}  // namespace pfsph

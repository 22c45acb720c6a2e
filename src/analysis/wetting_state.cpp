#include "analysis/wetting_state.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace pfsph {

std::string wetting_state_of(double fill_lower) {
  if (std::isnan(fill_lower)) throw std::invalid_argument("wetting_state_of: fill_lower is not a number");
  if (fill_lower < kCassieBelow) return "Cassie";
  if (fill_lower >= kWenzelFrom) return "Wenzel";
  return "Cassie-Wenzel";
}

namespace {

constexpr std::int64_t kBias = std::int64_t{1} << 20;  // indices -2^20 .. 2^20 - 1 per axis

std::uint64_t key3(std::int64_t i, std::int64_t j, std::int64_t k) {
  return (static_cast<std::uint64_t>(i + kBias) << 42) | (static_cast<std::uint64_t>(j + kBias) << 21) |
         static_cast<std::uint64_t>(k + kBias);
}
std::uint64_t key2(std::int64_t i, std::int64_t k) { return key3(i, 0, k); }

// The lattice: site indices of coordinates, wrapped on the periodic axes (n sites a period).
struct Lattice {
  double dx;
  Vec3 site;
  std::int64_t n[3] = {0, 0, 0};  // sites per period (0: closed axis)
  std::int64_t index(double v, int a) const { return std::llround((v - site[a]) / dx); }
  std::int64_t wrap(std::int64_t i, int a) const { return n[a] > 0 ? ((i % n[a]) + n[a]) % n[a] : i; }
  double coord(std::int64_t i, int a) const { return site[a] + double(i) * dx; }
};

}  // namespace

WettingState measure_wetting_state(const std::vector<Vec3>& fluid, const std::vector<Vec3>& solid,
                                   const WettingStateOptions& opt) {
  const double dx = opt.dx;
  if (!(dx > 0) || !std::isfinite(dx)) throw std::invalid_argument("wetting state: dx must be > 0");
  if (!(opt.depth > 0) || !std::isfinite(opt.depth))
    throw std::invalid_argument("wetting state: the gap depth must be > 0");
  if (!std::isfinite(opt.top)) throw std::invalid_argument("wetting state: the tops' height is not finite");
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(opt.lattice_site[a])) throw std::invalid_argument("wetting state: the lattice site is not finite");
  Lattice lat{dx, opt.lattice_site};
  PeriodicLengths per = opt.periodic;
  per.L[1] = 0;  // (the normal axis is not unwrapped)
  for (int a : {0, 2}) {
    const double L = per.L[a];
    if (!(L >= 0) || !std::isfinite(L)) throw std::invalid_argument("wetting state: a period must be >= 0");
    if (L == 0) continue;
    lat.n[a] = std::llround(L / dx);
    if (lat.n[a] < 1 || std::abs(L / dx - double(lat.n[a])) > 1e-6)
      throw std::invalid_argument(fmt::format("wetting state: the period {:g} m on {} is no whole number of dx ({:g} m)",
                                              L, "xyz"[a], dx));
  }
  const double top = opt.top, floor = opt.top - opt.depth, mid = opt.top - 0.5 * opt.depth;
  const double eps = 1e-9 * dx;

  // The gap layers: sites with floor <= y < top (a site on the floor plane is not solid: the
  // solid fills y < S), split at mid.
  const std::int64_t j_lo = static_cast<std::int64_t>(std::ceil((floor - eps - lat.site.y) / dx));
  const std::int64_t j_hi = static_cast<std::int64_t>(std::ceil((top - eps - lat.site.y) / dx)) - 1;
  bool lower_layer = false;
  for (std::int64_t j = j_lo; j <= j_hi; ++j) lower_layer = lower_layer || lat.coord(j, 1) < mid - eps;
  if (j_hi < j_lo || !lower_layer)
    throw std::runtime_error(fmt::format(
        "a gap depth of {:.4g} m ({:.3g} dx) leaves no lattice layer in the lower half of the gaps (y = {:.6g} .. "
        "{:.6g} m): the state is read from the lower half, which needs a depth of at least 2 dx ({:.4g} m)",
        opt.depth, opt.depth / dx, floor, mid, 2 * dx));

  WettingState w;
  w.n_fluid = fluid.size();
  if (fluid.empty()) throw std::runtime_error("no fluid particles: no droplet to measure");
  const double link = opt.link > 0 ? opt.link : 1.5 * dx;

  // The droplet: the largest cluster, made contiguous across the periodic faces.
  const Clusters c = find_clusters(fluid, link, per);
  std::uint32_t best = 0;
  for (std::uint32_t k = 1; k < c.count(); ++k)
    if (c.size[k] > c.size[best]) best = k;
  std::vector<Vec3> drop;
  drop.reserve(c.size[best]);
  for (std::size_t i = 0; i < fluid.size(); ++i)
    if (c.label[i] == best) drop.push_back(fluid[i]);
  unwrap_at_widest_gap(drop, per, link);
  w.n_droplet = drop.size();
  double highest = -INFINITY;
  w.lowest = INFINITY;
  for (const Vec3& p : drop) {
    w.centroid = w.centroid + (1.0 / double(drop.size())) * p;
    w.lowest = std::min(w.lowest, p.y);
    highest = std::max(highest, p.y);
    w.n_below_top += p.y < top;
  }

  // The footprint: the columns of the droplet's particles in the top band, rows and columns
  // filled between their first and last.
  std::map<std::int64_t, std::pair<std::int64_t, std::int64_t>> rows, cols;  // i -> k range, k -> i range
  auto widen = [](std::pair<std::int64_t, std::int64_t>& r, std::int64_t v) {
    r.first = std::min(r.first, v);
    r.second = std::max(r.second, v);
  };
  for (const Vec3& p : drop) {
    if (!(p.y >= top - dx && p.y < top + dx)) continue;
    ++w.n_contact;
    const std::int64_t i = lat.index(p.x, 0), k = lat.index(p.z, 2);
    widen(rows.try_emplace(i, k, k).first->second, k);
    widen(cols.try_emplace(k, i, i).first->second, i);
  }
  if (w.n_contact == 0) {
    if (w.lowest >= top + dx)
      throw std::runtime_error(fmt::format(
          "the droplet ({} particles) does not reach the roughness tops: its lowest particle lies at y = {:.6g} m, "
          "{:.4g} m above the tops at y = {:.6g} m (its footprint is its fluid within dx of them); a droplet before "
          "landing has no wetting state",
          w.n_droplet, w.lowest, w.lowest - top, top));
    throw std::runtime_error(fmt::format(
        "the droplet ({} particles) lies below the roughness tops' band: its highest particle lies at y = {:.6g} m, "
        "{:.4g} m below the tops at y = {:.6g} m (its footprint is its fluid within dx of them): are the tops "
        "where the droplet rests?",
        w.n_droplet, highest, top - highest, top));
  }

  // The solids: their sites, and each column's lowest solid (a column with solid below the
  // floors lies on the surface body).
  std::unordered_set<std::uint64_t> solid_sites;
  std::unordered_map<std::uint64_t, double> column_lowest;
  solid_sites.reserve(solid.size());
  for (const Vec3& p : solid) {
    const std::int64_t i = lat.wrap(lat.index(p.x, 0), 0), k = lat.wrap(lat.index(p.z, 2), 2);
    solid_sites.insert(key3(i, lat.index(p.y, 1), k));
    auto [it, fresh] = column_lowest.try_emplace(key2(i, k), p.y);
    if (!fresh) it->second = std::min(it->second, p.y);
  }

  // The footprint's columns and their gap sites.
  std::unordered_set<std::uint64_t> gap_sites;  // (i, j, k) of the footprint's gap sites, i and k unwrapped
  std::unordered_set<std::uint64_t> footprint;
  bool first = true;
  for (const auto& [i, kr] : rows)
    for (std::int64_t k = kr.first; k <= kr.second; ++k) {
      const auto ck = cols.find(k);
      if (ck == cols.end() || i < ck->second.first || i > ck->second.second) continue;
      footprint.insert(key2(i, k));
      // (a cell face at 0 is a sum of offsets, 6.4e-20: written as 0)
      auto face = [dx](double v) { return std::abs(v) < 1e-9 * dx ? 0.0 : v; };
      const double xl = face(lat.coord(i, 0) - 0.5 * dx), zl = face(lat.coord(k, 2) - 0.5 * dx);
      if (first) {
        w.x_lo = xl, w.x_hi = face(xl + dx), w.z_lo = zl, w.z_hi = face(zl + dx);
        first = false;
      }
      w.x_lo = std::min(w.x_lo, xl), w.x_hi = std::max(w.x_hi, face(xl + dx));
      w.z_lo = std::min(w.z_lo, zl), w.z_hi = std::max(w.z_hi, face(zl + dx));
      const std::int64_t iw = lat.wrap(i, 0), kw = lat.wrap(k, 2);
      const auto low = column_lowest.find(key2(iw, kw));
      if (low == column_lowest.end() || !(low->second < floor - eps)) continue;  // beside the body
      std::size_t here = 0;
      for (std::int64_t j = j_lo; j <= j_hi; ++j) {
        if (solid_sites.count(key3(iw, j, kw))) continue;
        ++here;
        ++(lat.coord(j, 1) >= mid - eps ? w.upper.n_sites : w.lower.n_sites);
        gap_sites.insert(key3(i, j, k));
      }
      w.n_gap_columns += here > 0;
    }
  w.n_columns = footprint.size();
  w.upper.y_lo = mid, w.upper.y_hi = top;
  w.lower.y_lo = floor, w.lower.y_hi = mid;
  if (w.upper.n_sites + w.lower.n_sites == 0)
    throw std::runtime_error(fmt::format(
        "no gap site in the droplet's footprint ({} columns, x = {:.6g} .. {:.6g} m, z = {:.6g} .. {:.6g} m): every "
        "lattice site there between the gap floors (y = {:.6g} m) and the tops (y = {:.6g} m) is solid, or no "
        "column there has solid below the floors; a flat surface has no gaps to fill (nor Cassie or Wenzel "
        "state), and a base on one block's top none under it",
        w.n_columns, w.x_lo, w.x_hi, w.z_lo, w.z_hi, floor, top));

  // The droplet's fluid in the gaps of the footprint: its particles whose nearest site is a
  // gap site, in that site's half (a particle pressed into a block's top layer, or nearer a
  // solid site than a gap site, is not in a gap).
  for (const Vec3& p : drop) {
    const std::int64_t j = lat.index(p.y, 1);
    if (j < j_lo || j > j_hi || !gap_sites.count(key3(lat.index(p.x, 0), j, lat.index(p.z, 2)))) continue;
    ++(lat.coord(j, 1) >= mid - eps ? w.upper.n_fluid : w.lower.n_fluid);
  }
  for (GapHalf* g : {&w.upper, &w.lower})
    if (g->n_sites > 0) g->fill = double(g->n_fluid) / double(g->n_sites);
  if (w.lower.n_sites == 0)
    throw std::runtime_error(fmt::format(
        "no gap site in the lower half of the gaps (y = {:.6g} .. {:.6g} m) in the droplet's footprint ({} columns, "
        "{} gap sites in the upper half): the state is read from the lower half",
        floor, mid, w.n_columns, w.upper.n_sites));
  w.state = wetting_state_of(w.lower.fill);
  return w;
}

}  // namespace pfsph

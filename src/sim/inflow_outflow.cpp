#include "sim/inflow_outflow.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <numeric>
#include <stdexcept>

namespace pfsph {

double inflow_rate(const InflowSpec& f, double t) { return piecewise_linear(f.schedule, t); }

double requested_volume(const InflowSpec& f, double t) {
  const double a = f.start, b = std::min(t, f.end);
  if (!(b > a) || f.schedule.empty()) return 0.0;
  // Q is linear between consecutive breakpoints (and constant outside them): the trapezoid
  // rule on each piece of [a, b] is exact.
  std::vector<double> cuts{a, b};
  for (const auto& pt : f.schedule)
    if (pt.first > a && pt.first < b) cuts.push_back(pt.first);
  std::sort(cuts.begin(), cuts.end());
  double v = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
    v += 0.5 * (inflow_rate(f, cuts[k]) + inflow_rate(f, cuts[k + 1])) * (cuts[k + 1] - cuts[k]);
  return v;
}

namespace {
int sites_along(double lo, double hi, double spacing) {  // as the case reader counts them
  return std::max(0, int(std::ceil((hi - lo) / spacing - 0.5 - 1e-9)));
}

// Points in a box on a dense grid of cells at least `cell_min` wide, as linked lists, so a
// point's neighbours within cell_min are in the 27 cells around it. Points can be added.
class PointHash {
 public:
  PointHash(Vec3 lo, Vec3 hi, double cell_min) : lo_(lo) {
    for (int a = 0; a < 3; ++a) {
      n_[a] = std::max(1, int(std::floor((hi[a] - lo[a]) / cell_min)));
      cell_[a] = (hi[a] - lo[a]) / n_[a];
    }
    head_.assign(std::size_t(n_[0]) * n_[1] * n_[2], -1);
  }
  bool inside(Vec3 r) const {
    for (int a = 0; a < 3; ++a)
      if (!(r[a] >= lo_[a] && r[a] < lo_[a] + n_[a] * cell_[a])) return false;
    return true;
  }
  void add(Vec3 r) {  // r inside()
    const std::size_t c = cell_index(coord(r, 0), coord(r, 1), coord(r, 2));
    next_.push_back(head_[c]);
    pts_.push_back(r);
    head_[c] = int(pts_.size() - 1);
  }
  // Is any point closer than sqrt(r2) to r (r inside())?
  bool any_within(Vec3 r, double r2) const {
    const int cx = coord(r, 0), cy = coord(r, 1), cz = coord(r, 2);
    for (int z = std::max(0, cz - 1); z <= std::min(n_[2] - 1, cz + 1); ++z)
      for (int y = std::max(0, cy - 1); y <= std::min(n_[1] - 1, cy + 1); ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(n_[0] - 1, cx + 1); ++x)
          for (int k = head_[cell_index(x, y, z)]; k >= 0; k = next_[k]) {
            const Vec3 d = pts_[k] - r;
            if (dot(d, d) < r2) return true;
          }
    return false;
  }

 private:
  int coord(Vec3 r, int a) const {
    return std::clamp(int(std::floor((r[a] - lo_[a]) / cell_[a])), 0, n_[a] - 1);
  }
  std::size_t cell_index(int x, int y, int z) const {
    return (std::size_t(z) * n_[1] + y) * n_[0] + x;
  }
  Vec3 lo_;
  int n_[3];
  double cell_[3];
  std::vector<int> head_, next_;
  std::vector<Vec3> pts_;
};
}  // namespace

SiteLattice::SiteLattice(const InflowSpec& f) : lo(f.lo), spacing(f.spacing) {
  for (int a = 0; a < 3; ++a) n[a] = sites_along(f.lo[a], f.hi[a], f.spacing);
}

Vec3 SiteLattice::site(std::size_t k) const {
  const std::size_t i = k % n[0], j = (k / n[0]) % n[1], l = k / (std::size_t(n[0]) * n[1]);
  return {lo.x + (double(i) + 0.5) * spacing, lo.y + (double(j) + 0.5) * spacing,
          lo.z + (double(l) + 0.5) * spacing};
}

std::vector<Vec3> choose_free_sites(const InflowSpec& f, const Particles& p, const Domain& d,
                                    std::size_t wanted, SplitMix64& rng) {
  std::vector<Vec3> chosen;
  const SiteLattice lattice(f);
  const std::size_t n_sites = lattice.size();
  if (wanted == 0 || n_sites == 0) return chosen;
  // Every point within min_distance of a site (sites stay inside the box) is in the hash.
  const double md = f.min_distance, md2 = md * md;
  const Vec3 grow{md, md, md};
  PointHash hash(f.lo - 1.01 * grow, f.hi + 1.01 * grow, md);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 r{p.x[i], p.y[i], p.z[i]};
    if (hash.inside(r)) hash.add(r);
  }
  // Groups of sites tried one after the other: the layers across f.downstream, most
  // downstream first (one group when there is no direction); random order within a group.
  std::vector<std::uint32_t> order(n_sites);
  std::iota(order.begin(), order.end(), 0u);
  std::vector<std::int64_t> layer(n_sites, 0);
  if (norm(f.downstream) > 0) {
    for (std::size_t k = 0; k < n_sites; ++k)
      layer[k] = -std::int64_t(std::floor(dot(lattice.site(k) - f.lo, f.downstream) / f.spacing));
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return layer[a] < layer[b]; });
  }
  const double amp = f.jitter * f.spacing;
  std::size_t group_end = 0;
  for (std::size_t k = 0; k < n_sites && chosen.size() < wanted; ++k) {
    if (k == group_end)
      while (group_end < n_sites && layer[order[group_end]] == layer[order[k]]) ++group_end;
    std::swap(order[k], order[k + rng.below(group_end - k)]);
    Vec3 r = lattice.site(order[k]);
    for (int a = 0; a < 3; ++a) {
      r[a] += amp * (2.0 * rng.uniform() - 1.0);
      // Inside the box; the upper face is open (lo <= r < hi), like the bodies' boxes.
      r[a] = std::clamp(r[a], f.lo[a], std::nextafter(f.hi[a], f.lo[a]));
    }
    if (hash.any_within(r, md2)) continue;
    // The site and, across periodic sides, its images (the later sites must keep away).
    for (int sz = -1; sz <= 1; ++sz)
      for (int sy = -1; sy <= 1; ++sy)
        for (int sx = -1; sx <= 1; ++sx) {
          const int s[3] = {sx, sy, sz};
          Vec3 img = r;
          bool ok = true;
          for (int a = 0; a < 3; ++a) {
            if (s[a] != 0 && !d.periodic[a]) ok = false;
            img[a] += s[a] * d.length(a);
          }
          if (ok && hash.inside(img)) hash.add(img);
        }
    chosen.push_back(r);
  }
  return chosen;
}

InflowOutflow::InflowOutflow(const CaseConfig& cfg)
    : remove_escaped_(cfg.escape == "remove"), v0_(cfg.dx * cfg.dx * cfg.dx) {
  for (std::size_t k = 0; k < cfg.inflows.size(); ++k) {
    Source s;
    s.spec = cfg.inflows[k];
    // One stream per source from the run seed; the first draws decorrelate nearby seeds.
    s.rng.state = cfg.seed * 0x2545f4914f6cdd1dull + 0x632be59bd9b4e019ull * (k + 1);
    s.rng.next();
    sources_.push_back(std::move(s));
  }
  for (const auto& o : cfg.outflows) sinks_.push_back({o, 0});
}

InflowOutflow::Plan InflowOutflow::plan(const Particles& p, const Domain& d, double t,
                                        double margin) {
  Plan plan;
  for (auto& s : sources_) {
    const double owed = owed_volume(s, t);
    if (!(owed >= v0_)) continue;
    auto wanted = std::size_t(std::floor(owed / v0_ + 1e-9));
    const auto batch = std::size_t(std::max(1, s.spec.batch));
    wanted -= wanted % batch;  // whole drops only
    if (wanted == 0) continue;
    const auto sites = choose_free_sites(s.spec, p, d, wanted, s.rng);
    if (sites.size() < wanted) ++s.shortfall_steps;
    s.n_injected += sites.size();
    for (const Vec3& r : sites) plan.inserted.push_back({r, s.spec.velocity});
  }
  if (sinks_.empty() && !remove_escaped_) return plan;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    if (p.kind[i] != Kind::fluid) continue;
    const Vec3 r{p.x[i], p.y[i], p.z[i]};
    if (remove_escaped_) {
      bool out = false;
      for (int a = 0; a < 3; ++a)
        out = out || (!d.periodic[a] && (r[a] < d.lo[a] - margin || r[a] > d.hi[a] + margin));
      if (out) {  // (a non-finite position is left for the health check)
        ++escaped_;
        plan.removed.push_back(std::uint32_t(i));
        continue;
      }
    }
    for (auto& k : sinks_)
      if (k.spec.region.contains(r)) {
        ++k.n_removed;
        plan.removed.push_back(std::uint32_t(i));
        break;
      }
  }
  return plan;
}

double InflowOutflow::owed_volume(const Source& s, double t) const {
  return pfsph::requested_volume(s.spec, t) - double(s.n_injected) * v0_;
}

double InflowOutflow::requested_volume(double t) const {
  double v = 0;
  for (const auto& s : sources_) v += pfsph::requested_volume(s.spec, t);
  return v;
}

std::uint64_t InflowOutflow::n_injected() const {
  std::uint64_t n = 0;
  for (const auto& s : sources_) n += s.n_injected;
  return n;
}

std::uint64_t InflowOutflow::n_removed() const {
  std::uint64_t n = 0;
  for (const auto& k : sinks_) n += k.n_removed;
  return n;
}

std::vector<SourceReport> InflowOutflow::source_reports(double t) const {
  std::vector<SourceReport> r;
  for (const auto& s : sources_)
    r.push_back({s.spec.name, pfsph::requested_volume(s.spec, t), double(s.n_injected) * v0_,
                 s.n_injected, s.shortfall_steps});
  return r;
}

std::vector<SinkReport> InflowOutflow::sink_reports() const {
  std::vector<SinkReport> r;
  for (const auto& k : sinks_) r.push_back({k.spec.name, k.n_removed, double(k.n_removed) * v0_});
  return r;
}

// Layout: u64 n_sources, per source (u64 n_injected, u64 shortfall_steps, u64 rng state);
// u64 n_sinks, per sink u64 n_removed; u64 escaped.
std::string InflowOutflow::state() const {
  std::vector<std::uint64_t> w{sources_.size()};
  for (const auto& s : sources_) w.insert(w.end(), {s.n_injected, s.shortfall_steps, s.rng.state});
  w.push_back(sinks_.size());
  for (const auto& k : sinks_) w.push_back(k.n_removed);
  w.push_back(escaped_);
  return std::string(reinterpret_cast<const char*>(w.data()), w.size() * sizeof(w[0]));
}

void InflowOutflow::restore(std::string_view bytes) {
  std::vector<std::uint64_t> w(bytes.size() / 8);
  if (bytes.size() % 8) throw std::runtime_error("checkpoint inflow/outflow state: bad size");
  std::memcpy(w.data(), bytes.data(), bytes.size());
  std::size_t k = 0;
  auto get = [&]() {
    if (k >= w.size()) throw std::runtime_error("checkpoint inflow/outflow state ends early");
    return w[k++];
  };
  const auto ns = get();
  if (ns != sources_.size())
    throw std::runtime_error(fmt::format(
        "the checkpoint has {} [[inflow]] source(s), the case {}: sources cannot be added or "
        "removed on restart",
        ns, sources_.size()));
  for (auto& s : sources_) {
    s.n_injected = get();
    s.shortfall_steps = get();
    s.rng.state = get();
  }
  const auto nk = get();
  if (nk != sinks_.size())
    throw std::runtime_error(fmt::format(
        "the checkpoint has {} [[outflow]] sink(s), the case {}: sinks cannot be added or "
        "removed on restart",
        nk, sinks_.size()));
  for (auto& s : sinks_) s.n_removed = get();
  escaped_ = get();
  if (k != w.size()) throw std::runtime_error("checkpoint inflow/outflow state: trailing bytes");
}

}  // namespace pfsph

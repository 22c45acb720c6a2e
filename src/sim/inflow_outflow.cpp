#include "sim/inflow_outflow.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <numeric>
#include <span>
#include <stdexcept>
#include <unordered_map>

#include "geometry/fracture.hpp"
#include "io/case_file.hpp"

namespace pfsph {

double inflow_rate(const InflowSpec& f, double t) { return piecewise_linear(f.schedule, t); }

double requested_volume(const InflowSpec& f, double t) {
  const double a = f.start, b = std::min(t, f.end);
  if (!(b > a) || f.schedule.empty()) return 0.0;
  // Q is linear between consecutive breakpoints (and constant outside them): the trapezoid
  // rule on each piece of [a, b] is exact. (Halves summed, not a halved sum: the same bits,
  // without overflow at Q near the largest double.)
  std::vector<double> cuts{a, b};
  for (const auto& pt : f.schedule)
    if (pt.first > a && pt.first < b) cuts.push_back(pt.first);
  std::sort(cuts.begin(), cuts.end());
  double v = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
    v += (0.5 * inflow_rate(f, cuts[k]) + 0.5 * inflow_rate(f, cuts[k + 1])) * (cuts[k + 1] - cuts[k]);
  return v;
}

namespace {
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

// The particles of p (its solids alone with solids_only) within min_distance of a pour
// box's sites, hashed in cells of min_distance (the sites stay inside the box).
PointHash points_near_box(const InflowSpec& f, const Particles& p, bool solids_only) {
  const double md = f.min_distance;
  const Vec3 grow{md, md, md};
  PointHash hash(f.lo - 1.01 * grow, f.hi + 1.01 * grow, md);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 r{p.x[i], p.y[i], p.z[i]};
    if ((!solids_only || p.kind[i] == Kind::solid) && hash.inside(r)) hash.add(r);
  }
  return hash;
}
}  // namespace

SiteLattice::SiteLattice(const InflowSpec& f) : lo(f.lo), spacing(f.spacing) {
  for (int a = 0; a < 3; ++a) n[a] = f.sites_along(a);
}

Vec3 SiteLattice::site(std::size_t k) const {
  const std::size_t i = k % n[0], j = (k / n[0]) % n[1], l = k / (std::size_t(n[0]) * n[1]);
  return {lo.x + (double(i) + 0.5) * spacing, lo.y + (double(j) + 0.5) * spacing,
          lo.z + (double(l) + 0.5) * spacing};
}

SiteOrder SiteOrder::of(const InflowSpec& f) {
  const SiteLattice lattice(f);
  const std::size_t n_sites = lattice.size();
  SiteOrder o;
  o.order.resize(n_sites);
  std::iota(o.order.begin(), o.order.end(), 0u);
  o.layer.assign(n_sites, 0);
  if (norm(f.downstream) > 0) {
    for (std::size_t k = 0; k < n_sites; ++k)
      o.layer[k] = -std::int64_t(std::floor(dot(lattice.site(k) - f.lo, f.downstream) / f.spacing));
    std::stable_sort(o.order.begin(), o.order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return o.layer[a] < o.layer[b]; });
  }
  return o;
}

std::vector<Vec3> choose_free_sites(const InflowSpec& f, const Particles& p, const Domain& d,
                                    std::size_t wanted, SplitMix64& rng,
                                    const std::function<bool(Vec3)>& allowed, const SiteOrder* site_order,
                                    std::span<const Vec3> planned) {
  std::vector<Vec3> chosen;
  const SiteLattice lattice(f);
  const std::size_t n_sites = lattice.size();
  if (wanted == 0 || n_sites == 0) return chosen;
  SiteOrder own;
  if (!site_order) {
    own = SiteOrder::of(f);
    site_order = &own;
  }
  // Every point within min_distance of a site (sites stay inside the box) is in the hash.
  const double md = f.min_distance, md2 = md * md;
  PointHash hash = points_near_box(f, p, /*solids_only=*/false);
  // A point and, across periodic sides, its images (p has its ghosts; new points do not).
  auto add_with_images = [&](Vec3 r) {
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
  };
  // Sites other sources took in this plan: not in p yet, but as close to keep away from.
  for (const Vec3& r : planned) add_with_images(r);
  // Groups of sites tried one after the other: the layers across f.downstream, most
  // downstream first (one group when there is no direction); random order within a group:
  // a Fisher-Yates shuffle of each group as far as it is tried, the positions it moved held
  // apart (`moved`), so a call costs the sites tried, not the box's sites.
  const std::vector<std::uint32_t>& base = site_order->order;
  const std::vector<std::int64_t>& layer = site_order->layer;
  std::unordered_map<std::size_t, std::uint32_t> moved;
  auto at = [&](std::size_t j) {
    const auto it = moved.find(j);
    return it == moved.end() ? base[j] : it->second;
  };
  const double amp = f.jitter * f.spacing;
  std::size_t group_end = 0;
  for (std::size_t k = 0; k < n_sites && chosen.size() < wanted; ++k) {
    // (a swap stays within its group: the groups are those of the base order)
    if (k == group_end)
      while (group_end < n_sites && layer[base[group_end]] == layer[base[k]]) ++group_end;
    const std::size_t j = k + rng.below(group_end - k);
    const std::uint32_t site_k = at(k), site_j = at(j);
    moved[j] = site_k;
    moved[k] = site_j;
    Vec3 r = lattice.site(site_j);
    for (int a = 0; a < 3; ++a) {
      r[a] += amp * (2.0 * rng.uniform() - 1.0);
      // Inside the box; the upper face is open (lo <= r < hi), like the bodies' boxes.
      r[a] = std::clamp(r[a], f.lo[a], std::nextafter(f.hi[a], f.lo[a]));
    }
    if (allowed && !allowed(r)) continue;
    if (hash.any_within(r, md2)) continue;
    add_with_images(r);  // (the later sites must keep away from it and its images)
    chosen.push_back(r);
  }
  return chosen;
}

std::vector<std::string> sources_beside_walls(const CaseConfig& cfg) {
  std::vector<std::string> out;
  for (const InflowSpec& f : cfg.inflows) {
    if (!f.within.empty()) continue;
    for (const BodySpec& b : cfg.bodies) {
      if (b.shape != "fracture" || b.fracture.backing != "follow") continue;
      const FractureShape shape(b.fracture, cfg.dx);
      const SiteLattice lattice(f);
      std::size_t beside = 0;
      for (std::size_t k = 0; k < lattice.size(); ++k) {
        const Vec3 r = lattice.site(k), l = shape.frame().to_local(r);
        if (l.x >= 0 && l.x < b.fracture.width && l.y >= 0 && l.y < b.fracture.length && !shape.in_gap(r) &&
            !shape.contains(r))
          ++beside;
      }
      if (beside > 0)
        out.push_back(fmt::format(
            "{}:{}: [[inflow]] '{}': {} of the {} sites of its box lie beside the walls of fracture '{}' (backing = "
            "\"follow\": the space there is empty, neither gap nor rock), where it would pour water too; give "
            "within = \"{}\" to use only the sites in the gap",
            cfg.file, f.source_line, f.name, beside, lattice.size(), b.name, b.name));
    }
  }
  return out;
}

void add_run_warnings(CaseConfig& cfg) {
  for (std::string& w : sources_beside_walls(cfg)) cfg.warnings.push_back(std::move(w));
  if (std::string w = no_water_warning(cfg); !w.empty()) cfg.warnings.push_back(std::move(w));
}

namespace {
// Does every site of a pour box (its lattice, without jitter) lie within min_distance of
// a solid particle of p, or outside what `allowed` allows? Such a box can never insert: a
// box placed inside a wall (fluid in it only makes it wait).
bool box_blocked_by_solids(const InflowSpec& f, const Particles& p, const std::function<bool(Vec3)>& allowed) {
  const double md = f.min_distance;
  const PointHash hash = points_near_box(f, p, /*solids_only=*/true);
  const SiteLattice lattice(f);
  for (std::size_t k = 0; k < lattice.size(); ++k) {
    const Vec3 r = lattice.site(k);
    if ((!allowed || allowed(r)) && !hash.any_within(r, md * md)) return false;
  }
  return true;
}
}  // namespace

std::string InflowOutflow::blocked_box_message(const Source& s) const {
  return fmt::format("{}:{}: [[inflow]] '{}': no site of its box (lo, hi) lies farther than min_distance = {} m from "
                     "every solid particle{}, so it can insert nothing: expected a box across open space",
                     file_, s.spec.source_line, s.spec.name, s.spec.min_distance,
                     s.gap ? " inside the gap of the fracture it is within" : "");
}

void InflowOutflow::refuse_blocked_boxes(const Particles& near) {
  for (Source& s : sources_) {
    if (s.buffer()) continue;
    if (box_blocked_by_solids(s.spec, near, s.allowed())) throw CaseError(blocked_box_message(s));
    s.box_checked = true;  // (it stays open: the solids never move)
  }
}

InflowOutflow::InflowOutflow(const CaseConfig& cfg)
    : remove_escaped_(cfg.escape == "remove"), v0_(cfg.dx * cfg.dx * cfg.dx), file_(cfg.file) {
  for (std::size_t k = 0; k < cfg.inflows.size(); ++k) {
    Source s;
    s.spec = cfg.inflows[k];
    // One stream per source from the run seed; the first draws decorrelate nearby seeds.
    s.rng.state = cfg.seed * 0x2545f4914f6cdd1dull + 0x632be59bd9b4e019ull * (k + 1);
    s.rng.next();
    if (s.buffer()) s.next_layer = -std::int64_t(s.n_layers_box() - 1);
    if (!s.spec.within.empty()) {
      const auto body = std::find_if(cfg.bodies.begin(), cfg.bodies.end(), [&](const BodySpec& b) {
        return b.name == s.spec.within && b.shape == "fracture";
      });
      if (body == cfg.bodies.end())
        throw CaseError(fmt::format("{}:{}: key 'inflow.{}.within': \"{}\" names no fracture body",
                                    cfg.file, s.spec.source_line, s.spec.name, s.spec.within));
      s.gap = std::make_shared<const FractureShape>(body->fracture, cfg.dx);
      const SiteLattice lattice(s.spec);
      bool any = false;
      for (std::size_t k = 0; k < lattice.size() && !any; ++k) any = s.gap->in_gap(lattice.site(k));
      if (!any)
        throw CaseError(fmt::format(
            "{}:{}: key 'inflow.{}.within': no site of the insertion box lies in the gap of "
            "fracture '{}': expected a box (lo, hi) that reaches into the aperture",
            cfg.file, s.spec.source_line, s.spec.name, s.spec.within));
    }
    sources_.push_back(std::move(s));
  }
  for (const auto& o : cfg.outflows) sinks_.push_back({o, 0});
}

std::function<bool(Vec3)> InflowOutflow::Source::allowed() const {
  if (!gap) return {};
  return [g = gap.get()](Vec3 r) { return g->in_gap(r); };
}

// ---------------------------------------------------------------- inlet buffers

int InflowOutflow::Source::n_layers_box() const {
  const int a = spec.buffer_axis;
  return spec.sites_along(a);
}

// Downstream coordinate xi = sign * x[axis]: the upstream face is lo (sign +1) or hi (-1).
double InflowOutflow::Source::upstream() const {
  const int a = spec.buffer_axis;
  return spec.buffer_sign > 0 ? spec.lo[a] : -spec.hi[a];
}

double InflowOutflow::requested(const Source& s, double t) const {
  if (!s.continued) return pfsph::requested_volume(s.spec, t);
  // The volume at the restart plus the new Q's integral since (both over [start, end]).
  return s.volume_then + (pfsph::requested_volume(s.spec, t) - pfsph::requested_volume(s.spec, s.since));
}

double InflowOutflow::buffer_offset(const Source& s, double t) const {
  return requested(s, t) * s.spec.spacing / (double(s.sites.size()) * v0_);
}

double InflowOutflow::buffer_speed(const Source& s, double t) const {
  if (t < s.spec.start || t >= s.spec.end) return 0.0;
  return inflow_rate(s.spec, t) * s.spec.spacing / (double(s.sites.size()) * v0_);
}

// The sites of one layer: the box's lattice across the axis, less those that a solid
// particle (locals and ghosts) comes closer to than min_distance anywhere along the layers'
// path (from the upstream layer's centre to the downstream face). Solids never move, so
// this is found once (and again, identically, after a restart).
void InflowOutflow::find_buffer_sites(Source& s, const Particles& p) const {
  const InflowSpec& f = s.spec;
  const int a = f.buffer_axis, b = (a + 1) % 3, c = (a + 2) % 3;
  const double sp = f.spacing, md = f.min_distance, md2 = md * md;
  const int nb = f.sites_along(b), nc = f.sites_along(c);
  const double path_lo = s.upstream() + 0.5 * sp, path_hi = s.upstream() + s.n_layers_box() * sp;
  std::vector<std::uint8_t> blocked(std::size_t(nb) * nc, 0);
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (p.kind[j] != Kind::solid) continue;
    const Vec3 r{p.x[j], p.y[j], p.z[j]};
    const double xi = f.buffer_sign * r[a];
    const double da = xi < path_lo ? path_lo - xi : (xi > path_hi ? xi - path_hi : 0.0);
    if (da >= md) continue;
    // Sites whose lateral distance can be below md: an index window around r.
    const int ib0 = std::max(0, int(std::floor((r[b] - md - f.lo[b]) / sp - 0.5)));
    const int ib1 = std::min(nb - 1, int(std::ceil((r[b] + md - f.lo[b]) / sp - 0.5)));
    const int ic0 = std::max(0, int(std::floor((r[c] - md - f.lo[c]) / sp - 0.5)));
    const int ic1 = std::min(nc - 1, int(std::ceil((r[c] + md - f.lo[c]) / sp - 0.5)));
    for (int ic = ic0; ic <= ic1; ++ic)
      for (int ib = ib0; ib <= ib1; ++ib) {
        const double db = r[b] - (f.lo[b] + (ib + 0.5) * sp), dc = r[c] - (f.lo[c] + (ic + 0.5) * sp);
        if (da * da + db * db + dc * dc < md2) blocked[std::size_t(ic) * nb + ib] = 1;
      }
  }
  s.sites.clear();
  for (int ic = 0; ic < nc; ++ic)
    for (int ib = 0; ib < nb; ++ib) {
      if (blocked[std::size_t(ic) * nb + ib]) continue;
      Vec3 r{};
      r[b] = f.lo[b] + (ib + 0.5) * sp;
      r[c] = f.lo[c] + (ic + 0.5) * sp;
      if (s.gap) {  // within: in the gap at every layer centre of the path
        bool inside = true;
        for (int k = 0; k < s.n_layers_box() && inside; ++k) {
          Vec3 q = r;
          q[a] = f.buffer_sign * (path_lo + k * sp);
          inside = s.gap->in_gap(q);
        }
        if (!inside) continue;
      }
      s.sites.push_back(r);  // (r[a] is set per layer)
    }
  if (s.sites.empty())
    throw std::runtime_error(fmt::format(
        "{}:{}: [[inflow]] '{}': the buffer has no free site across its box: every site lies "
        "within min_distance = {} m of a solid particle{}: expected a box (lo, hi) across open space",
        file_, f.source_line, f.name, md, s.gap ? " or leaves the gap of the fracture it is within" : ""));
  if (s.n_site != 0 && s.n_site != s.sites.size())
    throw std::runtime_error(fmt::format(
        "{}:{}: [[inflow]] '{}': the checkpoint's buffer has {} sites per layer, the case's "
        "solids leave {}: the walls or the box changed since the checkpoint",
        file_, f.source_line, f.name, s.n_site, s.sites.size()));
  s.n_site = s.sites.size();
  s.sites_found = true;
}

bool InflowOutflow::is_buffered(std::uint64_t id) const {
  for (const auto& s : sources_)
    for (const Layer& l : s.layers)
      if (id >= l.first_id && id < l.first_id + s.n_site) return true;
  return false;
}

void InflowOutflow::drive(Particles& p, double t) {
  for (auto& s : sources_) {
    if (!s.buffer() || s.layers.empty()) continue;
    if (!s.sites_found) find_buffer_sites(s, p);
    const InflowSpec& f = s.spec;
    const int a = f.buffer_axis;
    const double sp = f.spacing, base = s.upstream() + 0.5 * sp + buffer_offset(s, t);
    const Vec3 v = buffer_speed(s, t) * f.downstream;
    const std::uint64_t n_site = s.sites.size();
    const std::uint64_t id_lo = s.layers.front().first_id, id_hi = s.layers.back().first_id + n_site;
    const Layer* layers = s.layers.data();
    const long n_layers = long(s.layers.size());
    const std::vector<Vec3>& sites = s.sites;
#pragma omp parallel for schedule(static)
    for (long li = 0; li < long(p.n_local); ++li) {
      const std::size_t i = std::size_t(li);
      const std::uint64_t id = p.id[i];
      if (id < id_lo || id >= id_hi || p.kind[i] != Kind::fluid) continue;
      // The layer holding this id: the last one starting at or below it (layers are few).
      long L = n_layers - 1;
      while (L > 0 && layers[L].first_id > id) --L;
      const std::uint64_t m = id - layers[L].first_id;
      if (m >= n_site) continue;  // an id of another source between two layers
      Vec3 r = sites[m];
      r[a] = f.buffer_sign * (base - double(layers[L].k) * sp);
      p.x[i] = r.x; p.y[i] = r.y; p.z[i] = r.z;
      p.vx[i] = v.x; p.vy[i] = v.y; p.vz[i] = v.z;
      p.vbx[i] = float(v.x); p.vby[i] = float(v.y); p.vbz[i] = float(v.z);
      p.ax[i] = 0; p.ay[i] = 0; p.az[i] = 0;
    }
  }
}

// A buffer at the end of a step: new layers enter at the upstream face for every spacing
// the buffer has moved (the first n_L fill the box at its start), and layers whose centre
// has reached the downstream face are released.
void InflowOutflow::plan_buffer(Source& s, const Particles& p, double t, std::uint64_t next_id,
                                Plan& plan) {
  if (t < s.spec.start) return;
  if (!s.sites_found) find_buffer_sites(s, p);
  const InflowSpec& f = s.spec;
  const int a = f.buffer_axis, n_l = s.n_layers_box();
  const double sp = f.spacing, off = buffer_offset(s, t), base = s.upstream() + 0.5 * sp + off;
  const Vec3 v = buffer_speed(s, t) * f.downstream;
  // A buffer that moves more than its own thickness in one step (a Q far too large for the
  // box's cross-section) would skip layers, and at an absurd Q overflow the layer count.
  const double layers_due = std::floor(off / sp + 1e-9) - double(s.next_layer) + 1.0;
  if (!(layers_due <= double(n_l) + 1.0))
    throw std::runtime_error(fmt::format(
        "{}:{}: inflow '{}': at t = {:.6g} s its inlet buffer would move {:.3g} layers in one step, more "
        "than the {} the box holds (a speed of {:.3g} m/s for Q = {:.6g} m^3/s through {} sites): "
        "expected a smaller inflow.{}.Q, or a box wider across the flow",
        file_, f.source_line, f.name, t, layers_due, n_l, norm(v), inflow_rate(f, t), s.sites.size(), f.name));
  const auto newest = std::int64_t(std::floor(off / sp + 1e-9));
  for (; s.next_layer <= newest; ++s.next_layer) {
    s.layers.push_back({s.next_layer, next_id + plan.inserted.size()});
    for (Vec3 r : s.sites) {
      r[a] = f.buffer_sign * (base - double(s.next_layer) * sp);
      plan.inserted.push_back({r, v});
    }
  }
  // Released: centre at or past the downstream face, up + n_L s.
  const double exit = s.upstream() + n_l * sp - 1e-9 * sp;
  std::size_t gone = 0;
  while (gone < s.layers.size() && base - double(s.layers[gone].k) * sp >= exit) ++gone;
  s.n_injected += gone * s.sites.size();
  s.layers.erase(s.layers.begin(), s.layers.begin() + long(gone));
}

std::vector<std::pair<Vec3, Vec3>> InflowOutflow::sources_reach() const {
  std::vector<std::pair<Vec3, Vec3>> boxes;
  for (const auto& s : sources_) {
    // choose_free_sites hashes points within 1.01 min_distance of the box; a buffer's
    // blocking solids lie within min_distance of its sites, inside the box.
    const double g = 1.02 * s.spec.min_distance;
    boxes.push_back({s.spec.lo - Vec3{g, g, g}, s.spec.hi + Vec3{g, g, g}});
  }
  return boxes;
}

void InflowOutflow::find_missing_buffer_sites(const Particles& near) {
  for (auto& s : sources_)
    if (s.buffer() && !s.sites_found) find_buffer_sites(s, near);
}

std::vector<std::uint64_t> InflowOutflow::removal_counts() const {
  std::vector<std::uint64_t> c;
  for (const auto& k : sinks_) c.push_back(k.n_removed);
  c.push_back(escaped_);
  return c;
}

void InflowOutflow::set_removal_counts(const std::vector<std::uint64_t>& c) {
  if (c.size() != sinks_.size() + 1) throw std::logic_error("InflowOutflow::set_removal_counts: size");
  for (std::size_t k = 0; k < sinks_.size(); ++k) sinks_[k].n_removed = c[k];
  escaped_ = c.back();
}

InflowOutflow::Plan InflowOutflow::plan(const Particles& near, const Particles& p, const Domain& d,
                                        double t, double margin, std::uint64_t next_id) {
  Plan plan;
  std::vector<Vec3> planned;  // plan.inserted's positions so far
  for (auto& s : sources_) {
    if (s.buffer()) {
      plan_buffer(s, near, t, next_id, plan);
      continue;
    }
    const double owed = owed_volume(s, t);
    if (!(owed >= v0_ * (1.0 - 1e-9))) continue;  // (the tolerance of the floor below)
    // Whole drops only, counted in double: an absurd Q (a step limit without time.end
    // escapes the case file's volume check) owes more particles than a size_t holds.
    const double due = std::floor(owed / v0_ + 1e-9);
    const double due_whole =
        std::isfinite(due) ? due - std::fmod(due, double(std::max(1, s.spec.batch))) : due;
    // No call fills more than the box's sites (choose_free_sites draws the same either way),
    // so the cap changes nothing but the cast; the shortfall compares with the full count.
    const std::size_t n_sites = SiteLattice(s.spec).size();
    const std::size_t wanted = due_whole < double(n_sites) ? std::size_t(due_whole) : n_sites;
    if (!(due_whole >= 1)) continue;
    if (!s.site_order) s.site_order = std::make_shared<const SiteOrder>(SiteOrder::of(s.spec));
    // The earlier sources' new particles are not in `near` yet: their boxes may overlap.
    planned.resize(plan.inserted.size());
    for (std::size_t k = 0; k < planned.size(); ++k) planned[k] = plan.inserted[k].r;
    const auto sites =
        choose_free_sites(s.spec, near, d, wanted, s.rng, s.allowed(), s.site_order.get(), planned);
    if (double(sites.size()) < due_whole) {
      ++s.shortfall_steps;
      if (sites.empty() && !s.box_checked && box_blocked_by_solids(s.spec, near, s.allowed()))
        throw std::runtime_error(blocked_box_message(s));
      s.box_checked = true;
    }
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
  return requested(s, t) - double(s.n_injected) * v0_;
}

bool InflowOutflow::will_inject(double t, double until) const {
  const double last = until > 0 ? until : 1e300;
  for (const auto& s : sources_) {
    if (s.buffer()) {
      if (s.spec.start < last && t < std::min(s.spec.end, last)) return true;
      continue;
    }
    // (plan()'s test: a whole batch owed, with the tolerance of its floor)
    if (std::floor(owed_volume(s, last) / v0_ + 1e-9) >= double(std::max(1, s.spec.batch))) return true;
  }
  return false;
}

double InflowOutflow::requested_volume(double t) const {
  double v = 0;
  for (const auto& s : sources_) v += requested(s, t);
  return v;
}

std::uint64_t InflowOutflow::n_injected() const {
  std::uint64_t n = 0;
  for (const auto& s : sources_) n += s.n_injected;
  return n;
}

std::uint64_t InflowOutflow::n_created() const {
  std::uint64_t n = 0;
  for (const auto& s : sources_) n += s.n_injected + s.layers.size() * s.n_site;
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
    r.push_back({s.spec.name, requested(s, t), double(s.n_injected) * v0_,
                 double(s.layers.size() * s.n_site) * v0_, s.n_injected, s.shortfall_steps,
                 double(std::max(1, s.spec.batch)) * v0_});
  return r;
}

std::vector<SinkReport> InflowOutflow::sink_reports() const {
  std::vector<SinkReport> r;
  for (const auto& k : sinks_) r.push_back({k.spec.name, k.n_removed, double(k.n_removed) * v0_});
  return r;
}

// Layout: u64 n_sources, per source (u64 n_injected, u64 shortfall_steps, u64 rng state,
// and for a buffer: u64 sites per layer, i64 next_layer, u64 n_layers, per layer i64 k and
// u64 first_id);
// u64 n_sinks, per sink u64 n_removed; u64 escaped; per source the requested volume at t
// (f64 bits); per source u64 continued, f64 since, f64 volume_then (how that volume is
// formed after a Q changed at a restart). (A buffer's sites are found again from the solids.)
std::string InflowOutflow::state(double t) const {
  std::vector<std::uint64_t> w{sources_.size()};
  for (const auto& s : sources_) {
    w.insert(w.end(), {s.n_injected, s.shortfall_steps, s.rng.state});
    if (!s.buffer()) continue;
    w.insert(w.end(), {s.n_site, std::uint64_t(s.next_layer), s.layers.size()});
    for (const Layer& l : s.layers) w.insert(w.end(), {std::uint64_t(l.k), l.first_id});
  }
  w.push_back(sinks_.size());
  for (const auto& k : sinks_) w.push_back(k.n_removed);
  w.push_back(escaped_);
  auto bits_of = [](double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    return bits;
  };
  // (last, so that states without them still read) each source's requested volume at t
  for (const auto& s : sources_) w.push_back(bits_of(requested(s, t)));
  // (since session 30) and how it is formed: whether the schedule changed at an earlier
  // restart, and since when, from what volume (a second restart goes on with the same sum;
  // formed afresh from t it differed in the last bit)
  for (const auto& s : sources_) w.insert(w.end(), {std::uint64_t(s.continued), bits_of(s.since), bits_of(s.volume_then)});
  return std::string(reinterpret_cast<const char*>(w.data()), w.size() * sizeof(w[0]));
}

void InflowOutflow::restore(std::string_view bytes, double t) {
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
    if (!s.buffer()) continue;
    s.n_site = get();
    s.next_layer = std::int64_t(get());
    const auto n_layers = get();
    if (n_layers > (w.size() - k) / 2)  // (two words a layer: a damaged count allocates nothing)
      throw std::runtime_error("checkpoint inflow/outflow state ends early");
    s.layers.resize(n_layers);
    for (Layer& l : s.layers) {
      l.k = std::int64_t(get());
      l.first_id = get();
    }
  }
  const auto nk = get();
  if (nk != sinks_.size())
    throw std::runtime_error(fmt::format(
        "the checkpoint has {} [[outflow]] sink(s), the case {}: sinks cannot be added or "
        "removed on restart",
        nk, sinks_.size()));
  for (auto& s : sinks_) s.n_removed = get();
  escaped_ = get();
  auto get_double = [&] {
    const std::uint64_t bits = get();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  };
  if (k < w.size()) {  // (written since session 23) the requested volumes at the restart time
    std::vector<double> at_t(sources_.size());
    for (double& v : at_t) v = get_double();
    const bool formed = k < w.size();  // (since session 30) how each was formed
    for (std::size_t i = 0; i < sources_.size(); ++i) {
      Source& s = sources_[i];
      if (formed) {
        s.continued = get() != 0;
        s.since = get_double();
        s.volume_then = get_double();
      }
      // The schedule of this restart gives the checkpoint's volume at t to the bit, formed as
      // the run formed it: it goes on so. Otherwise (Q changed before t, or an older
      // checkpoint whose formation is unknown and differs) from that volume at t on.
      const double again = formed && s.continued
                               ? s.volume_then + (pfsph::requested_volume(s.spec, t) -
                                                  pfsph::requested_volume(s.spec, s.since))
                               : pfsph::requested_volume(s.spec, t);
      if (!(formed && again == at_t[i])) {
        s.continued = at_t[i] != pfsph::requested_volume(s.spec, t);
        s.since = t;
        s.volume_then = at_t[i];
      }
    }
  }
  if (k != w.size()) throw std::runtime_error("checkpoint inflow/outflow state: trailing bytes");
}

}  // namespace pfsph

#include "sim/richards_coupling.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <omp.h>
#include <stdexcept>
#include <type_traits>

#include "core/halo.hpp"
#include "core/parallel_errors.hpp"
#include "physics/kernels.hpp"

namespace pfsph {

void RichardsCoupling::setup(const CaseConfig& cfg, double mass, const Particles& p) {
  materials_.assign(cfg.materials.size(), std::nullopt);
  porous_.assign(cfg.materials.size(), 0);
  const double gnorm = norm(cfg.g);
  const double rho_g = cfg.rho0 * gnorm;
  for (std::size_t k = 0; k < cfg.materials.size(); ++k) {
    const SolidMaterial& m = cfg.materials[k];
    if (!m.porous) continue;
    materials_[k] = RichardsMaterial::make(
        VanGenuchten::make(m.theta_s, m.theta_r, m.vg_alpha, m.vg_n), rho_g * m.S_s, m.K_s);
    porous_[k] = 1;
    anisotropic_ |= m.K_s[0] != m.K_s[1] || m.K_s[1] != m.K_s[2];
  }
  exchange_ = RichardsExchange{WendlandC2::make(cfg.h), mass, cfg.richards_pair_conductivity};
  v0_ = mass / cfg.rho0;
  safety_ = cfg.richards_dt_safety;
  up_ = gnorm > 0 ? Vec3{-cfg.g.x / gnorm, -cfg.g.y / gnorm, -cfg.g.z / gnorm} : Vec3{};
  h_ = cfg.h;
  int groups = 0;
  for (const BodySpec& b : cfg.bodies) groups = std::max(groups, b.water.held_group + 1);
  boundary_in_by_group_.assign(std::size_t(groups), 0.0);
  drainage_group_.clear();
  for (const BodySpec& b : cfg.bodies)
    if (b.water.free_drainage && b.water.held_group >= 0) {
      drainage_group_.resize(std::size_t(groups), 0);
      drainage_group_[std::size_t(b.water.held_group)] = 1;
    }
  sources_ = cfg.matrix_sources;
  const std::size_t ns = sources_.size(), nm = materials_.size();
  source_count_.assign(ns, 0.0);
  source_requested_.assign(ns, 0.0);
  source_applied_.assign(ns, 0.0);
  source_limited_.assign(ns, 0.0);
  source_floor_.assign(ns * nm, std::nan(""));
  for (std::size_t k = 0; k < ns; ++k)
    for (std::size_t m = 0; m < nm; ++m)
      if (materials_[m]) source_floor_[k * nm + m] = materials_[m]->storage(sources_[k].psi_min);
  active_ = false;
  for (std::size_t i = 0; i < p.n_local && !active_; ++i) active_ = is_porous(p, i);
}

void RichardsCoupling::count_sources(const Particles& p, const Communicator& comm) {
  if (sources_.empty()) return;
  const std::size_t ns = sources_.size(), nm = materials_.size();
  // (the counts, the counts by material, then the held porous particles in each box)
  std::vector<double> n(ns + ns * nm + ns, 0.0);
  for (std::size_t i = 0; i < p.n_local; ++i)
    if (const int k = source_of(p, i); k >= 0) {
      n[std::size_t(k)] += 1.0;
      if (p.material[i] < nm) n[ns + std::size_t(k) * nm + p.material[i]] += 1.0;
    } else if (p.head_fixed[i] && is_porous(p, i)) {
      for (std::size_t q = 0; q < ns; ++q)
        if (sources_[q].contains(p.x[i], p.y[i], p.z[i])) {
          n[ns + ns * nm + q] += 1.0;
          break;
        }
    }
  n = comm.sum(n);
  source_count_.assign(n.begin(), n.begin() + long(ns));
  source_material_count_.assign(n.begin() + long(ns), n.begin() + long(ns + ns * nm));
  source_held_count_.assign(n.begin() + long(ns + ns * nm), n.end());
}

void RichardsCoupling::set_conductivities(const CaseConfig& cfg) {
  for (std::size_t k = 0; k < cfg.materials.size() && k < materials_.size(); ++k)
    if (materials_[k]) materials_[k]->set_conductivity(cfg.materials[k].K_s);
}

void RichardsCoupling::set_held_heads(const CaseConfig& cfg, Particles& p) {
  if (!active_) return;
  std::vector<const BodyWater*> groups;  // (by held_group; only those with a psi schedule move)
  bool any_schedule = false;
  for (const BodySpec& b : cfg.bodies)
    if (b.water.held_group >= 0) {
      groups.push_back(&b.water);
      any_schedule |= !b.water.psi_schedule.empty();
    }
  if (!any_schedule) return;
  double given = 0;  // storage the held heads took on, Theta units
  std::vector<double> given_by_group(groups.size(), 0.0);
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const std::size_t g = p.head_fixed[i];
    if (g < 2 || g - 2 >= groups.size() || !is_porous(p, i)) continue;
    const BodyWater& w = *groups[g - 2];
    if (w.psi_schedule.empty()) continue;  // (held at its initial head, which may be a theta's)
    // (The expression of geometry/bodies.cpp's initial head: at t = 0 the same bits.)
    const Vec3 d = Vec3{p.x[i], p.y[i], p.z[i]} - w.psi_origin;
    const double psi = w.psi + dot(w.psi_gradient, d);
    if (psi == p.psi[i]) continue;
    const double storage = materials_[p.material[i]]->storage(psi);
    given += storage - p.theta[i];
    given_by_group[g - 2] += storage - p.theta[i];
    p.theta[i] = storage;
    p.psi[i] = psi;
  }
  boundary_in_ += v0_ * given;
  for (std::size_t k = 0; k < given_by_group.size() && k < boundary_in_by_group_.size(); ++k)
    boundary_in_by_group_[k] += v0_ * given_by_group[k];
}

void RichardsCoupling::set_drainage_heads(Particles& p, const CellGrid& grid) {
  if (!active_ || drainage_group_.empty()) return;
  const std::size_t nl = p.n_local, n_solid = grid.solid_end();
  auto drains = [&](std::size_t i) {
    const std::size_t g = p.head_fixed[i];
    return g >= 2 && g - 2 < drainage_group_.size() && drainage_group_[g - 2] && is_porous(p, i);
  };
  // (an image's head is its source's: images' own psi entries are not kept up to date on
  // one process; a remote ghost is its own source, its psi from the halo)
  auto source = [&](std::size_t j) { return j < nl ? j : std::size_t(p.ghost_source[j - nl]); };
  const WendlandC2 W = exchange_.W;
  const double h2 = h_ * h_;
  drainage_psi_.assign(n_solid, 0.0);
  for_each_particle(p, grid, 0, n_solid, h_, Partners::solid_only, drains,
                    [&](std::size_t i, const CandidateRanges& cr) {
                      // [0]: the free matrix's partners; [1]: every porous partner
                      double sum_w[2] = {0, 0}, sum_wpsi[2] = {0, 0};
                      for (int r = 0; r < cr.n; ++r)
                        for (std::uint32_t j = cr.begin[r]; j < cr.end[r]; ++j) {
                          if (j == i || !is_porous(p, j)) continue;
                          const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
                          const double r2 = dx * dx + dy * dy + dz * dz;
                          if (r2 >= h2) continue;
                          const double w = W.W(float(std::sqrt(r2))), psi = p.psi[source(j)];
                          for (int k = p.head_fixed[j] ? 1 : 0; k < 2; ++k) {
                            sum_w[k] += w;
                            sum_wpsi[k] += w * psi;
                          }
                        }
                      const int k = sum_w[0] > 0 ? 0 : 1;
                      drainage_psi_[i] = sum_w[k] > 0 ? sum_wpsi[k] / sum_w[k] : p.psi[i];
                    });
  double given = 0;  // storage the boundary took on, Theta units
  std::vector<double> given_by_group(drainage_group_.size(), 0.0);
  for (std::size_t i = 0; i < n_solid && i < nl; ++i) {
    if (!drains(i) || drainage_psi_[i] == p.psi[i]) continue;
    const double storage = materials_[p.material[i]]->storage(drainage_psi_[i]);
    given += storage - p.theta[i];
    given_by_group[p.head_fixed[i] - 2] += storage - p.theta[i];
    p.theta[i] = storage;
    p.psi[i] = drainage_psi_[i];
  }
  boundary_in_ += v0_ * given;
  for (std::size_t k = 0; k < given_by_group.size(); ++k) boundary_in_by_group_[k] += v0_ * given_by_group[k];
}

void RichardsCoupling::initialise(Particles& p) {
  for (std::size_t i = 0; i < p.n_local; ++i) {
    if (p.kind[i] == Kind::fluid) {
      p.theta[i] = 1.0;
      p.psi[i] = 0.0;
      continue;
    }
    if (!is_porous(p, i)) { p.theta[i] = 0; p.psi[i] = 0; continue; }
    const RichardsMaterial& mat = *materials_[p.material[i]];
    if (std::isnan(p.psi[i])) p.psi[i] = mat.vg.psi_of_theta(p.theta[i]);
    p.theta[i] = mat.storage(p.psi[i]);
  }
  const WaterBalance b = balance(p);
  initial_ = b.fluid + b.matrix;
  boundary_in_ = 0;
  std::fill(boundary_in_by_group_.begin(), boundary_in_by_group_.end(), 0.0);
  for (auto* v : {&source_requested_, &source_applied_, &source_limited_}) std::fill(v->begin(), v->end(), 0.0);
}

void RichardsCoupling::drop_removed(const std::vector<std::uint8_t>& dead) {
  for (auto* marks : {&fluid_near_, &porous_near_fluid_}) {
    std::size_t out = 0;
    for (std::size_t x = 0; x < marks->size(); ++x)
      if (!dead[x]) (*marks)[out++] = (*marks)[x];
    marks->resize(out);
  }
}

void RichardsCoupling::build_static_pairs(const Particles& p, const CellGrid& grid,
                                          const PairPositions& pos) {
  StaticPairs& sp = static_;
  sp = StaticPairs{};
  const std::size_t n_solid = grid.solid_end(), nl = p.n_local;
  sp.n_solid = n_solid;
  if (anisotropic_ || !allow_static_) return;  // (anisotropic: the pair conductivity depends on the direction)
  const double h = h_, h2 = h_ * h_;
  auto source = [&](std::uint32_t j) { return j < nl ? j : p.ghost_source[j - nl]; };
  const bool images = p.n_ghost() > 0;
  // Visits the porous partners within h of porous solid i, in the candidates' order.
  auto visit = [&](std::size_t i, CandidateRanges& cr, auto&& f) {
    find_candidate_ranges(p, grid, i, cr, h * (1.0 + 1e-6), Partners::solid_only);
    for (int r = 0; r < cr.n; ++r)
      for (std::uint32_t j = cr.begin[r]; j < cr.end[r]; ++j) {
        if (!is_porous(p, j)) continue;
        const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < h2 && r2 > 0) f(j, r2);
      }
  };
  auto elevation = [&](std::size_t i) { return up_.x * p.x[i] + up_.y * p.y[i] + up_.z * p.z[i]; };
  std::vector<std::uint64_t> count(n_solid + 1, 0);
  // (whether an image lies at another elevation than its source, a periodic axis along
  // gravity: only then is the per-entry shift kept, 8 bytes an entry, some 1.3 kB a porous
  // particle at h = 3.42 dx, which a horizontal periodic axis does not need)
  bool shifted = false;
#pragma omp parallel reduction(|| : shifted)
  {
    CandidateRanges cr;
#pragma omp for schedule(dynamic, 256)
    for (long li = 0; li < long(n_solid); ++li) {
      const std::size_t i = std::size_t(li);
      if (!is_porous(p, i)) continue;
      std::uint64_t c = 0;
      visit(i, cr, [&](std::uint32_t j, double) {
        ++c;
        if (j >= nl) shifted = shifted || elevation(j) != elevation(source(j));
      });
      count[i + 1] = c;
    }
  }
  for (std::size_t i = 0; i < n_solid; ++i) count[i + 1] += count[i];
  if (count[n_solid] > kMaxStaticPairs) return;  // too large: searched per step
  sp.offset.assign(count.begin(), count.end());
  sp.partner.resize(count[n_solid]);
  sp.w.resize(count[n_solid]);
  // (an image's elevation offset: only with images at other elevations, whose entries alone write it)
  if (shifted) sp.shift.assign(count[n_solid], 0.0);
  std::vector<std::vector<std::uint32_t>> ghost_entries_by_thread(static_cast<std::size_t>(omp_get_max_threads()));
  ParallelErrors errors;  // (the threads' ghost entries may meet bad_alloc)
#pragma omp parallel
  {
    CandidateRanges cr;
#pragma omp for schedule(dynamic, 256)
    for (long li = 0; li < long(n_solid); ++li) {
      const std::size_t i = std::size_t(li);
      if (!is_porous(p, i)) continue;
      std::size_t e = sp.offset[i];
      visit(i, cr, [&](std::uint32_t j, double r2) {
        const std::uint32_t s = source(j);
        sp.partner[e] = s;
        // (a ghost source: a remote ghost, or an image of one, on several ranks)
        if (s >= nl)
          errors.run([&] { ghost_entries_by_thread[std::size_t(omp_get_thread_num())].push_back(std::uint32_t(e)); });
        // The distance as the search's pair term takes it (RichardsExchange::Pair): from the
        // float pair positions, or from double positions when there are periodic images.
        float r;
        if (!images) {
          const float dx = pos.x[i] - pos.x[j], dy = pos.y[i] - pos.y[j], dz = pos.z[i] - pos.z[j];
          r = std::sqrt(dx * dx + dy * dy + dz * dz);
        } else {
          r = float(std::sqrt(r2));
        }
        sp.w[e] = exchange_.W.dWdr_over_r(r);
        if (j >= nl && shifted) sp.shift[e] = elevation(j) - elevation(s);
        ++e;
      });
    }
  }
  errors.rethrow();
  for (const auto& t : ghost_entries_by_thread) sp.ghost_entries.insert(sp.ghost_entries.end(), t.begin(), t.end());
  std::sort(sp.ghost_entries.begin(), sp.ghost_entries.end());
  sp.ghost_solid_begin = grid.ghost_solid_start.empty() ? 0 : grid.ghost_solid_start[0];
  sp.used = true;
}

// Per-particle fields of the pair term for locals, then ghosts from their sources.
void RichardsCoupling::refresh_fields(const Particles& p) {
  const std::size_t n = p.size(), nl = p.n_local;
  head_.resize(n);
  for (auto* v : {&inv_rho_, &kx_, &ky_, &kz_, &sx_, &sy_, &sz_, &fluid_, &part_, &porous_flag_})
    v->resize(n);
  auto elevation = [&](std::size_t i) { return up_.x * p.x[i] + up_.y * p.y[i] + up_.z * p.z[i]; };
  auto local_fields = [&](std::size_t i) {
    const bool fl = p.kind[i] == Kind::fluid, por = !fl && is_porous(p, i);
    head_[i] = (por ? p.psi[i] : 0.0) + elevation(i);
    inv_rho_[i] = p.rho[i] > 0 ? float(1.0 / p.rho[i]) : 0.0f;
    fluid_[i] = fl ? 1.0f : 0.0f;
    porous_flag_[i] = por ? 1.0f : 0.0f;
    part_[i] = fl || por ? 1.0f : 0.0f;
    if (por) {
      const RichardsMaterial& m = *materials_[p.material[i]];
      const double kr = m.vg.kr(p.psi[i]);
      sx_[i] = float(m.Kpair[0]); sy_[i] = float(m.Kpair[1]); sz_[i] = float(m.Kpair[2]);
      kx_[i] = float(m.Kpair[0] * kr); ky_[i] = float(m.Kpair[1] * kr); kz_[i] = float(m.Kpair[2] * kr);
    } else {
      sx_[i] = sy_[i] = sz_[i] = kx_[i] = ky_[i] = kz_[i] = 0.0f;
    }
  };
#pragma omp parallel for schedule(static)
  for (long li = 0; li < long(nl); ++li) local_fields(std::size_t(li));
  // Remote ghosts (several ranks; a remote ghost names itself as its source) from their own
  // fields, which the halo brought; then the images from their sources.
  for (std::size_t k = 0; k < p.ghost_source.size(); ++k)
    if (p.ghost_source[k] == nl + k) local_fields(nl + k);
  for (std::size_t k = 0; k < p.ghost_source.size(); ++k) {
    const std::size_t g = nl + k, s = p.ghost_source[k];
    if (s == g) continue;
    head_[g] = head_[s] + (elevation(g) - elevation(s));  // an image shifted along gravity
  }
  for (auto* v : {&inv_rho_, &kx_, &ky_, &kz_, &sx_, &sy_, &sz_, &fluid_, &part_, &porous_flag_})
    Halo::copy_images(p, *v);
}

void RichardsCoupling::compute_rates(const Particles& p, const CellGrid& grid,
                                     const PairPositions& pos, const Tables* tables) {
  if (!active_) return;
  refresh_fields(p);
  if (static_.n_solid != grid.solid_end()) build_static_pairs(p, grid, pos);
  if (static_.used && !static_.ghost_entries.empty()) {
    // Ghost partners sit in the ghosts' solid segment, in the same order at every rebuild
    // (solids never move), which starts after the ghost fluid: follow its start.
    const std::size_t begin = grid.ghost_solid_start.empty() ? 0 : grid.ghost_solid_start[0];
    const std::int64_t delta = std::int64_t(begin) - std::int64_t(static_.ghost_solid_begin);
    if (delta != 0) {
      for (const std::uint32_t e : static_.ghost_entries)
        static_.partner[e] = std::uint32_t(std::int64_t(static_.partner[e]) + delta);
      static_.ghost_solid_begin = begin;
    }
  }
  const std::size_t nl = p.n_local, n_solid = grid.solid_end();
  rate_.assign(nl, 0.0);
  pair_sum_.assign(nl, 0.0);
  if (fluid_near_.size() != nl) fluid_near_.assign(nl, 0);
  if (porous_near_fluid_.size() != nl) porous_near_fluid_.assign(nl, 0);
  const RichardsFields f{head_.data(), inv_rho_.data(),        kx_.data(),   ky_.data(),
                         kz_.data(),   sx_.data(),     sy_.data(),   sz_.data(),
                         fluid_.data(), part_.data(),  porous_flag_.data(),
                         p.x.data(),   p.y.data(),     p.z.data()};
  const double h = h_;
  const bool aniso = anisotropic_, images = p.n_ghost() > 0;
  // Searched pairs: `partners` of the selected particles in [begin, end), added to the sums.
  // One particle's exchange over the candidate ranges cr, added to its sums.
  const bool any_mean = exchange_.mean != PairConductivity::arithmetic;
  auto add = [&](std::size_t i, RangeView cr) {
    double s[2];
    auto sum = [&](auto aniso_tag, auto images_tag, auto any_mean_tag) {
      sum_pairs(pos, i, cr, h, exchange_.pair<aniso_tag(), images_tag(), any_mean_tag()>(i, f), s);
    };
    using T = std::true_type;
    using F = std::false_type;
    if (any_mean) {
      if (images) aniso ? sum(T{}, T{}, T{}) : sum(F{}, T{}, T{});
      else aniso ? sum(T{}, F{}, T{}) : sum(F{}, F{}, T{});
    } else {
      if (images) aniso ? sum(T{}, T{}, F{}) : sum(F{}, T{}, F{});
      else aniso ? sum(T{}, F{}, F{}) : sum(F{}, F{}, F{});
    }
    rate_[i] += s[0];
    pair_sum_[i] += s[1];
  };
  // Searched pairs: `partners` of the selected particles in [begin, end).
  auto searched = [&](std::size_t begin, std::size_t end, Partners partners, auto&& select) {
    for_each_particle(p, grid, begin, end, grid.cut, partners, select,
                      [&](std::size_t i, const CandidateRanges& cr) { add(i, cr); });
  };
  if (static_.used) {
    // Porous–porous pairs from the static list: the same term as RichardsExchange's
    // (isotropic, both sides porous: K = the pair mean of K_i and K_j).
    const float m = float(exchange_.mass);
    const PairConductivity mean = exchange_.mean;
    const StaticPairs& sp = static_;
    const double* shift = sp.shift.empty() ? nullptr : sp.shift.data();
    auto static_pairs = [&](auto any_mean_tag) {
#pragma omp parallel for schedule(dynamic, 512)
      for (long li = 0; li < long(n_solid); ++li) {
        const std::size_t i = std::size_t(li);
        if (porous_flag_[i] == 0) continue;
        const float ri = inv_rho_[i], ki = kx_[i];
        const double Hi = head_[i];
        double s0 = 0, s1 = 0;
        for (std::uint32_t e = sp.offset[i]; e < sp.offset[i + 1]; ++e) {
          const std::uint32_t j = sp.partner[e];
          const double Hj = shift ? head_[j] + shift[e] : head_[j];
          float K;
          if constexpr (any_mean_tag()) K = pair_conductivity(mean, ki, kx_[j], Hi, Hj);
          else K = 0.5f * (ki + kx_[j]);
          const float g = m * (ri + inv_rho_[j]) * K * sp.w[e];  // <= 0, symmetric in (i, j)
          s0 += double(g * float(Hi - Hj));
          s1 -= double(g);
        }
        rate_[i] = s0;
        pair_sum_[i] = s1;
      }
    };
    if (any_mean) static_pairs(std::true_type{});
    else static_pairs(std::false_type{});
    // Fluid–porous pairs, from both sides: from the range tables of the last rebuild where
    // the caller has them (the active solids' fluid partners hold every porous particle's
    // fluid partners, since a porous particle within h of fluid is active; the fluid's solid
    // ranges hold its porous partners), else through the search.
    if (tables && tables->active_solids->covers(0, n_solid) &&
        tables->fluid->covers(grid.fluid_begin(), grid.fluid_end())) {
      for_each_listed(*tables->active_solids, 0, n_solid, [&](std::size_t i, RangeView cr) {
        if (porous_flag_[i] > 0 && porous_near_fluid_[i]) add(i, cr);
      });
      for_each_listed(*tables->fluid, grid.fluid_begin(), grid.fluid_end(),
                      [&](std::size_t i, RangeView all) {
                        if (!(fluid_[i] > 0 && fluid_near_[i])) return;
                        CandidateRanges solid;  // the solid ranges (a range holds one kind)
                        for (int r = 0; r < all.n; ++r)
                          if (p.kind[all.begin[r]] == Kind::solid) {
                            solid.begin[solid.n] = all.begin[r];
                            solid.end[solid.n++] = all.end[r];
                          }
                        add(i, solid);
                      });
    } else {
      searched(0, n_solid, Partners::fluid_only,
               [&](std::size_t i) { return porous_flag_[i] > 0 && porous_near_fluid_[i]; });
      searched(grid.fluid_begin(), grid.fluid_end(), Partners::solid_only,
               [&](std::size_t i) { return fluid_[i] > 0 && fluid_near_[i]; });
    }
  } else {
    searched(0, nl, Partners::all,
             [&](std::size_t i) { return porous_flag_[i] > 0 || (fluid_[i] > 0 && fluid_near_[i]); });
  }
  double lim = 1e300;  // (a minimum: the same whatever the threads' split)
#pragma omp parallel for schedule(static) reduction(min : lim)
  for (long li = 0; li < long(nl); ++li) {
    const std::size_t i = std::size_t(li);
    if (porous_flag_[i] > 0 && !p.head_fixed[i] && pair_sum_[i] > 0)
      lim = std::min(lim, materials_[p.material[i]]->capacity(p.psi[i]) / pair_sum_[i]);
  }
  dt_bound_ = lim < 1e300 ? safety_ * lim : 1e300;
}

void RichardsCoupling::apply(Particles& p, double dt, double t0) {
  if (!active_) return;
  const std::size_t n = p.n_local;
  // [[matrix_source]]: each source's water over [t0, t0 + dt], per particle in Theta units.
  const std::size_t ns = sources_.size(), nm = materials_.size();
  std::vector<double> share(ns, 0.0);
  for (std::size_t k = 0; k < ns; ++k) {
    const double v = sources_[k].volume(t0, t0 + dt);
    source_requested_[k] += v;
    if (source_count_[k] > 0) share[k] = v / (source_count_[k] * v0_);
  }
  if (ns > 0) source_given_.assign(n, 0.0);
  // Held heads: the water they took in (rate > 0) leaves the system, what they gave enters.
  double held = 0;
  held_rate_.assign(boundary_in_by_group_.size(), 0.0);
  for (std::size_t i = 0; i < n; ++i)
    if (p.head_fixed[i] && porous_flag_[i] > 0) {
      held += rate_[i];
      const std::size_t g = p.head_fixed[i];
      if (g >= 2 && g - 2 < held_rate_.size()) held_rate_[g - 2] += rate_[i];
    }
  boundary_in_ -= v0_ * dt * held;
  for (std::size_t k = 0; k < held_rate_.size(); ++k) boundary_in_by_group_[k] -= v0_ * dt * held_rate_[k];
  // (Dynamic chunks: the porous particles, whose head update costs a Newton solve, sit
  // together at the front of the arrays, before the fluid.)
  double max_fluid = max_fluid_theta_;
#pragma omp parallel for schedule(dynamic, 512) reduction(max : max_fluid)
  for (long li = 0; li < long(n); ++li) {
    const std::size_t i = std::size_t(li);
    const int k = ns > 0 ? source_of(p, i) : -1;
    if (p.head_fixed[i] || (rate_[i] == 0.0 && k < 0)) continue;
    if (porous_flag_[i] > 0) {
      p.theta[i] += dt * rate_[i];
      if (k >= 0) {
        // (an extraction takes no particle below its floor, nor gives one already below it water)
        double s = share[std::size_t(k)];
        if (s < 0) s = std::max(s, std::min(0.0, source_floor_[std::size_t(k) * nm + p.material[i]] - p.theta[i]));
        p.theta[i] += s;
        source_given_[i] = s;
      }
      p.psi[i] = materials_[p.material[i]]->psi_of_storage(p.theta[i], p.psi[i]);
    } else if (fluid_[i] > 0) {
      p.theta[i] += dt * rate_[i];
      max_fluid = std::max(max_fluid, p.theta[i]);
    }
  }
  max_fluid_theta_ = max_fluid;
  if (ns == 0) return;
  // (serial, in index order: the same sums whatever the thread count)
  std::vector<double> given(ns, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = source_of(p, i);
    if (k < 0) continue;
    given[std::size_t(k)] += source_given_[i];
    if (source_given_[i] != share[std::size_t(k)]) source_limited_[std::size_t(k)] += 1.0;
  }
  for (std::size_t k = 0; k < ns; ++k) source_applied_[k] += v0_ * given[k];
}

std::size_t RichardsCoupling::memory_bytes() const {
  std::size_t b = static_.offset.capacity() * 4 + static_.partner.capacity() * 4 + static_.w.capacity() * 4 +
                  static_.shift.capacity() * 8 + static_.ghost_entries.capacity() * 4 +
                  (head_.capacity() + rate_.capacity() + pair_sum_.capacity() + source_given_.capacity()) * 8 +
                  fluid_near_.capacity() + porous_near_fluid_.capacity();
  for (const auto* v : {&inv_rho_, &kx_, &ky_, &kz_, &sx_, &sy_, &sz_, &fluid_, &part_, &porous_flag_})
    b += v->capacity() * 4;
  return b;
}

WaterBalance RichardsCoupling::balance(const Particles& p) const {
  WaterBalance b;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    if (p.kind[i] == Kind::fluid) {
      b.fluid += p.theta[i];
    } else if (is_porous(p, i)) {
      b.matrix += p.theta[i];
      b.water += materials_[p.material[i]]->vg.theta(p.psi[i]);
    }
  }
  b.fluid *= v0_;
  b.matrix *= v0_;
  b.water = v0_ * b.water + b.fluid + v0_ * remainder_;
  b.boundary_in = boundary_in_;
  b.boundary_in_by_body = boundary_in_by_group_;
  for (const double v : source_applied_) b.source_in += v;
  b.source_in_by_source = source_applied_;
  b.source_requested_by_source = source_requested_;
  b.removed = removed_;
  b.remainder = v0_ * remainder_;
  b.initial = initial_;
  return b;
}

std::vector<std::uint32_t> RichardsCoupling::redistribute(Particles& p, const Communicator& comm) {
  std::vector<std::uint32_t> low;
  if (!active_) return low;
  for (std::size_t i = 0; i < p.n_local; ++i)
    if (p.kind[i] == Kind::fluid && p.theta[i] < kRefillThreshold) low.push_back(std::uint32_t(i));
  if (comm.parallel()) return redistribute_all_ranks(p, low, comm);
  if (low.empty()) return low;
  std::sort(low.begin(), low.end(), [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });
  double pool = remainder_;
  for (std::uint32_t i : low) pool += p.theta[i];
  std::vector<std::uint32_t> removed;
  for (std::uint32_t i : low) {
    if (pool >= 1.0) {
      p.theta[i] = 1.0;
      pool -= 1.0;
    } else {
      removed.push_back(i);
    }
  }
  remainder_ = pool;
  std::sort(removed.begin(), removed.end());
  return removed;
}

void RichardsCoupling::note_removed(const Particles& p, const std::vector<std::uint32_t>& indices) {
  double w = 0;
  for (std::uint32_t i : indices)
    if (p.kind[i] == Kind::fluid) w += p.theta[i];
  removed_ += v0_ * w;
}

std::string RichardsCoupling::health(const Particles& p) const {
  if (!active_) return {};
  for (std::size_t i = 0; i < p.n_local; ++i)
    if (!std::isfinite(p.theta[i]) || !std::isfinite(p.psi[i]))
      return fmt::format("non-finite water content or head at particle id {} (theta {:.6g}, psi "
                         "{:.6g} m): reduce physics.richards_dt_safety or check the material",
                         p.id[i], p.theta[i], p.psi[i]);
  return {};
}

// The pool of all ranks: (id, Theta_f) of every rank's low particles to every rank, the
// refills decided in id order on each alike (the same sums in the same order as one
// process makes), each rank setting its own.
std::vector<std::uint32_t> RichardsCoupling::redistribute_all_ranks(Particles& p, const std::vector<std::uint32_t>& low,
                                                                    const Communicator& comm) {
  struct Low { std::uint64_t id; double theta; };
  std::string mine;
  for (const std::uint32_t i : low) {
    const Low l{p.id[i], p.theta[i]};
    mine.append(reinterpret_cast<const char*>(&l), sizeof l);
  }
  std::string all;
  for (const auto& part : comm.gather(mine)) all += part;
  all = comm.broadcast(all);
  if (all.empty()) return {};
  std::vector<Low> pool_of(all.size() / sizeof(Low));
  std::memcpy(pool_of.data(), all.data(), pool_of.size() * sizeof(Low));
  std::sort(pool_of.begin(), pool_of.end(), [](const Low& a, const Low& b) { return a.id < b.id; });
  double pool = remainder_;
  for (const Low& l : pool_of) pool += l.theta;
  std::vector<std::uint64_t> refilled;  // ids, increasing
  for (const Low& l : pool_of) {
    if (pool >= 1.0) {
      refilled.push_back(l.id);
      pool -= 1.0;
    }
  }
  remainder_ = pool;
  std::vector<std::uint32_t> removed;
  for (const std::uint32_t i : low) {
    if (std::binary_search(refilled.begin(), refilled.end(), p.id[i]))
      p.theta[i] = 1.0;
    else
      removed.push_back(i);
  }
  std::sort(removed.begin(), removed.end());
  return removed;
}

std::string RichardsCoupling::state(const Communicator& comm) const {
  std::string s;
  // 2: + the pending sub-cycling time and the last bound; 3: + each rank's own accumulators
  // (a restart on as many ranks takes its own back, so the balance's sums over the ranks
  // round as in the run that wrote them: bit-identical columns); 4: + the largest Theta_f
  // so far (the end-of-run exfiltration warning covers the whole run, restarts or not);
  // 5: + each held body's boundary_in (the number of groups, their sums over the ranks,
  // then each rank's, in the order of version 3's); 6: + the [[matrix_source]] terms' water
  // (their number, what they requested, the sums over the ranks of what they gave and of the
  // updates their floor limited, then each rank's given and limited)
  const std::uint32_t version = 6;
  s.append(reinterpret_cast<const char*>(&version), sizeof version);
  const std::vector<double> mine = {initial_, boundary_in_, removed_};
  const std::vector<double> acc = comm.sum(mine);
  for (const double v : acc) s.append(reinterpret_cast<const char*>(&v), sizeof v);
  s.append(reinterpret_cast<const char*>(&remainder_), sizeof remainder_);
  s.append(reinterpret_cast<const char*>(&pending_dt_), sizeof pending_dt_);
  s.append(reinterpret_cast<const char*>(&dt_bound_), sizeof dt_bound_);
  const std::vector<std::string> each =
      comm.gather(std::string(reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(double)));
  const std::uint32_t n = std::uint32_t(each.size());  // (0 on ranks other than the root: not written)
  s.append(reinterpret_cast<const char*>(&n), sizeof n);
  for (const std::string& e : each) s += e;
  const double max_fluid = comm.max(max_fluid_theta_);
  s.append(reinterpret_cast<const char*>(&max_fluid), sizeof max_fluid);
  const std::uint32_t groups = std::uint32_t(boundary_in_by_group_.size());
  s.append(reinterpret_cast<const char*>(&groups), sizeof groups);
  for (const double v : comm.sum(boundary_in_by_group_)) s.append(reinterpret_cast<const char*>(&v), sizeof v);
  for (const std::string& e : comm.gather(std::string(reinterpret_cast<const char*>(boundary_in_by_group_.data()),
                                                      boundary_in_by_group_.size() * sizeof(double))))
    s += e;
  auto put_all = [&](const std::vector<double>& v) {
    s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  };
  const std::uint32_t sources = std::uint32_t(sources_.size());
  s.append(reinterpret_cast<const char*>(&sources), sizeof sources);
  put_all(source_requested_);
  put_all(comm.sum(source_applied_));
  put_all(comm.sum(source_limited_));
  std::vector<double> own = source_applied_;
  own.insert(own.end(), source_limited_.begin(), source_limited_.end());
  for (const std::string& e : comm.gather(std::string(reinterpret_cast<const char*>(own.data()), own.size() * sizeof(double))))
    s += e;
  return s;
}

void RichardsCoupling::restore_state(const std::string& bytes, const Communicator& comm) {
  if (bytes.empty()) return;  // a checkpoint from before the Richards part
  std::uint32_t version = 0;
  if (bytes.size() < sizeof version) throw std::runtime_error("checkpoint Richards state: unexpected size");
  std::memcpy(&version, bytes.data(), sizeof version);
  if (version < 1 || version > 6) throw std::runtime_error("checkpoint Richards state: unknown layout");
  const std::size_t n_doubles = version == 1 ? 4 : 6;
  const std::size_t fixed = sizeof version + n_doubles * sizeof(double);
  std::uint32_t n_ranks = 0;
  if (version >= 3) {
    if (bytes.size() < fixed + sizeof n_ranks) throw std::runtime_error("checkpoint Richards state: unexpected size");
    std::memcpy(&n_ranks, bytes.data() + fixed, sizeof n_ranks);
  }
  const std::size_t per_rank_at = fixed + (version >= 3 ? sizeof n_ranks : 0);
  const std::size_t max_fluid_at = per_rank_at + std::size_t(n_ranks) * 3 * sizeof(double);
  const std::size_t groups_at = max_fluid_at + (version >= 4 ? sizeof(double) : 0);
  std::uint32_t groups = 0;
  if (version >= 5) {
    if (bytes.size() < groups_at + sizeof groups) throw std::runtime_error("checkpoint Richards state: unexpected size");
    std::memcpy(&groups, bytes.data() + groups_at, sizeof groups);
  }
  const std::size_t group_sums_at = groups_at + (version >= 5 ? sizeof groups : 0);
  const std::size_t group_ranks_at = group_sums_at + std::size_t(groups) * sizeof(double);
  const std::size_t sources_at = group_ranks_at + (version >= 5 ? std::size_t(n_ranks) * groups * sizeof(double) : 0);
  std::uint32_t sources = 0;
  if (version >= 6) {
    if (bytes.size() < sources_at + sizeof sources) throw std::runtime_error("checkpoint Richards state: unexpected size");
    std::memcpy(&sources, bytes.data() + sources_at, sizeof sources);
  }
  const std::size_t source_sums_at = sources_at + (version >= 6 ? sizeof sources : 0);
  const std::size_t source_ranks_at = source_sums_at + 3 * std::size_t(sources) * sizeof(double);
  if (bytes.size() != source_ranks_at + 2 * std::size_t(n_ranks) * sources * sizeof(double))
    throw std::runtime_error("checkpoint Richards state: unexpected size");
  // The [[matrix_source]] terms' water: a checkpoint before version 6 (which had none; a
  // restart compares the cases' sources first) starts them at 0.
  for (auto* v : {&source_requested_, &source_applied_, &source_limited_}) std::fill(v->begin(), v->end(), 0.0);
  if (sources == sources_.size() && sources > 0) {
    const std::size_t nb = std::size_t(sources) * sizeof(double);
    std::memcpy(source_requested_.data(), bytes.data() + source_sums_at, nb);  // (the same on every rank)
    if (n_ranks == std::uint32_t(comm.size())) {
      const char* mine = bytes.data() + source_ranks_at + std::size_t(comm.rank()) * 2 * nb;
      std::memcpy(source_applied_.data(), mine, nb);
      std::memcpy(source_limited_.data(), mine + nb, nb);
    } else if (comm.root()) {
      std::memcpy(source_applied_.data(), bytes.data() + source_sums_at + nb, nb);
      std::memcpy(source_limited_.data(), bytes.data() + source_sums_at + 2 * nb, nb);
    }
  }
  // Each held body's share: a checkpoint before version 5, or one of another case's groups
  // (a restart compares the cases first), starts the shares at 0 (series.csv's per-body
  // columns then count from the restart on; the total is the checkpoint's).
  std::fill(boundary_in_by_group_.begin(), boundary_in_by_group_.end(), 0.0);
  if (groups == boundary_in_by_group_.size() && groups > 0) {
    if (n_ranks == std::uint32_t(comm.size()))
      std::memcpy(boundary_in_by_group_.data(),
                  bytes.data() + group_ranks_at + std::size_t(comm.rank()) * groups * sizeof(double),
                  groups * sizeof(double));
    else if (comm.root())
      std::memcpy(boundary_in_by_group_.data(), bytes.data() + group_sums_at, groups * sizeof(double));
  }
  // (a checkpoint before version 4: the largest Theta_f from the restart on)
  max_fluid_theta_ = 0;
  if (version >= 4) std::memcpy(&max_fluid_theta_, bytes.data() + max_fluid_at, sizeof(double));
  std::memcpy(&initial_, bytes.data() + 4, sizeof(double));
  std::memcpy(&boundary_in_, bytes.data() + 12, sizeof(double));
  std::memcpy(&removed_, bytes.data() + 20, sizeof(double));
  std::memcpy(&remainder_, bytes.data() + 28, sizeof(double));
  if (n_ranks == std::uint32_t(comm.size())) {
    // (as many ranks as wrote it: each its own, so the sums round as they did)
    const char* mine = bytes.data() + per_rank_at + std::size_t(comm.rank()) * 3 * sizeof(double);
    std::memcpy(&initial_, mine, sizeof(double));
    std::memcpy(&boundary_in_, mine + 8, sizeof(double));
    std::memcpy(&removed_, mine + 16, sizeof(double));
  } else if (!comm.root()) {
    initial_ = boundary_in_ = removed_ = 0;  // (the totals live on the root)
  }
  pending_dt_ = 0;
  if (version >= 2) {
    // Between sub-cycled updates the time step reads the bound of the last update.
    std::memcpy(&pending_dt_, bytes.data() + 36, sizeof(double));
    std::memcpy(&dt_bound_, bytes.data() + 44, sizeof(double));
  }
}

}  // namespace pfsph

#include "sim/simulation.hpp"

#include <algorithm>
#include <atomic>
#include <limits>
#include <chrono>
#include <cstring>
#include <cmath>
#include <fmt/format.h>
#include <omp.h>
#include <stdexcept>

#include "core/neighbours.hpp"
#include "core/pair_loop.hpp"
#include "core/warning_log.hpp"
#include "io/case_file.hpp"
#include "geometry/bodies.hpp"
#include "sim/start_gate.hpp"

namespace pfsph {

namespace {
Domain domain_of(const CaseConfig& cfg) {
  Domain d;
  for (int a = 0; a < 3; ++a) { d.lo[a] = cfg.lo[a]; d.hi[a] = cfg.hi[a]; d.periodic[a] = cfg.periodic[a]; }
  return d;
}

std::uint64_t first_free_id(const Particles& p) {
  std::uint64_t next = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) next = std::max(next, p.id[i] + 1);
  return next;
}
}  // namespace

Simulation::Simulation(const CaseConfig& cfg, Communicator comm)
    : cfg_(cfg), comm_(comm), flows_(cfg) {
  if (comm_.parallel())
    build_share();
  else
    build_bodies(cfg_, p_);
  next_id_ = comm_.max(first_free_id(p_));
  if (!comm_.parallel()) slabs_ = SlabDecomposition::balanced(Particles{}, domain_of(cfg_), 1, 0, 0.0);
  count_totals();
  setup_physics();
  richards_.initialise(p_);
  rebuild_neighbours();
  for (std::size_t i = 0; i < p_.n_local; ++i) {
    p_.vbx[i] = float(p_.vx[i]); p_.vby[i] = float(p_.vy[i]); p_.vbz[i] = float(p_.vz[i]);
  }
  halo_.update(p_, p_.vbx, p_.vby, p_.vbz);
  compute_density(/*all_solids=*/true);
  if (cfg_.navier_stokes) compute_accelerations();
  compute_richards_rates();  // for the first dt
  dt_ = next_dt();
  // (several ranks: inlet buffers find their sites among every rank's solids)
  if (comm_.parallel() && !cfg_.inflows.empty()) flows_.find_missing_buffer_sites(gather_near_sources());
  // (a pour box inside a solid body: refused now, not at its first insertion)
  if (!cfg_.inflows.empty()) flows_.refuse_blocked_boxes(comm_.parallel() ? gather_near_sources() : p_);
}

Simulation::Simulation(const CaseConfig& cfg, Particles restored, double time, double dt,
                       std::uint64_t step, const std::string& engine_state, Communicator comm)
    : cfg_(cfg), comm_(comm), p_(std::move(restored)), time_(time), dt_(dt), step_(step), flows_(cfg) {
  next_id_ = first_free_id(p_);  // (the engine state, when given, restores it exactly)
  apply_time_dependent(time_);   // scheduled values at the restart time (sim/time_dependent.cpp)
  decompose(engine_state);
  continue_restart(engine_state);
}

Simulation::Simulation(const CaseConfig& cfg, const CheckpointFile& f, Communicator comm)
    : cfg_(cfg), comm_(comm), time_(f.meta().time), dt_(f.meta().dt), step_(f.meta().step), flows_(cfg) {
  read_share(f);
  next_id_ = comm_.max(first_free_id(p_));  // (the engine state, when given, restores it exactly)
  apply_time_dependent(time_);
  continue_restart(f.meta().engine_state);
}

// The rest of a restart, once this rank holds its particles and slabs.
void Simulation::continue_restart(const std::string& engine_state) {
  setup_physics();
  if (engine_state.empty())
    rebuild_neighbours();
  else
    restore_engine_state(engine_state);
  if (!rebuild_pending_) mark_solids_near_fluid(/*activate=*/false);  // (the same exchange as the last rebuild's)
  if (static_solid_sum_.size() != grid_.solid_end()) compute_static_solid_density();
  // rho and a(t) come from the checkpoint; the per-particle constants follow from them.
  for (std::size_t i = 0; i < p_.n_local; ++i) {
    if (p_.kind[i] == Kind::solid) p_.proximity_ratio[i] = 1.0f;
    p_.p[i] = eos_.pressure(p_.rho[i]);
    p_over_rho2_[i] = float(p_.p[i] / (p_.rho[i] * p_.rho[i]));
  }
  halo_.update(p_, p_.rho, p_.p, p_over_rho2_);
  if (comm_.parallel() && !cfg_.inflows.empty()) flows_.find_missing_buffer_sites(gather_near_sources());
  // A restart that changes time.dt, fluid.c, fluid.mu or time.dt_safety: the first step is
  // the new one, or within the new acoustic and viscous limits (the checkpoint's step was
  // chosen under the old ones; a step of 13x the new viscous limit threw particles at twice
  // c). Unchanged, the checkpoint's step is what these give, or lies within them: it stays,
  // bit for bit.
  if (cfg_.dt_fixed) {
    dt_ = *cfg_.dt_fixed;
  } else if (cfg_.navier_stokes) {
    dt_ = std::min(dt_, limits_.dt(0.0, fluid_extremes().rho_min));
  }
}

namespace {
// Minimal binary (de)serialisation of plain vectors for the engine state.
struct Bytes {
  std::string buf;
  std::size_t pos = 0;
  template <class T> void put(const T& v) { buf.append(reinterpret_cast<const char*>(&v), sizeof v); }
  template <class T> void put_vec(const std::vector<T>& v) {
    put(std::uint64_t(v.size()));
    buf.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void put_str(const std::string& s) {
    put(std::uint64_t(s.size()));
    buf += s;
  }
  std::string get_str() {
    const auto n = get<std::uint64_t>();
    if (pos + n > buf.size()) throw std::runtime_error("checkpoint engine state ends early");
    std::string s = buf.substr(pos, n);
    pos += n;
    return s;
  }
  template <class T> T get() {
    if (pos + sizeof(T) > buf.size()) throw std::runtime_error("checkpoint engine state ends early");
    T v;
    std::memcpy(&v, buf.data() + pos, sizeof v);
    pos += sizeof v;
    return v;
  }
  template <class T> std::vector<T> get_vec() {
    const auto n = get<std::uint64_t>();
    if (n > (buf.size() - pos) / sizeof(T)) throw std::runtime_error("checkpoint engine state ends early");
    std::vector<T> v(n);
    std::memcpy(v.data(), buf.data() + pos, n * sizeof(T));
    pos += n * sizeof(T);
    return v;
  }
  // Cell starts (nondecreasing, one per cell + 1): most cells of a sparse grid are empty, so
  // the per-cell counts go as tokens with each run of zeros as (0, its length); the raw
  // array when that is not shorter. (A rough fracture's grid of 1e8 cells made checkpoints
  // of 1.6 GB of starts.)
  void put_starts(const std::vector<std::uint32_t>& s) {
    std::vector<std::uint32_t> tokens;
    bool rle = !s.empty(), in_run = false;
    for (std::size_t k = 1; k < s.size() && rle; ++k) {
      if (s[k] < s[k - 1]) {
        rle = false;
        break;
      }
      const std::uint32_t d = s[k] - s[k - 1];
      if (d != 0) {
        tokens.push_back(d);
        in_run = false;
      } else if (in_run && tokens.back() < std::numeric_limits<std::uint32_t>::max()) {
        ++tokens.back();
      } else {
        tokens.push_back(0);
        tokens.push_back(1);
        in_run = true;
      }
      if (tokens.size() >= s.size()) rle = false;
    }
    put(std::uint8_t(rle));
    if (!rle) return put_vec(s);
    put(std::uint64_t(s.size()));
    put(s[0]);
    put_vec(tokens);
  }
  std::vector<std::uint32_t> get_starts() {
    if (get<std::uint8_t>() == 0) return get_vec<std::uint32_t>();
    const auto n = get<std::uint64_t>();
    const auto first = get<std::uint32_t>();
    const auto tokens = get_vec<std::uint32_t>();
    std::vector<std::uint32_t> s;
    s.reserve(std::min<std::uint64_t>(n, std::uint64_t(64) * (tokens.size() + 1)));
    s.push_back(first);
    for (std::size_t t = 0; t < tokens.size(); ++t) {
      if (tokens[t] != 0) {
        s.push_back(s.back() + tokens[t]);
      } else {
        if (t + 1 >= tokens.size() || tokens[t + 1] > n - s.size())
          throw std::runtime_error("checkpoint engine state: damaged cell starts");
        const std::uint32_t value = s.back();  // (not a reference into s while it grows)
        s.insert(s.end(), tokens[++t], value);
      }
      if (s.size() > n) throw std::runtime_error("checkpoint engine state: damaged cell starts");
    }
    if (s.size() != n) throw std::runtime_error("checkpoint engine state: damaged cell starts");
    return s;
  }
};
}  // namespace

std::string Simulation::engine_state() const {
  Bytes b;
  if (comm_.parallel()) {
    // Layout 10 (several ranks): the skin, the slabs, each rank's count of particles (the
    // checkpoint holds them in rank order), the counters, then each rank's neighbour
    // structure as built (parallel_structure()): a restart on as many ranks takes it up and
    // continues bit for bit, and writing the checkpoint changes nothing in this run. With a
    // rebuild pending (particles inserted) no structure is kept: the next step rebuilds on
    // either side. (8: without the structures, the restart rebuilt at its first step and so
    // did the run that wrote it; 6: without the skin either)
    b.put(std::uint32_t(10));
    b.put(skin_); b.put(largest_skin_); b.put(drifts_since_build_);
    b.put_str(slabs_.state());
    const std::vector<std::string> counts = comm_.gather(std::string(
        reinterpret_cast<const char*>(&p_.n_local), sizeof(std::size_t)));
    std::vector<std::uint64_t> n_local;
    for (const auto& c : counts) {
      std::size_t v;
      std::memcpy(&v, c.data(), sizeof v);
      n_local.push_back(v);
    }
    b.put_vec(n_local);
    b.put(rebuilds_);
    b.put(comm_.sum(wall_corrections_));
    b.put(next_id_);
    b.put_str(flows().state(time_));  // (the removal counts summed; a restart keeps them on the root)
    b.put(rebalances_);
    b.put(last_rebalance_step_);
    // (every rank takes the same branch: the gather below is collective)
    const bool pending = comm_.any(rebuild_pending_);
    b.put(std::uint8_t(pending));
    if (!pending) {
      const std::vector<std::string> structures = comm_.gather(parallel_structure());
      b.put(std::uint64_t(structures.size()));
      for (const auto& one : structures) b.put_str(one);
    }
    return b.buf;
  }
  // layout version (2: + next id, inflow/outflow state; 3: kind-major cells; 4: + the fluid
  // positions of the last rebuild; 5: + the pending-rebuild flag, and with it set only the
  // counters: particles were inserted, the next step rebuilds whatever the structure was;
  // 7: + first, the skin now, the largest so far and the drifts since the last rebuild;
  // 9: the cell starts run-length coded, Bytes::put_starts)
  b.put(std::uint32_t(9));
  b.put(skin_); b.put(largest_skin_); b.put(drifts_since_build_);
  b.put(std::uint8_t(rebuild_pending_));
  if (rebuild_pending_) {
    b.put(rebuilds_);
    b.put(wall_corrections_);
    b.put(next_id_);
    b.put_str(flows_.state(time_));
    return b.buf;
  }
  b.put_starts(grid_.fluid_start);
  b.put_starts(grid_.solid_start);
  b.put_starts(grid_.ghost_fluid_start);
  b.put_starts(grid_.ghost_solid_start);
  b.put_vec(p_.ghost_source);
  for (int a = 0; a < 3; ++a) b.put_vec(halo_.shift(a));
  b.put_vec(solid_active_);
  b.put(displacement_since_build_);
  b.put(rebuilds_);
  b.put(wall_corrections_);
  b.put(next_id_);
  b.put_str(flows_.state(time_));
  b.put_vec(built_positions_);
  return b.buf;
}

// This rank's neighbour structure as the last rebuild left it (several ranks): the cell
// starts, the ghosts (sources, image offsets, the halo's links), the active solids, the
// displacement bound and the fluid positions the range table was found from.
std::string Simulation::parallel_structure() const {
  Bytes b;
  b.put_starts(grid_.fluid_start);
  b.put_starts(grid_.solid_start);
  b.put_starts(grid_.ghost_fluid_start);
  b.put_starts(grid_.ghost_solid_start);
  b.put_vec(p_.ghost_source);
  for (int a = 0; a < 3; ++a) b.put_vec(halo_.shift(a));
  b.put_str(halo_.links_state());
  b.put_vec(solid_active_);
  b.put(displacement_since_build_);
  b.put_vec(built_positions_);
  return b.buf;
}

// Takes up parallel_structure()'s bytes of this rank (a restart on as many ranks, from the
// same slabs and locals in the same order). Collective: the ghosts' constants and positions
// come from the neighbours.
void Simulation::restore_parallel_structure(const std::string& bytes) {
  // Every part read and checked first, then a gate: a rank whose part is damaged alone ends
  // every rank, named, where the others waited for it in the halo's messages for ever.
  std::vector<std::uint32_t> sources;
  std::vector<double> shifts[3];
  std::string links;
  std::exception_ptr failed;
  try {
    Bytes b{bytes};
    grid_.fluid_start = b.get_starts();
    grid_.solid_start = b.get_starts();
    grid_.ghost_fluid_start = b.get_starts();
    grid_.ghost_solid_start = b.get_starts();
    sources = b.get_vec<std::uint32_t>();
    for (auto& v : shifts) v = b.get_vec<double>();
    links = b.get_str();
    check_restored_structure(sources, shifts, /*images_only=*/false);
    Halo::check_links(links, p_.n_local, sources);
    solid_active_ = b.get_vec<std::uint8_t>();
    if (solid_active_.size() != p_.n_local + sources.size())  // (a flag per particle, locals and ghosts)
      throw std::runtime_error("checkpoint engine state is inconsistent (active-solid flags for another "
                               "particle count): a damaged checkpoint, or one of another build");
    displacement_since_build_ = b.get<double>();
    built_positions_ = b.get_vec<double>();
    if (built_positions_.size() != 3 * (grid_.fluid_end() - grid_.fluid_begin()))
      throw std::runtime_error("checkpoint engine state: the positions of the last rebuild do not "
                               "match the fluid particles");
  } catch (const std::bad_alloc&) {
    throw;
  } catch (...) {
    failed = std::current_exception();
  }
  pass_start_gate(comm_, failed);
  halo_.restore_remote(p_, sources, shifts, links, &comm_);
  // (as the rebuild does: the state the Richards stage reads before the next density pass)
  if (richards_.active()) {
    halo_.update(p_, p_.rho);
    update_water_ghosts();
  }
  p_over_rho2_.assign(p_.size(), 0.0f);
  refresh_partner_constants();
  build_fluid_ranges(/*keep_positions=*/false);
  build_active_solid_ranges();
}

// Every index a restored structure holds within the particles it indexes: a file written
// by another build, or edited with its checksum made again, must not send the pair loops
// out of the arrays.
void Simulation::check_restored_structure(const std::vector<std::uint32_t>& sources,
                                          const std::vector<double> (&shifts)[3], bool images_only) const {
  if (grid_.fluid_start.size() != grid_.n_cells() + 1 || grid_.fluid_start.back() != p_.n_local)
    throw std::runtime_error("checkpoint engine state does not match the case's grid (was the "
                             "domain, h or skin changed?)");
  const std::size_t n = p_.n_local, ng = sources.size(), nc1 = grid_.n_cells() + 1;
  bool ok = grid_.solid_start.size() == nc1 && shifts[0].size() == ng && shifts[1].size() == ng &&
            shifts[2].size() == ng &&
            (ng == 0 ? grid_.ghost_fluid_start.empty() && grid_.ghost_solid_start.empty()
                     : grid_.ghost_fluid_start.size() == nc1 && grid_.ghost_solid_start.size() == nc1);
  auto within = [&](const std::vector<std::uint32_t>& v, std::size_t lo, std::size_t hi) {
    for (std::size_t c = 0; c < v.size(); ++c)
      if (v[c] < lo || v[c] > hi || (c && v[c] < v[c - 1])) return false;
    return true;
  };
  ok = ok && within(grid_.fluid_start, 0, n) && within(grid_.solid_start, 0, n) &&
       within(grid_.ghost_fluid_start, n, n + ng) && within(grid_.ghost_solid_start, n, n + ng);
  // (images only, one process: every source a local; on several ranks a remote ghost names
  // itself, an image a local or a ghost)
  const std::size_t source_end = images_only ? n : n + ng;
  for (std::size_t k = 0; ok && k < ng; ++k) ok = sources[k] < source_end;
  if (!ok)
    throw std::runtime_error("checkpoint engine state is inconsistent (cell starts or ghost sources "
                             "outside the particles): a damaged checkpoint, or one of another build");
}

void Simulation::restore_engine_state(const std::string& bytes) {
  Bytes b{bytes};
  bool widened_skin = false;
  const auto layout = b.get<std::uint32_t>();
  if (layout < 1 || layout > 10)
    throw std::runtime_error(fmt::format("checkpoint engine state: layout {} unknown to this build "
                                         "(it reads 1 to 10)", layout));
  if (layout >= 7) {
    // The skin of the last rebuild, and the cells of its cut (the grid starts below, or the
    // rebuild of several ranks, are those of that grid).
    skin_ = b.get<double>();
    largest_skin_ = b.get<double>();
    drifts_since_build_ = b.get<std::uint64_t>();
    // (a run restarted with a narrower fixed run.skin keeps its skin to the next rebuild)
    if (!(skin_ >= 0.0 && skin_ <= std::max(1.0, kAutoSkinMax)))
      throw std::runtime_error(fmt::format("checkpoint engine state: skin {} outside 0 .. 1 (a damaged "
                                           "checkpoint, or one of another build)", skin_));
    // A wider run.skin than the checkpoint's: its neighbour structure is for a shorter search
    // radius, so it is rebuilt with the new skin (the run goes on correctly, not bit-identically).
    if (skin_ < cfg_.skin) {
      if (slabs_.split()) {
        double narrowest = std::numeric_limits<double>::infinity();
        for (std::size_t r = 0; r + 1 < slabs_.bounds.size(); ++r)
          narrowest = std::min(narrowest, slabs_.bounds[r + 1] - slabs_.bounds[r]);
        if (narrowest < cfg_.h * (1.0 + cfg_.skin) * (1.0 + 1e-9))
          throw std::runtime_error(fmt::format(
              "run.skin = {} is wider than the checkpoint's slabs allow (the narrowest is {:.6g} m, the "
              "search radius h (1 + skin) would be {:.6g} m): on the same rank count a restart keeps its "
              "slabs; give run.skin at most {:.4g}, or restart on another number of ranks",
              cfg_.skin, narrowest, cfg_.h * (1.0 + cfg_.skin),
              std::floor((narrowest / (cfg_.h * (1.0 + 1e-9)) - 1.0) * 1e4) / 1e4));
      }
      skin_ = cfg_.skin;
      widened_skin = true;
    }
    apply_skin();
  }
  if (layout == 6 || layout == 8 || layout == 10) {  // written on several ranks (decompose() used the slabs)
    const SlabDecomposition written = SlabDecomposition::from_state(b.get_str(), comm_.rank());
    b.get_vec<std::uint64_t>();
    rebuilds_ = b.get<std::uint64_t>();
    const auto corrections = b.get<std::uint64_t>();  // (all ranks': kept once, on the root)
    wall_corrections_ = comm_.root() ? corrections : 0;
    next_id_ = b.get<std::uint64_t>();
    flows_.restore(b.get_str(), time_);
    if (!comm_.root()) flows_.set_removal_counts(std::vector<std::uint64_t>(flows_.removal_counts().size(), 0));
    rebalances_ = b.get<std::uint64_t>();
    last_rebalance_step_ = b.get<std::uint64_t>();
    // Layout 10 on as many ranks (choose_share kept the slabs and each rank's locals in
    // their order) and the same skin: the structure as built, so that the run goes on bit
    // for bit. Otherwise (another rank count, a wider run.skin, particles just inserted, an
    // older layout) the first step rebuilds.
    const bool structures = layout == 10 && b.get<std::uint8_t>() == 0;
    if (structures && written.ranks == comm_.size() && !widened_skin) {
      const auto count = b.get<std::uint64_t>();
      if (count != std::uint64_t(comm_.size()))
        throw std::runtime_error("checkpoint engine state: the ranks' structures do not match its ranks");
      std::string mine;
      for (std::uint64_t r = 0; r < count; ++r) {
        std::string one = b.get_str();
        if (r == std::uint64_t(comm_.rank())) mine = std::move(one);
      }
      restore_parallel_structure(mine);
      rebuild_pending_ = false;
      return;
    }
    rebuild_pending_ = true;
    p_over_rho2_.assign(p_.size(), 0.0f);
    return;
  }
  if (comm_.parallel()) {
    // A one-rank checkpoint restarted on several: its neighbour structure describes the
    // whole domain; rebuilt for the slabs (the run goes on correctly, not bit-identically).
    // Its counters, next id and the sources' and sinks' state carry on (dropping them made
    // a source re-insert what it had already delivered).
    const bool inserted = layout >= 5 && b.get<std::uint8_t>() != 0;
    if (!inserted) {  // (the structure: cell starts [and from layout 3 the ghosts' sources], shifts,
                      // active solids, displacement)
      if (layout >= 9) {
        for (int k = 0; k < 4; ++k) b.get_starts();
        b.get_vec<std::uint32_t>();
      } else {
        for (int k = 0; k < (layout < 3 ? 3 : 5); ++k) b.get_vec<std::uint32_t>();
      }
      for (int a = 0; a < 3; ++a) b.get_vec<double>();
      b.get_vec<std::uint8_t>();
      b.get<double>();
    }
    const std::uint64_t rebuilds = b.get<std::uint64_t>(), corrections = b.get<std::uint64_t>();
    if (layout >= 2) {
      next_id_ = b.get<std::uint64_t>();
      flows_.restore(b.get_str(), time_);
    }
    // (kept once, on the root, as a checkpoint of several ranks keeps them)
    if (!comm_.root()) flows_.set_removal_counts(std::vector<std::uint64_t>(flows_.removal_counts().size(), 0));
    rebuild_neighbours();
    rebuilds_ = rebuilds + 1;
    wall_corrections_ = comm_.root() ? corrections : 0;
    return;
  }
  if (layout < 3) {
    // Layouts 1-2 sorted cells by (cell, kind); this build sorts by (kind, cell). Keep the
    // counters and the source/sink state, and rebuild the neighbour structure: the run goes
    // on correctly but is not bit-identical to an uninterrupted run of the older build.
    b.get_vec<std::uint32_t>();
    b.get_vec<std::uint32_t>();
    b.get_vec<std::uint32_t>();
    for (int a = 0; a < 3; ++a) b.get_vec<double>();
    b.get_vec<std::uint8_t>();
    b.get<double>();
    const auto rebuilds = b.get<std::uint64_t>();
    const auto corrections = b.get<std::uint64_t>();
    if (layout == 2) {
      next_id_ = b.get<std::uint64_t>();
      flows_.restore(b.get_str(), time_);
    }
    rebuild_neighbours();
    rebuilds_ = rebuilds + 1;
    wall_corrections_ = corrections;
    return;
  }
  if (layout >= 5 && b.get<std::uint8_t>() != 0) {  // inserted particles: rebuilt by the next step
    rebuilds_ = b.get<std::uint64_t>();
    wall_corrections_ = b.get<std::uint64_t>();
    next_id_ = b.get<std::uint64_t>();
    flows_.restore(b.get_str(), time_);
    rebuild_pending_ = true;
    p_over_rho2_.assign(p_.size(), 0.0f);
    return;
  }
  if (widened_skin) {  // (the structure read past, the rest kept; rebuilt for the new cut)
    for (int k = 0; k < 4; ++k) layout >= 9 ? b.get_starts() : b.get_vec<std::uint32_t>();
    b.get_vec<std::uint32_t>();
    for (int a = 0; a < 3; ++a) b.get_vec<double>();
    b.get_vec<std::uint8_t>();
    b.get<double>();
    const std::uint64_t rebuilds = b.get<std::uint64_t>();
    wall_corrections_ = b.get<std::uint64_t>();
    next_id_ = b.get<std::uint64_t>();
    flows_.restore(b.get_str(), time_);
    rebuild_neighbours();
    rebuilds_ = rebuilds + 1;
    return;
  }
  auto starts = [&] { return layout >= 9 ? b.get_starts() : b.get_vec<std::uint32_t>(); };
  grid_.fluid_start = starts();
  grid_.solid_start = starts();
  grid_.ghost_fluid_start = starts();
  grid_.ghost_solid_start = starts();
  const auto sources = b.get_vec<std::uint32_t>();
  std::vector<double> shifts[3];
  for (auto& s : shifts) s = b.get_vec<double>();
  check_restored_structure(sources, shifts, /*images_only=*/true);
  halo_.restore(p_, sources, shifts);
  solid_active_ = b.get_vec<std::uint8_t>();
  if (solid_active_.size() != p_.size())  // (a flag per particle, locals and ghosts)
    throw std::runtime_error("checkpoint engine state is inconsistent (active-solid flags for another "
                             "particle count): a damaged checkpoint, or one of another build");
  displacement_since_build_ = b.get<double>();
  rebuilds_ = b.get<std::uint64_t>();
  wall_corrections_ = b.get<std::uint64_t>();
  next_id_ = b.get<std::uint64_t>();
  flows_.restore(b.get_str(), time_);
  // Layout 4 keeps the fluid positions of the last rebuild, and so the same candidate
  // ranges and displacement bound; a layout-3 state lacks them: the neighbour structure is
  // rebuilt (the run goes on correctly, but not bit-identical to the uninterrupted run).
  if (layout < 4) {
    const std::uint64_t rebuilds = rebuilds_;
    rebuild_neighbours();
    rebuilds_ = rebuilds + 1;
    return;
  }
  built_positions_ = b.get_vec<double>();
  if (built_positions_.size() != 3 * (grid_.fluid_end() - grid_.fluid_begin()))
    throw std::runtime_error("checkpoint engine state: the positions of the last rebuild do not "
                             "match the fluid particles");
  p_over_rho2_.assign(p_.size(), 0.0f);
  refresh_partner_constants();
  build_fluid_ranges(/*keep_positions=*/false);
  build_active_solid_ranges();
}

void Simulation::restore_richards_state(const std::string& bytes) {
  richards_.restore_state(bytes, comm_);
  // Before Richards state version 5 (the per-body split of water_boundary_in) a held body
  // without a psi schedule marked its particles 1, and the k-th body with one 2 + k; every
  // held body is now a group (2 + held_group, BodyWater). Read with today's numbering, a
  // schedule followed a constant body's group, so the scheduled body's head stayed where
  // the checkpoint left it. Renumbered here, locals and ghosts alike (the ghosts hold their
  // sources' old numbers); an old 1 of several constant bodies stays 1 (held, in no body's
  // share: the checkpoint does not say which body it was).
  std::uint32_t version = 0;
  if (bytes.size() >= sizeof version) std::memcpy(&version, bytes.data(), sizeof version);
  if (version == 0 || version >= 5) return;
  std::uint8_t renumber[256];
  for (int v = 0; v < 256; ++v) renumber[v] = std::uint8_t(v);
  int scheduled = 0;
  std::vector<int> constant;  // (the held groups of the bodies without a schedule)
  for (const BodySpec& b : cfg_.bodies) {
    if (b.water.held_group < 0) continue;
    if (b.water.psi_schedule.empty()) constant.push_back(b.water.held_group);
    else if (2 + scheduled < 256) renumber[2 + scheduled++] = std::uint8_t(2 + b.water.held_group);
  }
  if (constant.size() == 1) renumber[1] = std::uint8_t(2 + constant.front());
  for (std::uint8_t& h : p_.head_fixed) h = renumber[h];
}

int Simulation::decomposition_axis(const CaseConfig& cfg) {
  return cfg.decomposition_axis >= 0 ? cfg.decomposition_axis : SlabDecomposition::longest_axis(domain_of(cfg));
}

WorkProfile Simulation::start_profile(const CaseConfig& cfg) {
  const Domain d = domain_of(cfg);
  const int axis = decomposition_axis(cfg);
  return WorkProfile(d.lo[axis], d.hi[axis], 0.25 * std::min(cfg.h * (1.0 + cfg.skin), cfg.dx),
                     std::size_t(1) << 20);
}

WorkWeights Simulation::work_weights(const CaseConfig& cfg) {
  // The share of steps that run the Richards stage: every step in Richards-only mode, every
  // N-th with richards_every = N, and "auto" counted as every 4th (it runs at least every
  // 8th; drop imbibition runs it about every 4th).
  const double richards_share = !cfg.navier_stokes ? 1.0
                                : cfg.richards_every == CaseConfig::kRichardsEveryAuto
                                    ? 0.25
                                    : 1.0 / double(cfg.richards_every);
  WorkWeights w;
  w.solid.assign(cfg.materials.size(), WorkWeights::kSolidWeight);
  for (std::size_t k = 0; k < cfg.materials.size(); ++k)
    if (cfg.materials[k].porous) w.solid[k] += float(WorkWeights::kPorousWeight * richards_share);
  return w;
}

// Several ranks: the slabs are placed from the work of every particle the bodies make (a
// build that stores none, summing a WorkProfile in bins of a quarter of the lattice
// spacing), then each rank builds and stores its own slab's particles only: the ids and
// order of a whole build followed by the split, without any rank holding the whole set.
void Simulation::build_share() {
  // (a gate at the end: a rank that cannot read a body's particle file, or meets another error
  // of the build alone, ends every rank, named, where the others waited for it in the next
  // collective for ever; an error of every rank alike is thrown as on one process)
  std::exception_ptr failed;
  try {
    build_own_share();
  } catch (const std::bad_alloc&) {
    throw;
  } catch (...) {
    failed = std::current_exception();
  }
  pass_start_gate(comm_, failed);
}

void Simulation::build_own_share() {
  const Domain d = domain_of(cfg_);
  const int axis = decomposition_axis(cfg_);
  const double cut = cfg_.h * (1.0 + cfg_.skin);
  WorkProfile work = start_profile(cfg_);
  visit_bodies(cfg_, [&](Kind k, std::uint16_t material, const Vec3& r) {
    work.add(d.wrap(axis, r[axis]), work_weights_(k, material));
  });
  slabs_ = SlabDecomposition::balanced(work, d, comm_.size(), comm_.rank(), cut * (1.0 + 1e-9), axis);
  std::size_t expected = 0;  // (for the arrays' capacity: the bins within this slab, and one either side)
  for (std::size_t b = 0; b < work.count.size(); ++b) {
    const double w = (work.hi - work.lo) / double(work.count.size());
    if (work.lo + double(b + 1) * w >= slabs_.lo() && work.lo + double(b) * w <= slabs_.hi()) expected += work.count[b];
  }
  const BodyFilter keep{[&](Kind, std::uint16_t, const Vec3& r) { return slabs_.owner(d.wrap(axis, r[axis])) == comm_.rank(); },
                        expected, /*warn=*/comm_.root()};
  build_bodies(cfg_, p_, nullptr, &keep);
}

// The slabs of this run and which of n particles (a checkpoint's, in its order) this rank
// keeps, as increasing indices. A checkpoint written on as many ranks gives its slabs and
// each rank's exact share (the order of its locals too, for a bit-identical continuation);
// otherwise the slabs are balanced on the particles' work along decomposition_axis, from
// `coordinate(axis)` and `work()` (each particle's WorkWeights) of all n.
std::vector<std::uint64_t> Simulation::choose_share(
    std::uint64_t n, const std::string& engine_state,
    const std::function<std::vector<double>(int)>& coordinate,
    const std::function<std::vector<float>()>& work_of) {
  const Domain d = domain_of(cfg_);
  const int ranks = comm_.size(), rank = comm_.rank();
  std::vector<std::uint64_t> mine;
  if (engine_state.size() >= 4) {
    Bytes b{engine_state};
    const auto layout = b.get<std::uint32_t>();
    if (layout == 8 || layout == 10) {  // (the skin first: restore_engine_state reads it)
      b.get<double>();
      b.get<double>();
      b.get<std::uint64_t>();
    }
    if (layout == 6 || layout == 8 || layout == 10) {
      SlabDecomposition s = SlabDecomposition::from_state(b.get_str(), rank);
      const auto shares = b.get_vec<std::uint64_t>();
      std::uint64_t total = 0;
      for (const auto k : shares) total += k;
      if (total != n) throw std::runtime_error("checkpoint: the ranks' shares do not add up to its particles");
      if (s.ranks == ranks) {
        // (the same ranks: the checkpoint's slabs go on, so that the run continues bit for
        // bit; a run.decomposition_axis given now is said to wait for another rank count)
        if (cfg_.decomposition_axis >= 0 && cfg_.decomposition_axis != s.axis && comm_.root())
          warn(fmt::format("run.decomposition_axis = {} is not applied: a restart on the same {} ranks keeps its "
                           "checkpoint's slabs along {} (another rank count cuts them anew)",
                           "xyz"[cfg_.decomposition_axis], ranks, "xyz"[s.axis]));
        slabs_ = s;
        std::uint64_t first = 0;
        for (int r = 0; r < rank; ++r) first += shares[std::size_t(r)];
        for (std::uint64_t i = first; i < first + shares[std::size_t(rank)]; ++i) mine.push_back(i);
        return mine;
      }
    }
  }
  const int axis = decomposition_axis(cfg_);
  const std::vector<double> c = coordinate(axis);
  const double cut = cfg_.h * (1.0 + cfg_.skin);
  {
    const std::vector<float> w = work_of();
    WorkProfile work = start_profile(cfg_);
    for (std::size_t i = 0; i < c.size(); ++i) work.add(d.wrap(axis, c[i]), w[i]);
    slabs_ = SlabDecomposition::balanced(work, d, ranks, rank, cut * (1.0 + 1e-9), axis);
  }
  for (std::uint64_t i = 0; i < n; ++i)
    if (slabs_.owner(d.wrap(axis, c[i])) == rank) mine.push_back(i);
  return mine;
}

int Simulation::ranks_of_engine_state(const std::string& engine_state) {
  if (engine_state.size() < 4) return 0;
  Bytes b{engine_state};
  const auto layout = b.get<std::uint32_t>();
  if (layout != 6 && layout != 8 && layout != 10) return 1;  // (written by one process)
  if (layout != 6) {  // (the skin first)
    b.get<double>();
    b.get<double>();
    b.get<std::uint64_t>();
  }
  return SlabDecomposition::from_state(b.get_str(), 0).ranks;
}

// Restart from restored particles (all of the checkpoint's): keeps this rank's share.
void Simulation::decompose(const std::string& engine_state) {
  if (!comm_.parallel()) {  // (one slab: the whole domain)
    slabs_ = SlabDecomposition::balanced(Particles{}, domain_of(cfg_), 1, 0, 0.0);
    return;
  }
  const std::vector<std::uint64_t> mine = choose_share(
      p_.n_local, engine_state,
      [this](int a) { return std::vector<double>(p_.coordinate(a), p_.coordinate(a) + p_.n_local); },
      [this] {
        std::vector<float> w(p_.n_local);
        for (std::size_t i = 0; i < p_.n_local; ++i) w[i] = work_weights_(p_.kind[i], p_.material[i]);
        return w;
      });
  std::vector<std::uint32_t> others;
  std::size_t k = 0;
  for (std::size_t i = 0; i < p_.n_local; ++i) {
    if (k < mine.size() && mine[k] == i) { ++k; continue; }
    others.push_back(std::uint32_t(i));
  }
  p_.remove_locals(others);
  count_totals();
}

// Restart from a checkpoint file: reads this rank's share only (on several ranks, the
// file's kinds and one coordinate first, unless the file holds the shares of as many ranks).
void Simulation::read_share(const CheckpointFile& f) {
  if (!comm_.parallel()) {  // (one slab: every particle)
    f.read(p_);
    slabs_ = SlabDecomposition::balanced(Particles{}, domain_of(cfg_), 1, 0, 0.0);
    return;
  }
  // (each rank reads the file alone: a gate before the next collective, as in build_share)
  std::exception_ptr failed;
  try {
    const std::vector<std::uint64_t> mine = choose_share(
        f.size(), f.meta().engine_state, [&f](int a) { return f.coordinate(a); },
        [&f, this] {
          const std::vector<Kind> k = f.kinds();
          const std::vector<std::uint16_t> m = f.materials();
          std::vector<float> w(k.size());
          for (std::size_t i = 0; i < k.size(); ++i) w[i] = work_weights_(k[i], m[i]);
          return w;
        });
    f.read(p_, &mine);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (...) {
    failed = std::current_exception();
  }
  pass_start_gate(comm_, failed);
  count_totals();
}

// At a rebuild on several ranks: when the ranks' work (the WorkWeights of their particles)
// has come apart by more than kRebalanceAbove and kRebalanceEvery steps have
// passed since the last time, the slabs are cut again from the work along the axis (a
// histogram of bins a quarter of the search radius wide, summed over the ranks) and every
// particle goes to its new owner. The decision and the cuts come from data every rank has,
// so every rank takes them together; the count and step are part of the checkpoint.
void Simulation::rebalance_if_needed() {
  const int ranks = comm_.size(), rank = comm_.rank();
  const double* c = p_.coordinate(slabs_.axis);
  double mine = 0;
  for (std::size_t i = 0; i < p_.n_local; ++i) mine += work_weights_(p_.kind[i], p_.material[i]);
  std::vector<double> work(std::size_t(ranks), 0.0);
  work[std::size_t(rank)] = mine;
  work = comm_.sum(work);
  double total = 0, worst = 0;
  for (const double w : work) { total += w; worst = std::max(worst, w); }
  if (!(worst > kRebalanceAbove * total / ranks) || step_ < last_rebalance_step_ + kRebalanceEvery) return;
  const double cut = grid_.cut;
  WorkProfile profile(slabs_.bounds.front(), slabs_.bounds.back(), 0.25 * cut);
  for (std::size_t i = 0; i < p_.n_local; ++i)
    profile.add(domain_.wrap(slabs_.axis, c[i]), work_weights_(p_.kind[i], p_.material[i]));
  profile.weight = comm_.sum(profile.weight);
  last_rebalance_step_ = step_;
  const SlabDecomposition next = slabs_.rebalanced(profile.weight, cut * (1.0 + 1e-9));
  if (next.bounds == slabs_.bounds) return;
  std::vector<std::vector<std::uint32_t>> to(static_cast<std::size_t>(ranks));
  for (std::size_t i = 0; i < p_.n_local; ++i)
    to[std::size_t(next.owner(domain_.wrap(slabs_.axis, c[i])))].push_back(std::uint32_t(i));
  std::vector<std::string> out(static_cast<std::size_t>(ranks));
  for (int r = 0; r < ranks; ++r) out[std::size_t(r)] = p_.pack(to[std::size_t(r)]);
  const std::vector<std::string> in = comm_.alltoall(out);
  p_ = Particles{};
  for (const auto& part : in) p_.append_packed(part);  // (in rank order: deterministic)
  slabs_ = next;
  local_domain_ = slabs_.local_domain(domain_);
  grid_.define(local_domain_, cut);
  // This rank's solids changed: what was summed or listed once for them is made again.
  static_solid_sum_.clear();
  richards_.reset_static_pairs();
  ++rebalances_;
}

// At a rebuild on several ranks: fluid particles that left this rank's slab go to the rank
// whose slab they entered (a neighbour: between rebuilds a particle moves less than half the
// skin, and a slab is at least the search radius wide). Received particles are appended,
// from the lower neighbour first; the sort by cell that follows orders them.
void Simulation::migrate() {
  const double* c = p_.coordinate(slabs_.axis);
  std::vector<std::uint32_t> leaving, to[2];
  const int rank = slabs_.rank, lower = slabs_.lower(), upper = slabs_.upper();
  for (std::size_t i = 0; i < p_.n_local; ++i) {
    if (p_.kind[i] != Kind::fluid) continue;
    const int o = slabs_.owner(c[i]);
    if (o == rank) continue;
    // Outside a closed side: it stays here, where the escape check removes it (domain.escape =
    // "remove") or stops the run with "left the domain", as on one process.
    const int a = slabs_.axis;
    if (!domain_.periodic[a] && (c[i] < domain_.lo[a] || c[i] > domain_.hi[a])) continue;
    if (o != lower && o != upper) {
      if (!lost_particle_) {
        lost_particle_ = true;
        lost_reason_ = fmt::format("particle id {} moved across more than one rank's slab "
                                   "(to {:.6g} m on {}) between two rebuilds: a particle that fast "
                                   "has left the flow; {}, or run on fewer ranks (wider slabs)",
                                   p_.id[i], c[i], "xyz"[slabs_.axis], step_advice());
      }
      continue;
    }
    to[o == lower ? 0 : 1].push_back(std::uint32_t(i));
    leaving.push_back(std::uint32_t(i));
  }
  const std::string out0 = p_.pack(to[0]), out1 = p_.pack(to[1]);
  p_.remove_locals(leaving);
  std::string in;
  comm_.sendrecv(lower, out0, upper, in, 1);  // mine go down; the upper neighbour's come
  std::string in_lower;
  comm_.sendrecv(upper, out1, lower, in_lower, 2);
  p_.append_packed(in_lower);
  p_.append_packed(in);
}

void Simulation::setup_physics() {
  for (int a = 0; a < 3; ++a) {
    domain_.lo[a] = cfg_.lo[a];
    domain_.hi[a] = cfg_.hi[a];
    domain_.periodic[a] = cfg_.periodic[a];
  }
  mass_ = cfg_.rho0 * cfg_.dx * cfg_.dx * cfg_.dx;
  const WendlandC2 W = WendlandC2::make(cfg_.h);
  eos_ = TaitEOS::make(cfg_.rho0, cfg_.c, cfg_.gamma, cfg_.pressure_floor);
  density_ = DensitySummation{W, mass_,
                              cfg_.wall_penetration == WallPenetration::solid_density
                                  ? cfg_.dx * cfg_.dx * cfg_.dx : 0.0};
  momentum_ = MomentumEquation{};
  momentum_.W = W;
  momentum_.pf = PairwiseForce::make(cfg_.h);
  momentum_.mass = mass_;
  momentum_.mu = cfg_.mu;
  wall_ = WallTreatment{W, mass_, cfg_.wall_omega, cfg_.dx, cfg_.wall_velocity};
  limits_ = TimeStepLimits{cfg_.h, cfg_.c, cfg_.mu, cfg_.dt_safety};
  local_domain_ = slabs_.local_domain(domain_);
  grid_.define(local_domain_, cfg_.h * (1.0 + cfg_.skin));
  skin_ = largest_skin_ = cfg_.skin;
  for (int a = 0; a < 3; ++a) pair_origin_[a] = domain_.lo[a] - grid_.cut;  // (= the grid's on one rank)
  richards_.setup(cfg_, mass_, p_);
  if (comm_.parallel()) {
    // Every rank takes part in the Richards stage's collectives when any has porous
    // particles.
    richards_.set_active(comm_.any(richards_.active()));
  }
  // A source whose box holds no free porous particle can never act (solids do not move, nor
  // change their hold): refused, at the start and at a restart.
  richards_.count_sources(p_, comm_);
  for (std::size_t k = 0; k < cfg_.matrix_sources.size(); ++k)
    if (richards_.source_counts()[k] == 0) {
      const MatrixSourceSpec& m = cfg_.matrix_sources[k];
      bool meets_domain = true;  // (a box beside the domain: a slip of unit or axis)
      for (int a = 0; a < 3; ++a) meets_domain = meets_domain && m.lo[a] <= cfg_.hi[a] && cfg_.lo[a] <= m.hi[a];
      const std::string outside =
          meets_domain ? std::string()
                       : fmt::format(" (it lies outside the domain [{}, {}, {}]-[{}, {}, {}])", cfg_.lo.x, cfg_.lo.y,
                                     cfg_.lo.z, cfg_.hi.x, cfg_.hi.y, cfg_.hi.z);
      throw CaseError(fmt::format(
          "{}:{}: [[matrix_source]] '{}': its box [{}, {}, {}]-[{}, {}, {}]{} holds the centre of no free porous "
          "particle (held fixed_head and free_drainage particles take no source), so it would never act: expected "
          "a box around part of the porous matrix",
          cfg_.file, m.source_line, m.name, m.lo.x, m.lo.y, m.lo.z, m.hi.x, m.hi.y, m.hi.z, outside));
    }
  physics_ready_ = true;
}

// Per-particle constants of the pair loops (locals and ghosts), as floats for SIMD.
// Switching the pairwise force off leaves every strength at zero.
void Simulation::refresh_partner_constants() {
  inv_rho_.resize(p_.size());
  fluid_flag_.resize(p_.size());
  partner_strength_.resize(p_.size());
  const std::size_t n_materials = cfg_.materials.size();
  bool bad_material = false;
#pragma omp parallel for schedule(static) reduction(|| : bad_material)
  for (long li = 0; li < long(p_.size()); ++li) {
    const std::size_t i = std::size_t(li);
    inv_rho_[i] = p_.rho[i] > 0 ? float(1.0 / p_.rho[i]) : 0.0f;
    const bool fluid = p_.kind[i] == Kind::fluid;
    fluid_flag_[i] = fluid ? 1.0f : 0.0f;
    double s = cfg_.s_ff;
    if (!fluid) {
      if (p_.material[i] < n_materials) {
        s = cfg_.materials[p_.material[i]].s_sf;
      } else {
        bad_material = true;  // (thrown below: not out of a parallel region)
        s = 0;
      }
    }
    partner_strength_[i] = cfg_.pairwise_force ? float(s) : 0.0f;
  }
  if (bad_material) throw std::out_of_range("a solid particle names a material the case does not define");
}

// Float positions for the pair loops, relative to the grid origin (locals and ghosts).
void Simulation::refresh_pair_positions() {
  const std::size_t n = p_.size();
  xf_.resize(n); yf_.resize(n); zf_.resize(n);
  const double ox = pair_origin_[0], oy = pair_origin_[1], oz = pair_origin_[2];
#pragma omp parallel for schedule(static)
  for (long li = 0; li < long(n); ++li) {
    const std::size_t i = std::size_t(li);
    xf_[i] = float(p_.x[i] - ox); yf_[i] = float(p_.y[i] - oy); zf_[i] = float(p_.z[i] - oz);
  }
}

void Simulation::rebuild_neighbours() {
  p_.drop_ghosts();
  apply_skin();
  const double margin = escape_margin();
  const bool escape_removes = cfg_.escape == "remove";
  // Solids never move: once sorted (and so wrapped and checked) they are skipped here.
  // Wrapped in parallel; the first lost particle (lowest index, lowest axis) is reported.
  auto lost = [&](std::size_t i, int a) {
    const double v = p_.coordinate(a)[i];
    // With escape = "remove" a (finite) escaped fluid particle is removed at the end of
    // the step instead (apply_inflow_outflow).
    const bool outside = v < domain_.lo[a] - margin || v > domain_.hi[a] + margin;
    const bool removable = escape_removes && p_.kind[i] == Kind::fluid;
    return !domain_.periodic[a] && ((outside && !removable) || !std::isfinite(v));
  };
  const std::size_t wrap_from = grid_.solids_sorted ? grid_.solid_end() : 0;
  long first_lost = long(p_.n_local);
#pragma omp parallel for schedule(static) reduction(min : first_lost)
  for (long li = long(wrap_from); li < long(p_.n_local); ++li) {
    const std::size_t i = std::size_t(li);
    p_.x[i] = domain_.wrap(0, p_.x[i]);
    p_.y[i] = domain_.wrap(1, p_.y[i]);
    p_.z[i] = domain_.wrap(2, p_.z[i]);
    if (lost(i, 0) || lost(i, 1) || lost(i, 2)) first_lost = std::min(first_lost, li);
  }
  if (!lost_particle_ && first_lost < long(p_.n_local)) {
    const std::size_t i = std::size_t(first_lost);
    const int a = lost(i, 0) ? 0 : (lost(i, 1) ? 1 : 2);
    lost_particle_ = true;
    lost_reason_ = fmt::format(
        "particle id {} left the domain on the {} axis at {:.6g} m (domain {:.6g} .. {:.6g} m): {}, "
        "or give the water room (a larger domain, domain.escape = \"remove\" for splashes, or an "
        "[[outflow]] where it leaves)",
        p_.id[i], "xyz"[a], p_.coordinate(a)[i], domain_.lo[a], domain_.hi[a], step_advice());
  }
  if (slabs_.split()) {
    rebalance_if_needed();
    migrate();
  }
  sort_locals_by_cell(p_, grid_);
  halo_.build(p_, local_domain_, grid_, &slabs_, &comm_);
  if (comm_.parallel()) {
    count_totals();
    // The remote ghosts' state that the Richards stage reads before the next density pass
    // (a Richards-only run has none).
    if (richards_.active()) {
      halo_.update(p_, p_.rho);
      update_water_ghosts();
    }
  }
  p_over_rho2_.assign(p_.size(), 0.0f);
  refresh_partner_constants();
  build_fluid_ranges(/*keep_positions=*/true);
  mark_solids_near_fluid(/*activate=*/true);
  build_active_solid_ranges();
  // Solids are never added or removed during a run; a changed count (a new set-up) means
  // the static part must be summed (again).
  if (static_solid_sum_.size() != grid_.solid_end()) compute_static_solid_density();
  settle_inactive_solids();
  displacement_since_build_ = 0;
  drifts_since_build_ = 0;
  rebuild_pending_ = false;
  ++rebuilds_;
}

// The fluid's candidate partners until the next rebuild (RangeTable): rows of cells within
// cut of each fluid particle at the rebuild, whose positions are kept for a restart
// (engine_state) to find the same ranges. Grown by a relative 1e-6 so that rounding in the
// cell geometry can never drop a partner at r just below h when h + 2 D reaches cut.
void Simulation::build_fluid_ranges(bool keep_positions) {
  const std::size_t first = grid_.fluid_begin(), last = grid_.fluid_end();
  if (keep_positions) {
    built_positions_.resize(3 * (last - first));
#pragma omp parallel for schedule(static)
    for (long li = long(first); li < long(last); ++li) {
      const std::size_t i = std::size_t(li);
      double* q = &built_positions_[3 * (i - first)];
      q[0] = p_.x[i]; q[1] = p_.y[i]; q[2] = p_.z[i];
    }
  }
  if (built_positions_.size() != 3 * (last - first))
    throw std::logic_error("fluid range table: positions of the last rebuild missing");
  const double* q = built_positions_.data();
  fluid_ranges_.build(grid_, first, last, grid_.cut * (1.0 + 1e-6), Partners::all,
                      [q](std::size_t k, double& x, double& y, double& z) {
                        x = q[3 * k]; y = q[3 * k + 1]; z = q[3 * k + 2];
                      });
}

// The fluid partners of each active solid until the next rebuild: solids never move, and a
// fluid partner within h then was within h + D <= cut at the rebuild.
void Simulation::build_active_solid_ranges() {
  const std::uint8_t* active = solid_active_.data();
  active_solid_ranges_.build(
      grid_, 0, grid_.solid_end(), grid_.cut * (1.0 + 1e-6), Partners::fluid_only,
      [this](std::size_t k, double& x, double& y, double& z) { x = p_.x[k]; y = p_.y[k]; z = p_.z[k]; },
      [active](std::size_t k) { return active[k] != 0; });
}

// A solid is active when a fluid particle can come within h of it before the next rebuild,
// i.e. some fluid particle is within h (1 + skin) >= h + (half the skin) of it now. Only
// active solids need their density each step; inactive ones are no fluid's partner. The
// same pass marks for the Richards exchange the fluid particles with a porous solid within
// cut and the porous solids with fluid within cut: only they take part in the fluid–porous
// exchange until the next rebuild (RichardsCoupling::set_near). `activate` false (a
// restart) keeps the active set of the checkpoint and marks only the latter.
void Simulation::mark_solids_near_fluid(bool activate) {
  const bool richards = richards_.active();
  if (!activate && !richards) return;
  // Driven by the fluid (usually far fewer than the walls' particles): each fluid particle
  // marks the solids within cut of it, found in its solid ranges of the table just built
  // (found with radius cut from these positions). Each thread marks into its own flags with
  // plain stores (the loop over a range vectorises), and the threads' flags are ORed: the
  // result is a set and does not depend on the threads' order.
  // The flags cover the solids only, locals [0, n_solid) then ghosts [n_local, n_all) at
  // compact index j - ghost_base (a range lies in one of the two).
  const std::size_t n_all = p_.size(), n_local = p_.n_local, n_solid = grid_.solid_end();
  const std::size_t ghost_base = n_local - n_solid, m = n_all - ghost_base;
  const std::size_t threads = std::size_t(omp_get_max_threads());
  std::vector<std::uint8_t> active_by_thread(activate ? threads * m : 0);
  std::vector<std::uint8_t> porous_by_thread(richards ? threads * m : 0);
  std::vector<std::uint8_t> porous(richards ? m : 0), fluid_near(richards ? n_local : 0);
  for (std::size_t c = 0; c < porous.size(); ++c)
    porous[c] = richards_.is_porous(p_, c < n_solid ? c : c + ghost_base);
  const double cut2 = grid_.cut * grid_.cut;
  const double *x = p_.x.data(), *y = p_.y.data(), *z = p_.z.data();
  const std::uint8_t* is_porous = porous.data();
  const Kind* kind = p_.kind.data();
  for_each_listed(fluid_ranges_, grid_.fluid_begin(), grid_.fluid_end(), [&](std::size_t i, RangeView cr) {
    const std::size_t t = std::size_t(omp_get_thread_num());
    // (restrict locals: the byte stores could otherwise alias the positions and the
    // pointers themselves, which keeps the loops scalar)
    std::uint8_t* __restrict active = activate ? active_by_thread.data() + t * m : nullptr;
    std::uint8_t* __restrict near_fluid = richards ? porous_by_thread.data() + t * m : nullptr;
    const double* __restrict xs = x;
    const double* __restrict ys = y;
    const double* __restrict zs = z;
    const std::uint8_t* __restrict porous_c = is_porous;
    const double xi = xs[i], yi = ys[i], zi = zs[i], c2 = cut2;
    auto within = [xs, ys, zs, xi, yi, zi, c2](std::uint32_t j) {
      const double dx = xi - xs[j], dy = yi - ys[j], dz = zi - zs[j];
      return std::uint8_t(dx * dx + dy * dy + dz * dz < c2);
    };
    std::uint8_t near = 0;
    for (int r = 0; r < cr.n; ++r) {
      const std::uint32_t b = cr.begin[r], e = cr.end[r];
      if (kind[b] != Kind::solid) continue;  // a range holds one kind
      const std::size_t base = b >= n_local ? ghost_base : 0;
      if (!richards) {
        for (std::uint32_t j = b; j < e; ++j) active[j - base] |= within(j);
      } else if (!activate) {
        for (std::uint32_t j = b; j < e; ++j) {
          const std::uint8_t hit = within(j) & porous_c[j - base];
          near_fluid[j - base] |= hit;
          near |= hit;
        }
      } else {
        for (std::uint32_t j = b; j < e; ++j) {
          const std::uint8_t w = within(j), hit = w & porous_c[j - base];
          active[j - base] |= w;
          near_fluid[j - base] |= hit;
          near |= hit;
        }
      }
    }
    if (richards) fluid_near[i] = near;
  });
  // Per particle (locals and ghosts): the OR of the threads' flags.
  auto combine = [&](const std::vector<std::uint8_t>& by_thread, std::vector<std::uint8_t>& out) {
    out.assign(n_all, 0);
#pragma omp parallel for schedule(static)
    for (long lc = 0; lc < long(m); ++lc) {
      const std::size_t c = std::size_t(lc);
      std::uint8_t v = 0;
      for (std::size_t t = 0; t < threads; ++t) v |= by_thread[t * m + c];
      out[c < n_solid ? c : c + ghost_base] = v;
    }
    // A ghost solid is a partner through its image: mark the source.
    for (std::size_t k = 0; k < p_.ghost_source.size(); ++k)
      if (out[n_local + k]) out[p_.ghost_source[k]] = 1;
    halo_.reverse_or(p_, out);  // (copies on the neighbouring ranks: their owners here)
  };
  if (activate) combine(active_by_thread, solid_active_);
  if (richards) {
    std::vector<std::uint8_t> porous_near;
    combine(porous_by_thread, porous_near);
    porous_near.resize(n_local);
    richards_.set_near(std::move(fluid_near), std::move(porous_near));
  }
}

// The part of a solid's density sum that comes from solids (itself included): solids never
// move, so it is summed once, when the solids' order is first known, and kept in the solid
// segment's order (which no rebuild changes, see CellGrid).
void Simulation::compute_static_solid_density() {
  const std::size_t n_solid = grid_.solid_end();
  refresh_pair_positions();
  const PairPositions pos{xf_.data(), yf_.data(), zf_.data(), xf_.size()};
  const auto term = density_.pair(fluid_flag_.data());
  static_solid_sum_.assign(n_solid, 0.0);
  for_each_particle(
      p_, grid_, 0, n_solid, cfg_.h * (1.0 + 1e-6), Partners::solid_only,
      [](std::size_t) { return true; },
      [&](std::size_t i, const CandidateRanges& cr) {
        double s[2];
        sum_pairs(pos, i, cr, cfg_.h, term, s);
        static_solid_sum_[i] = s[0] + density_.W.W0();
      });
}

// A solid with no fluid within cut at this rebuild has none within h until the next (the
// skin), so its density is its static part alone. The density pass skips it; one that fluid
// has left since the last rebuild (drained by a sink or the matrix, removed as it escaped)
// would keep the density it had with that fluid, which the Richards exchange reads (1/rho,
// spec §4) and the snapshots show. (Its p/rho^2, read only by fluid partners, stays 0.)
void Simulation::settle_inactive_solids() {
  const std::size_t n_solid = grid_.solid_end();
  for (std::size_t i = 0; i < n_solid; ++i) {
    if (solid_active_[i]) continue;
    const double rho = density_.mass * static_solid_sum_[i];
    if (p_.rho[i] == rho) continue;
    p_.rho[i] = rho;
    p_.p[i] = eos_.pressure(rho);
    inv_rho_[i] = float(1.0 / rho);
  }
}

void Simulation::compute_density(bool all_solids) {
  const auto term = density_.pair(fluid_flag_.data());
  refresh_pair_positions();
  const PairPositions pos{xf_.data(), yf_.data(), zf_.data(), xf_.size()};
  const std::uint8_t* active = solid_active_.data();
  const double h = cfg_.h, radius = search_radius();
  const std::size_t n_solid = grid_.solid_end();
  auto set = [&](std::size_t i, double rho) {
    p_.rho[i] = rho;
    p_.p[i] = eos_.pressure(rho);
    p_over_rho2_[i] = float(p_.p[i] / (rho * rho));
    inv_rho_[i] = float(1.0 / rho);
  };
  // Fluid: all partners, from the ranges of the last rebuild.
  if (!fluid_ranges_.covers(grid_.fluid_begin(), grid_.fluid_end()))
    throw std::logic_error("compute_density: the fluid range table is out of date");
  for_each_listed(
      fluid_ranges_, grid_.fluid_begin(), grid_.fluid_end(), [&](std::size_t i, RangeView cr) {
        double s[2];
        sum_pairs(pos, i, cr, h, term, s);
        const auto r = density_.finish(s, true);
        p_.proximity_ratio[i] = r.proximity_ratio;
        set(i, r.rho);
      });
  // Solids near fluid (the others' density enters nothing): the static solid part plus the
  // fluid partners.
  auto solid = [&](std::size_t i, RangeView cr) {
    double s[2];
    sum_pairs(pos, i, cr, h, term, s);
    p_.proximity_ratio[i] = 1.0f;
    set(i, density_.mass * (static_solid_sum_[i] + s[0]));
  };
  if (all_solids) {  // (output and set-up: every solid, searched)
    for_each_particle(p_, grid_, 0, n_solid, radius, Partners::fluid_only,
                      [](std::size_t) { return true; }, solid);
  } else {  // active solids, from the ranges of the last rebuild
    if (!active_solid_ranges_.covers(0, n_solid))
      throw std::logic_error("compute_density: the active-solid range table is out of date");
    for_each_listed(active_solid_ranges_, 0, n_solid, [&](std::size_t i, RangeView cr) {
      if (active[i]) solid(i, cr);
    });
  }
  halo_.update(p_, p_.rho, p_.p, p_over_rho2_, inv_rho_);
}

void Simulation::compute_accelerations() {
  if (!fluid_ranges_.covers(grid_.fluid_begin(), grid_.fluid_end()))
    throw std::logic_error("compute_accelerations: the fluid range table is out of date");
  const MomentumFields f{inv_rho_.data(), p_over_rho2_.data(), p_.vbx.data(), p_.vby.data(),
                         p_.vbz.data(), partner_strength_.data()};
  const Vec3 g = cfg_.g;
  const double h = cfg_.h;
  const PairPositions pos{xf_.data(), yf_.data(), zf_.data(), xf_.size()};
  for_each_listed(
      fluid_ranges_, grid_.fluid_begin(), grid_.fluid_end(), [&](std::size_t i, RangeView cr) {
        double a[3];
        sum_pairs_packed(pos, i, cr, h, momentum_.pair(i, f), a);
        p_.ax[i] = a[0] + g.x;
        p_.ay[i] = a[1] + g.y;
        p_.az[i] = a[2] + g.z;
      });
}

void Simulation::apply_wall_treatment() {
  if (!cfg_.wall_treatment) return;
  const Kind* kind = p_.kind.data();
  const float* phi = p_.proximity_ratio.data();
  std::vector<std::uint32_t> hits;
  for (std::size_t i = 0; i < p_.n_local; ++i)
    if (kind[i] == Kind::fluid && wall_.penetrated(phi[i])) hits.push_back(std::uint32_t(i));
  if (hits.empty()) return;
  // Normals first (from the unmodified positions), then the moves.
  std::vector<double> nrm(3 * hits.size());
  const double* rho = p_.rho.data();
  ParallelErrors errors;  // (the neighbour buffers may meet bad_alloc)
#pragma omp parallel
  {
    Neighbours nb;
#pragma omp for schedule(static)
    for (long k = 0; k < long(hits.size()); ++k) {
      errors.run([&] {
        nb.reserve(max_candidates(grid_));
        gather_neighbours(p_, grid_, hits[k], cfg_.h, Partners::fluid_only, nb);
        wall_.normal(nb, rho, &nrm[3 * k]);
      });
    }
  }
  errors.rethrow();
  double max_move = 0;
  for (std::size_t k = 0; k < hits.size(); ++k) {
    const std::size_t i = hits[k];
    const double d = wall_.push_distance(phi[i]);
    p_.x[i] += d * nrm[3 * k]; p_.y[i] += d * nrm[3 * k + 1]; p_.z[i] += d * nrm[3 * k + 2];
    double v[3] = {p_.vx[i], p_.vy[i], p_.vz[i]};
    wall_.new_velocity(v, &nrm[3 * k]);
    p_.vx[i] = v[0]; p_.vy[i] = v[1]; p_.vz[i] = v[2];
    max_move = std::max(max_move, d);
  }
  displacement_since_build_ += max_move;
  wall_corrections_ += hits.size();
}

// run.skin = "auto" (at a rebuild the displacement triggered): the skin whose half the
// fastest particle would cross in kAutoSkinTargetDrifts steps at the speed of the interval
// that just ended, rounded to the nearest of the levels cfg.skin, 0.1, 0.15, 0.2, 0.3 (each
// change of level sorts the solids into new cells, so there are few), and on several ranks
// no wider than the narrowest slab allows. It goes down only when 0.65 of the present skin
// would do (no back and forth between two levels). Computed from the displacement bound
// and the step count, which every thread count and rank sees alike, so the choice is
// deterministic. Why 5 steps and 0.3: docs/performance.md, "The skin".
double Simulation::auto_skin() const {
  const double per_drift = displacement_since_build_ / double(std::max<std::uint64_t>(1, drifts_since_build_));
  double widest = kAutoSkinMax;
  for (int a = 0; a < 3; ++a)  // (a periodic axis holds one image each way: the cut stays within it)
    if (cfg_.periodic[a]) widest = std::min(widest, (cfg_.hi[a] - cfg_.lo[a]) / (cfg_.h * (1.0 + 1e-9)) - 1.0);
  if (slabs_.split()) {
    double narrowest = std::numeric_limits<double>::infinity();
    for (std::size_t r = 0; r + 1 < slabs_.bounds.size(); ++r)
      narrowest = std::min(narrowest, slabs_.bounds[r + 1] - slabs_.bounds[r]);
    widest = std::min(widest, narrowest / (cfg_.h * (1.0 + 1e-9)) - 1.0);
  }
  const double want = 2.0 * kAutoSkinTargetDrifts * per_drift / cfg_.h;
  double level = cfg_.skin;  // the level nearest to want
  for (const double l : {0.1, 0.15, 0.2, kAutoSkinMax})
    if (l > cfg_.skin && l <= widest && std::abs(l - want) < std::abs(level - want)) level = l;
  if (level < skin_ && want > 0.65 * skin_) return skin_;
  return level;
}

// The cells for the skin now: a changed skin defines the grid anew (cells of the new cut),
// and what was summed or listed once in the solids' order is made again after the sort.
void Simulation::apply_skin() {
  largest_skin_ = std::max(largest_skin_, skin_);
  const double cut = cfg_.h * (1.0 + skin_);
  if (cut == grid_.cut) return;
  grid_.define(local_domain_, cut);
  static_solid_sum_.clear();
  richards_.reset_static_pairs();
}

// How far outside a closed side a particle counts as escaped: half the search radius of
// the case's skin (not the skin of the moment: where a particle is lost must not depend on it).
double Simulation::escape_margin() const { return 0.5 * cfg_.h * (1.0 + cfg_.skin); }

// Radius the pair loops search: h plus the largest displacement since the last rebuild (a
// partner's cell is where it was sorted), grown by a relative 1e-6 so that rounding in the
// cell geometry can never drop a partner at r just below h. At most grid.cut, because the
// rebuild rule keeps the displacement below half the skin.
double Simulation::search_radius() const {
  return std::min(grid_.cut, cfg_.h * (1.0 + 1e-6) + displacement_since_build_);
}

// The fluid's largest |a|^2 and smallest density over all ranks (local_only: this rank's),
// the density rho0 when there is no fluid: what the time-step limits take.
Simulation::FluidExtremes Simulation::fluid_extremes(bool local_only) const {
  FluidExtremes e{0.0, 1e300};
  for (std::size_t i = 0; i < p_.n_local; ++i) {
    if (p_.kind[i] != Kind::fluid) continue;
    e.a2_max = std::max(e.a2_max, p_.ax[i] * p_.ax[i] + p_.ay[i] * p_.ay[i] + p_.az[i] * p_.az[i]);
    e.rho_min = std::min(e.rho_min, p_.rho[i]);
  }
  if (!local_only) {
    e.a2_max = comm_.max(e.a2_max);
    e.rho_min = comm_.min(e.rho_min);
  }
  if (e.rho_min > 1e299) e.rho_min = cfg_.rho0;
  return e;
}

// Richards-only: its own bound, the last step ending at time.end; `origin` (when given) says
// which of these gave it.
double Simulation::richards_only_dt(const char** origin) const {
  const char* why = "the Richards bound (the porous materials' K_s, vg_alpha, vg_n and the heads; "
                    "physics.richards_dt_safety)";
  double dt = richards_.dt_bound();
  if (cfg_.t_end > time_ && cfg_.t_end - time_ < dt) {
    dt = cfg_.t_end - time_;
    why = "time.end (the last step ends there)";
  }
  // (and at the next point of a K_s or held-head schedule: the step, often minutes long,
  // would otherwise step over a change shorter than itself)
  if (const double to_point = next_schedule_point(time_) - time_; to_point < dt) {
    dt = to_point;
    why = "the next point of a K_s, held-head or matrix-source rate schedule";
  }
  // (and at the next snapshot time, as the runner counts them, so that a snapshot holds
  // the state at its time rather than a step of minutes later; not for snapshots closer
  // than a millionth of the step, which the runner writes at every step anyway)
  if (cfg_.snapshot_every > 0 && dt < 1e299) {
    const double every = cfg_.snapshot_every;
    const double next = (std::floor((time_ + 1e-12 * every) / every) + 1.0) * every;
    if (next - time_ < dt && next - time_ >= 1e-6 * dt) {
      dt = next - time_;
      why = "the next snapshot time (output.snapshot_every)";
    }
  }
  if (origin) *origin = dt < 1e299 ? why : "nothing: no exchange limits it (one step to time.end)";
  return dt < 1e299 ? dt : std::max(cfg_.t_end, 1.0);  // nothing limits it: one step
}

double Simulation::next_dt() const {
  if (cfg_.dt_fixed) return *cfg_.dt_fixed;
  if (!cfg_.navier_stokes) return richards_only_dt(nullptr);
  const FluidExtremes e = fluid_extremes();
  const double amax = e.a2_max, rho_min = e.rho_min;
  // Sub-cycled Richards (richards_every = N): its update spans N steps, so each is at most
  // a 1/N of its bound. "auto": the step may not take the time since the last update past
  // the bound (step() updates before another step of this size would; so this never
  // shortens a step below the last one's).
  const double richards_room = cfg_.richards_every == CaseConfig::kRichardsEveryAuto
                                   ? richards_.dt_bound() - richards_.pending()
                                   : richards_.dt_bound() / double(cfg_.richards_every);
  return std::min(limits_.dt(std::sqrt(amax), rho_min), richards_room);
}

// The first point after t (beyond its round-off) of a schedule the Richards part follows:
// a material's K_s(t), a held body's psi(t); 1e300 if none.
double Simulation::next_schedule_point(double t) const {
  const double after = t + 1e-12 * std::max(1.0, std::abs(t));
  double next = 1e300;
  auto scan = [&](const TimeSeries& s) {
    for (const auto& pt : s)
      if (pt.first > after) {
        next = std::min(next, pt.first);
        return;
      }
  };
  for (const auto& m : cfg_.materials) scan(m.K_s_schedule);
  for (const auto& b : cfg_.bodies) scan(b.water.psi_schedule);
  for (const auto& m : cfg_.matrix_sources) scan(m.rate_schedule);
  return next;
}

// Richards-only mode (physics.navier_stokes = false): nothing moves; the exchange, then the
// explicit update with the time step of the state the rates came from.
void Simulation::step_richards_only() {
  const auto start = std::chrono::steady_clock::now();
  if (rebuild_pending_) rebuild_neighbours();  // (a restart that rebuilds: another rank count, an older checkpoint)
  apply_time_dependent(time_);  // (K_s(t): the exchange is that of the step's start)
  if (xf_.size() != p_.size()) refresh_pair_positions();  // (after a restart)
  compute_richards_rates();
  dt_ = next_dt();
  apply_richards(dt_, time_);
  update_water_ghosts();
  time_ += dt_;
  ++step_;
  stage_seconds_.richards += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Simulation::step() {
  if (!cfg_.navier_stokes) return step_richards_only();
  const double dt = dt_;
  using Clock = std::chrono::steady_clock;
  auto mark = Clock::now();
  // Adds the seconds since the last call to one stage.
  auto lap = [&](double& stage) {
    const auto now = Clock::now();
    stage += std::chrono::duration<double>(now - mark).count();
    mark = now;
  };
  // Time-dependent values at t + dt, the time of this step's force pass (time_dependent.cpp).
  if (apply_time_dependent(time_ + dt)) refresh_partner_constants();
  const std::size_t n = p_.n_local;
  // Modified velocity Verlet (spec §3): half kick, extrapolated velocity, drift.
  auto advance = [this, dt](std::size_t i) {
    const double hx = p_.vx[i] + 0.5 * dt * p_.ax[i];
    const double hy = p_.vy[i] + 0.5 * dt * p_.ay[i];
    const double hz = p_.vz[i] + 0.5 * dt * p_.az[i];
    p_.vbx[i] = float(p_.vx[i] + dt * p_.ax[i]);
    p_.vby[i] = float(p_.vy[i] + dt * p_.ay[i]);
    p_.vbz[i] = float(p_.vz[i] + dt * p_.az[i]);
    p_.vx[i] = hx; p_.vy[i] = hy; p_.vz[i] = hz;
    p_.x[i] += dt * hx; p_.y[i] += dt * hy; p_.z[i] += dt * hz;
  };
  bool rebuild = rebuild_pending_;
  if (rebuild_pending_) {
    // Particles were inserted at the end of the last step: the arrays are not sorted, the
    // rebuild below sorts them.
    const Kind* kind = p_.kind.data();
#pragma omp parallel for schedule(static)
    for (long li = 0; li < long(n); ++li)
      if (kind[li] == Kind::fluid) advance(std::size_t(li));
  } else {
    // Fluid locals are [first, fluid_end) between rebuilds. The displacement bound D is the
    // largest distance of any fluid particle from where the last rebuild put it (LAMMPS's
    // "check yes"): exact, where a sum of each step's largest displacement grows with every
    // step's fastest particle even when those differ.
    const std::size_t first = grid_.fluid_begin(), last = grid_.fluid_end();
    if (last != n || built_positions_.size() != 3 * (last - first))
      throw std::logic_error("step: fluid segment or positions of the last rebuild out of date");
    const double* built = built_positions_.data();
    double max_disp2 = 0;
#pragma omp parallel for schedule(static) reduction(max : max_disp2)
    for (long li = long(first); li < long(last); ++li) {
      const std::size_t i = std::size_t(li);
      advance(i);
      const double* q = built + 3 * (i - first);
      const double dx = p_.x[i] - q[0], dy = p_.y[i] - q[1], dz = p_.z[i] - q[2];
      max_disp2 = std::max(max_disp2, dx * dx + dy * dy + dz * dz);
    }
    displacement_since_build_ = std::sqrt(comm_.max(max_disp2));  // (every rank rebuilds together)
    // Two particles approach each other by at most twice the largest displacement.
    rebuild = 2.0 * displacement_since_build_ > skin_ * cfg_.h;
  }
  ++drifts_since_build_;
  lap(stage_seconds_.other);
  // run.skin = "auto": a rebuild the displacement triggered sets the skin for the next
  // interval (one after insertions says nothing about the flow's speed).
  if (rebuild && !rebuild_pending_ && cfg_.skin_auto) skin_ = auto_skin();
  if (rebuild && !cfg_.skin_auto) skin_ = cfg_.skin;  // (a restart of an "auto" run with a fixed skin)
  if (rebuild)
    rebuild_neighbours();
  else
    halo_.update_positions(p_);
  halo_.update(p_, p_.vbx, p_.vby, p_.vbz);
  lap(stage_seconds_.neighbours);
  compute_density();
  lap(stage_seconds_.density);
  compute_accelerations();
  lap(stage_seconds_.forces);
  // Richards stage (spec §4): exchange at the new positions (those of the pair loops, before
  // the wall push), explicit update over dt; with physics.richards_every = N every N-th
  // step, over the time of those N steps; with "auto" when one more step of this size would
  // take that time past the bound, or past kRichardsAutoMaxSteps steps (the fluid-porous
  // contacts are those of the update step: between updates the fluid moves, and a dry
  // matrix's bound alone would let a falling droplet land unseen for thousands of steps).
  bool richards_update = false;
  if (richards_.active()) {
    richards_.add_pending(dt);
    if (cfg_.richards_every == CaseConfig::kRichardsEveryAuto) {
      const double t = richards_.pending() + dt;
      richards_update = t > richards_.dt_bound() || t > double(kRichardsAutoMaxSteps) * dt;
    } else {
      richards_update = (step_ + 1) % cfg_.richards_every == 0;
    }
    if (richards_update) {
      compute_richards_rates();
      // (the update spans the steps since the last one, which end at this step's end)
      const double span = richards_.take_pending();
      apply_richards(span, time_ + dt - span);
      update_water_ghosts();
    }
    lap(stage_seconds_.richards);
  }

  // (A rebuild above may have reordered the arrays, and on several ranks changed the
  // number of locals: take the pointer and the count afresh.)
  const Kind* kind_now = p_.kind.data();
  const std::size_t n_now = p_.n_local;
#pragma omp parallel for schedule(static)
  for (long li = 0; li < long(n_now); ++li) {
    const std::size_t i = std::size_t(li);
    if (kind_now[i] != Kind::fluid) continue;
    p_.vx[i] += 0.5 * dt * p_.ax[i];
    p_.vy[i] += 0.5 * dt * p_.ay[i];
    p_.vz[i] += 0.5 * dt * p_.az[i];
  }
  apply_wall_treatment();
  if (time_ < cfg_.damping.until && cfg_.damping.rate > 0) {
    const double f = std::exp(-cfg_.damping.rate * dt);
    for (std::size_t i = 0; i < n_now; ++i) { p_.vx[i] *= f; p_.vy[i] *= f; p_.vz[i] *= f; }
  }
  // Inlet buffers: their particles are where the buffer is at t + dt, whatever the forces
  // did to them (inflow_outflow.hpp).
  flows_.drive(p_, time_ + dt);
  // Desaturated fluid particles (Richards stage above): refilled from the pool or removed.
  // (Only water contents the stage changed this step can have fallen below the threshold.)
  if (richards_update) {
    lap(stage_seconds_.other);  // (the kick, wall treatment and damping above)
    const std::vector<std::uint32_t> gone = richards_.redistribute(p_, comm_);
    if (comm_.parallel()) {
      // (their copies on the neighbouring ranks go at the rebuild the next step makes)
      if (comm_.any(!gone.empty())) {
        p_.remove_locals(gone);
        halo_.clear();
        rebuild_pending_ = true;
      }
    } else if (!gone.empty()) {
      remove_fluid(gone);  // (their water stays in the carried pool)
    }
    lap(stage_seconds_.richards);
  }
  time_ += dt;
  ++step_;
  apply_inflow_outflow();
  lap(stage_seconds_.flows);
  dt_ = next_dt();
  lap(stage_seconds_.other);
}

// End of a step: sinks and escape removal take fluid particles out, sources append new ones
// (inflow_outflow.hpp); the neighbour structure is then rebuilt for the changed arrays, at
// the next step's drift.
// Inserted particles start at rho0 with the source's velocity and a(t) = g (their first half
// kick sees gravity alone; the next force pass gives them their real acceleration).
void Simulation::apply_inflow_outflow() {
  if (!flows_.active()) return;
  halo_.update_positions(p_);  // images where their sources are now (the wall push moved some)
  if (comm_.parallel()) return apply_inflow_outflow_parallel();
  const InflowOutflow::Plan plan = flows_.plan(p_, domain_, time_, escape_margin(), next_id_);
  if (plan.empty()) return;
  richards_.note_removed(p_, plan.removed);  // their water leaves the balance
  if (plan.inserted.empty()) {  // removals only: no rebuild needed
    remove_fluid(plan.removed);
    return;
  }
  p_.remove_locals(plan.removed);  // (drops the ghosts)
  for (const auto& np : plan.inserted) {
    const std::size_t i =
        p_.add(Kind::fluid, np.r.x, np.r.y, np.r.z, 0, np.v.x, np.v.y, np.v.z);
    p_.id[i] = next_id_++;
    p_.rho[i] = cfg_.rho0;
    p_.ax[i] = cfg_.g.x; p_.ay[i] = cfg_.g.y; p_.az[i] = cfg_.g.z;
  }
  // The neighbour structure is rebuilt at the next step's drift, where a rebuild for the
  // displacement would often fall anyway (one rebuild instead of two); nothing reads it
  // in between.
  rebuild_pending_ = true;
}

// Several ranks: every rank draws the sources' sites from the same particles (those near the
// sources, gathered from all ranks), so all draw the same sites and ids and keep the
// bookkeeping of the sources alike; each inserts the new particles in its own slab. Sinks
// and escape remove each rank's own particles (their counts are summed for output). Any
// change rebuilds at the next step on every rank: a removed particle's copies on the
// neighbouring ranks must go too.
void Simulation::apply_inflow_outflow_parallel() {
  const Particles near = cfg_.inflows.empty() ? Particles{} : gather_near_sources();
  const InflowOutflow::Plan plan = flows_.plan(near, p_, domain_, time_, escape_margin(), next_id_);
  const bool inserted = !plan.inserted.empty();  // (the same on every rank)
  if (!comm_.any(inserted || !plan.removed.empty())) return;
  richards_.note_removed(p_, plan.removed);
  p_.remove_locals(plan.removed);  // (drops the ghosts)
  halo_.clear();
  for (std::size_t k = 0; k < plan.inserted.size(); ++k) {
    const auto& np = plan.inserted[k];
    if (slabs_.owner(domain_.wrap(slabs_.axis, np.r[slabs_.axis])) != comm_.rank()) continue;
    const std::size_t i = p_.add(Kind::fluid, np.r.x, np.r.y, np.r.z, 0, np.v.x, np.v.y, np.v.z);
    p_.id[i] = next_id_ + k;
    p_.rho[i] = cfg_.rho0;
    p_.ax[i] = cfg_.g.x; p_.ay[i] = cfg_.g.y; p_.az[i] = cfg_.g.z;
  }
  next_id_ += plan.inserted.size();
  rebuild_pending_ = true;
}

// The Richards stage's rates, the time-step bound of all ranks.
void Simulation::compute_richards_rates() {
  if (richards_.has_drainage()) {
    richards_.set_drainage_heads(p_, grid_);
    update_water_ghosts();
  }
  const RichardsCoupling::Tables tables{&fluid_ranges_, &active_solid_ranges_};
  richards_.compute_rates(p_, grid_, {xf_.data(), yf_.data(), zf_.data(), xf_.size()}, &tables);
  if (comm_.parallel()) richards_.reduce_dt_bound(comm_);
}

// Applies Richards time t with the rates just computed. A t beyond those rates' bound (the
// state changed since the steps were chosen: a sub-cycled stage whose droplet landed, a
// fixed time.dt) is split into equal pieces within it, each with rates made afresh, so the
// explicit update stays monotone and the fluid's water content does not go below zero
// (undivided, such an update made water and hid it in the carried remainder). At most
// kMaxPieces pieces. A t within the bound is one update, as before.
void Simulation::apply_richards(double t, double start) {
  constexpr double kMaxPieces = kRichardsMaxPieces;
  for (double used = 0;;) {
    const double bound = richards_.dt_bound();
    const double n = t > bound ? std::min(std::ceil(t / bound), kMaxPieces - used) : 1.0;
    const double piece = n > 1 ? t / n : t;
    richards_.apply(p_, piece, start);
    ++used;
    t -= piece;
    start += piece;
    if (n <= 1 || !(t > 0)) return;
    update_water_ghosts();
    compute_richards_rates();
  }
}

bool Simulation::held_heads_touch_matrix() const {
  const std::size_t n_solid = grid_.solid_end();
  bool held = false;
  for (std::size_t i = 0; i < n_solid && !held; ++i) held = p_.head_fixed[i] != 0;
  if (!comm_.max(std::uint64_t(held))) return true;
  auto porous = [&](std::size_t j) {
    return p_.kind[j] == Kind::solid && cfg_.materials[p_.material[j]].porous;
  };
  // (every ghost carries its source's hold: core/halo.cpp)
  auto free_matrix = [&](std::size_t j) { return porous(j) && p_.head_fixed[j] == 0; };
  const double h2 = cfg_.h * cfg_.h;
  std::atomic<bool> touches{false};
  for_each_particle(
      p_, grid_, 0, n_solid, cfg_.h, Partners::solid_only,
      [&](std::size_t i) { return p_.head_fixed[i] != 0 && !touches.load(std::memory_order_relaxed); },
      [&](std::size_t i, const CandidateRanges& cr) {
        for (int r = 0; r < cr.n; ++r)
          for (std::uint32_t j = cr.begin[r]; j < cr.end[r]; ++j) {
            const double dx = p_.x[j] - p_.x[i], dy = p_.y[j] - p_.y[i], dz = p_.z[j] - p_.z[i];
            if (dx * dx + dy * dy + dz * dz < h2 && free_matrix(j)) {
              touches.store(true, std::memory_order_relaxed);
              return;
            }
          }
      });
  return comm_.max(std::uint64_t(touches.load())) != 0;
}

// The axis gravity runs along (0, 1, 2), or -1 (no gravity, or gravity off the axes).
static int gravity_axis(const CaseConfig& c) {
  const double g = std::sqrt(c.g.x * c.g.x + c.g.y * c.g.y + c.g.z * c.g.z);
  for (int a = 0; a < 3; ++a)
    if (g > 0 && std::abs(c.g[a]) == g) return a;
  return -1;
}

double matrix_source_area(const CaseConfig& c, const MatrixSourceSpec& m) {
  const int axis = gravity_axis(c);
  if (axis < 0) return 0.0;
  double area = 1;
  for (int a = 0; a < 3; ++a)
    if (a != axis) area *= std::max(0.0, std::min(m.hi[a], c.hi[a]) - std::max(m.lo[a], c.lo[a]));
  return area;
}

std::vector<std::string> Simulation::matrix_source_warnings() const {
  std::vector<std::string> out;
  const int axis = gravity_axis(cfg_);
  const std::size_t nm = cfg_.materials.size();
  const std::vector<double>& by_material = richards_.source_material_counts();
  const std::vector<double>& held = richards_.source_held_counts();
  for (std::size_t k = 0; k < cfg_.matrix_sources.size() && k < held.size(); ++k)
    if (held[k] > 0) {
      const MatrixSourceSpec& m = cfg_.matrix_sources[k];
      out.push_back(fmt::format(
          "{}:{}: [[matrix_source]] '{}': its box holds {:.0f} held porous particles (a fixed_head or free_drainage "
          "body), which get none of its rate: its {:.0f} free porous particles share all of it (to spread it over the "
          "box's free matrix only, end the box where the held body begins)",
          cfg_.file, m.source_line, m.name, held[k], richards_.source_counts()[k]));
    }
  if (axis < 0 || by_material.size() != cfg_.matrix_sources.size() * nm) return out;
  for (std::size_t k = 0; k < cfg_.matrix_sources.size(); ++k) {
    const MatrixSourceSpec& m = cfg_.matrix_sources[k];
    double rate = m.rate;
    for (const auto& pt : m.rate_schedule) rate = std::max(rate, pt.second);
    const double area = matrix_source_area(cfg_, m);
    if (!(rate > 0) || !(area > 0)) continue;
    const double q = rate / area;
    // (the tightest material among the box's particles: the water given to its particles
    // must pass through it)
    const SolidMaterial* tight = nullptr;
    double k_tight = 0;
    for (std::size_t j = 0; j < nm; ++j) {
      if (!(by_material[k * nm + j] > 0)) continue;
      const SolidMaterial& mat = cfg_.materials[j];
      double k_s = mat.K_s[axis];
      for (const auto& pt : mat.K_s_schedule) k_s = std::max(k_s, pt.second);
      if (!tight || k_s < k_tight) tight = &mat, k_tight = k_s;
    }
    if (!tight || !(q > k_tight)) continue;
    out.push_back(fmt::format(
        "{}:{}: [[matrix_source]] '{}': its largest rate, {:g} m^3/s over the box's {:g} m^2 across gravity, is a flux "
        "of {:g} m/s ({:.4g} mm/h), above the K_s of '{}' ({:g} m/s, {:.4g} mm/h), a porous material of the box's "
        "particles: it cannot carry that away, so they saturate and their head rises above 0 (the model has no "
        "ponding or runoff: all the water enters), and the Richards step falls towards the saturated one (check's "
        "'time step of the matrix saturated throughout'); rate is in m^3/s, the flux times the area it falls on",
        cfg_.file, m.source_line, m.name, rate, area, q, q * 3.6e6, tight->name, k_tight, k_tight * 3.6e6));
  }
  return out;
}

std::vector<std::string> Simulation::drainage_warnings() const {
  std::vector<const BodySpec*> drains;  // (by held group)
  for (const BodySpec& b : cfg_.bodies)
    if (b.water.free_drainage && b.water.held_group >= 0) {
      if (drains.size() <= std::size_t(b.water.held_group)) drains.resize(std::size_t(b.water.held_group) + 1, nullptr);
      drains[std::size_t(b.water.held_group)] = &b;
    }
  if (drains.empty()) return {};
  const std::size_t n_solid = grid_.solid_end(), groups = drains.size();
  auto group_of = [&](std::size_t i) -> long {
    const std::size_t g = p_.head_fixed[i];
    return g >= 2 && g - 2 < groups && drains[g - 2] ? long(g - 2) : -1;
  };
  auto free_matrix = [&](std::size_t j) {
    return p_.kind[j] == Kind::solid && cfg_.materials[p_.material[j]].porous && p_.head_fixed[j] == 0;
  };
  std::vector<std::uint8_t> touches(n_solid, 0);
  const double h2 = cfg_.h * cfg_.h;
  for_each_particle(p_, grid_, 0, n_solid, cfg_.h, Partners::solid_only,
                    [&](std::size_t i) { return group_of(i) >= 0; },
                    [&](std::size_t i, const CandidateRanges& cr) {
                      for (int r = 0; r < cr.n; ++r)
                        for (std::uint32_t j = cr.begin[r]; j < cr.end[r]; ++j) {
                          const double dx = p_.x[j] - p_.x[i], dy = p_.y[j] - p_.y[i], dz = p_.z[j] - p_.z[i];
                          if (dx * dx + dy * dy + dz * dz < h2 && free_matrix(j)) {
                            touches[i] = 1;
                            return;
                          }
                        }
                    });
  std::vector<double> count(2 * groups, 0.0);  // per group: particles, those with free matrix within h
  for (std::size_t i = 0; i < n_solid && i < p_.n_local; ++i)
    if (const long g = group_of(i); g >= 0) {
      count[2 * std::size_t(g)] += 1;
      count[2 * std::size_t(g) + 1] += touches[i];
    }
  if (comm_.parallel()) count = comm_.sum(count);
  std::vector<std::string> out;
  for (std::size_t g = 0; g < groups; ++g) {
    if (!drains[g] || count[2 * g] == 0) continue;
    const BodySpec& b = *drains[g];
    const double n = count[2 * g], near = count[2 * g + 1];
    if (near == 0)
      out.push_back(fmt::format("{}: body '{}' (line {}, free_drainage): none of its {:.0f} particles has a free porous "
                                "particle within h = {:g} m: it drains nothing (a gap between it and the matrix?)",
                                cfg_.file, b.name, b.source_line, n, cfg_.h));
    else if (near == n)
      out.push_back(fmt::format("{}: body '{}' (line {}, free_drainage): every one of its {:.0f} particles has free "
                                "matrix within h = {:g} m, so it is thinner than h: its heads then follow from too "
                                "few layers and the flux into it is off the unit gradient's (docs/case-format.md, "
                                "free_drainage); make it at least h thick",
                                cfg_.file, b.name, b.source_line, n, cfg_.h));
  }
  return out;
}

std::string Simulation::held_heads_warning() const {
  if (cfg_.navier_stokes || held_heads_touch_matrix()) return "";
  // (the bodies by their key: "fixed_head: 'a' (line 3), free_drainage: 'b' (line 9)")
  std::string names;
  for (const char* key : {"fixed_head", "free_drainage"}) {
    std::string of_key;
    for (const BodySpec& b : cfg_.bodies)
      if (key == std::string("fixed_head") ? b.water.fixed_head : b.water.free_drainage)
        of_key += fmt::format("{}'{}' (line {})", of_key.empty() ? "" : ", ", b.name, b.source_line);
    if (!of_key.empty()) names += fmt::format("{}{}: {}", names.empty() ? "" : "; ", key, of_key);
  }
  return fmt::format("{}: no held-head particle ({}) has a free porous particle within h = {:g} m: "
                     "they hold their head and exchange no water (a gap between the held body and the matrix?)",
                     cfg_.file, names, cfg_.h);
}

// Several ranks: the remote ghosts' water (storage and head) after the locals' changed.
void Simulation::update_water_ghosts() {
  if (!comm_.parallel()) return;
  halo_.update(p_, p_.theta, p_.psi);
}

// Several ranks: every rank's local particles (and their periodic images) within reach of
// the sources (InflowOutflow::sources_reach), positions and kinds, in rank order, on every
// rank: the points one process's particles and ghosts give there.
Particles Simulation::gather_near_sources() const {
  const auto boxes = flows_.sources_reach();
  auto inside = [&boxes](const Vec3& r) {
    for (const auto& [lo, hi] : boxes)
      if (r.x >= lo.x && r.x <= hi.x && r.y >= lo.y && r.y <= hi.y && r.z >= lo.z && r.z <= hi.z) return true;
    return false;
  };
  // Particle i and its images across the periodic faces (shifts -1, 0, +1 on periodic axes
  // only, z outermost) that lie inside a box, in that order.
  const int lo_shift[3] = {domain_.periodic[0] ? -1 : 0, domain_.periodic[1] ? -1 : 0, domain_.periodic[2] ? -1 : 0};
  auto add_near = [&](std::size_t i, Particles& out) {
    for (int sz = lo_shift[2]; sz <= -lo_shift[2]; ++sz)
      for (int sy = lo_shift[1]; sy <= -lo_shift[1]; ++sy)
        for (int sx = lo_shift[0]; sx <= -lo_shift[0]; ++sx) {
          const Vec3 r{p_.x[i] + sx * domain_.length(0), p_.y[i] + sy * domain_.length(1),
                       p_.z[i] + sz * domain_.length(2)};
          if (inside(r)) out.add(p_.kind[i], r.x, r.y, r.z);
        }
  };
  // The locals in index order: the solids lead them once sorted, and they never move, so
  // their part is found once per placement of the solids (and set of boxes); the fluid's
  // every time.
  const std::size_t n_solid = grid_.solids_sorted ? grid_.solid_end() : 0;
  auto same_boxes = [&] {
    if (near_solids_.boxes.size() != boxes.size()) return false;
    for (std::size_t k = 0; k < boxes.size(); ++k)
      for (int a = 0; a < 3; ++a)
        if (near_solids_.boxes[k].first[a] != boxes[k].first[a] || near_solids_.boxes[k].second[a] != boxes[k].second[a])
          return false;
    return true;
  };
  if (near_solids_.generation != grid_.solid_generation || near_solids_.count != n_solid || !same_boxes()) {
    near_solids_.found = Particles{};
    for (std::size_t i = 0; i < n_solid; ++i) add_near(i, near_solids_.found);
    near_solids_.boxes = boxes;
    near_solids_.generation = grid_.solid_generation;
    near_solids_.count = n_solid;
  }
  Particles mine = near_solids_.found;
  for (std::size_t i = n_solid; i < p_.n_local; ++i) add_near(i, mine);
  std::vector<std::uint32_t> all(mine.n_local);
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = std::uint32_t(k);
  // The ranks' parts, each after its length, in one message from the root to all.
  std::string framed;
  for (const auto& part : comm_.gather(mine.pack(all))) {
    const std::uint64_t n = part.size();
    framed.append(reinterpret_cast<const char*>(&n), sizeof n);
    framed += part;
  }
  framed = comm_.broadcast(framed);
  Particles near;
  for (std::size_t pos = 0; pos < framed.size();) {
    std::uint64_t n;
    std::memcpy(&n, framed.data() + pos, sizeof n);
    pos += sizeof n;
    near.append_packed(framed.substr(pos, n));
    pos += n;
  }
  return near;
}

const InflowOutflow& Simulation::flows() const {
  if (!comm_.parallel()) return flows_;
  flows_summary_ = flows_;
  std::vector<std::uint64_t> c = flows_.removal_counts();
  for (auto& v : c) v = comm_.sum(v);
  flows_summary_.set_removal_counts(c);
  return flows_summary_;
}

bool Simulation::out_of_fluid(double until) const {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < p_.n_local; ++i) n += p_.kind[i] == Kind::fluid;
  // (the sources' state is the same on every rank)
  return comm_.sum(n) == 0 && !flows_.will_inject(time_, until);
}

// Remove fluid particles (strictly increasing local indices) between rebuilds: the cells
// stay those of the last rebuild and every index structure drops the removed particles and
// their ghosts (cell starts, ghost sources, range tables, marks), so the neighbour structure
// is what a rebuild at the same moment with the old cells would give, and the displacement
// bound D goes on. Removal alone then costs O(N) copies but no search; a restart from a
// checkpoint written after it finds the same ranges (engine_state).
void Simulation::remove_fluid(const std::vector<std::uint32_t>& gone) {
  if (gone.empty()) return;
  const std::size_t n_old = p_.n_local, size_old = p_.size();
  std::vector<std::uint8_t> dead(size_old, 0);
  for (const std::uint32_t i : gone) {
    if (i >= n_old || p_.kind[i] != Kind::fluid)
      throw std::logic_error("remove_fluid: not a local fluid particle");
    dead[i] = 1;
  }
  for (std::size_t k = 0; k < p_.ghost_source.size(); ++k)
    if (dead[p_.ghost_source[k]]) dead[n_old + k] = 1;
  std::vector<std::uint32_t> new_index(size_old + 1, 0);
  for (std::size_t x = 0; x < size_old; ++x) new_index[x + 1] = new_index[x] + (dead[x] ? 0 : 1);
  // Surviving ghosts, their sources renumbered.
  std::vector<std::uint32_t> sources;
  std::vector<double> shifts[3];
  for (std::size_t k = 0; k < p_.ghost_source.size(); ++k) {
    if (dead[n_old + k]) continue;
    sources.push_back(new_index[p_.ghost_source[k]]);
    for (int a = 0; a < 3; ++a) shifts[a].push_back(halo_.shift(a)[k]);
  }
  std::vector<std::uint8_t> active(new_index[size_old], 0);  // (the new size)
  for (std::size_t x = 0; x < size_old; ++x)
    if (!dead[x]) active[new_index[x]] = solid_active_[x];
  // Fluid positions of the last rebuild, by fluid local.
  const std::size_t first = grid_.fluid_begin();
  std::size_t out = 0;
  for (std::size_t i = first; i < grid_.fluid_end(); ++i) {
    if (dead[i]) continue;
    for (int a = 0; a < 3; ++a) built_positions_[3 * out + a] = built_positions_[3 * (i - first) + a];
    ++out;
  }
  built_positions_.resize(3 * out);
  fluid_ranges_.drop(new_index, dead);
  active_solid_ranges_.drop(new_index, dead);
  richards_.drop_removed(dead);
  for (auto* starts : {&grid_.fluid_start, &grid_.solid_start, &grid_.ghost_fluid_start,
                       &grid_.ghost_solid_start})
    for (auto& c : *starts) c = new_index[c];
  p_.remove_locals(gone);  // (drops the ghosts)
  halo_.restore(p_, sources, shifts);
  solid_active_ = std::move(active);
  p_over_rho2_.assign(p_.size(), 0.0f);
  refresh_partner_constants();
  ++removals_without_rebuild_;
}

void Simulation::count_totals() {
  // (doubles: counts are exact up to 2^53)
  const std::vector<double> n = comm_.sum(std::vector<double>{double(p_.n_local), double(p_.count(Kind::fluid))});
  total_particles_ = std::size_t(n[0]);
  total_fluid_ = std::size_t(n[1]);
}

std::size_t Simulation::memory_bytes() const {
  return p_.bytes_allocated() +
         (p_over_rho2_.capacity() + inv_rho_.capacity() + xf_.capacity() + yf_.capacity() + zf_.capacity()) * sizeof(float) +
         (fluid_flag_.capacity() + partner_strength_.capacity()) * sizeof(float) +
         // (the grid at its peak per cell, CellGrid::kBytesPerCell, not only the starts kept)
         std::max<std::size_t>((grid_.fluid_start.capacity() + grid_.solid_start.capacity() + grid_.ghost_fluid_start.capacity() + grid_.ghost_solid_start.capacity()) * 4,
                               std::size_t(double(grid_.n_cells()) * CellGrid::kBytesPerCell)) +
         static_solid_sum_.capacity() * sizeof(double) +
         fluid_ranges_.bytes() + active_solid_ranges_.bytes() +
         built_positions_.capacity() * sizeof(double) +
         3 * sizeof(double) * p_.n_ghost() + richards_.memory_bytes();
}

Diagnostics Simulation::diagnostics() const {
  Diagnostics d;
  for (std::size_t i = 0; i < p_.n_local; ++i) {
    if (p_.kind[i] != Kind::fluid) { ++d.n_solid; continue; }
    ++d.n_fluid;
    const double v2 = p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
    d.kinetic_energy += 0.5 * mass_ * v2;
    d.max_speed = std::max(d.max_speed, std::sqrt(v2));
    d.max_density_deviation =
        std::max(d.max_density_deviation, std::abs(p_.rho[i] - cfg_.rho0) / cfg_.rho0);
    d.total_mass += mass_;
    d.momentum[0] += mass_ * p_.vx[i];
    d.momentum[1] += mass_ * p_.vy[i];
    d.momentum[2] += mass_ * p_.vz[i];
  }
  if (!comm_.parallel()) return d;
  const std::vector<double> s = comm_.sum(std::vector<double>{
      double(d.n_fluid), double(d.n_solid), d.kinetic_energy, d.total_mass, d.momentum[0],
      d.momentum[1], d.momentum[2]});
  d.n_fluid = std::size_t(s[0]); d.n_solid = std::size_t(s[1]);
  d.kinetic_energy = s[2]; d.total_mass = s[3];
  d.momentum[0] = s[4]; d.momentum[1] = s[5]; d.momentum[2] = s[6];
  d.max_speed = comm_.max(d.max_speed);
  d.max_density_deviation = comm_.max(d.max_density_deviation);
  return d;
}

WaterBalance Simulation::water_balance() const {
  WaterBalance b = richards_.balance(p_);
  b.injected = double(flows_.n_created()) * richards_.volume();  // (buffers included)
  if (!comm_.parallel()) return b;
  // Every term but the injected water and the carried remainder (both alike on every rank)
  // adds over the ranks (the accumulators a restart restores live on the root).
  const std::vector<double> s = comm_.sum(std::vector<double>{
      b.fluid, b.matrix, b.boundary_in, b.removed, b.initial, b.water - b.remainder});
  b.fluid = s[0]; b.matrix = s[1]; b.boundary_in = s[2];
  b.removed = s[3]; b.initial = s[4]; b.water = s[5] + b.remainder;
  if (!b.boundary_in_by_body.empty()) b.boundary_in_by_body = comm_.sum(b.boundary_in_by_body);
  // (what the sources requested is the same on every rank; what they gave, each rank's part)
  if (!b.source_in_by_source.empty()) {
    b.source_in_by_source = comm_.sum(b.source_in_by_source);
    b.source_in = 0;
    for (const double v : b.source_in_by_source) b.source_in += v;
  }
  return b;
}

Health Simulation::check_health() const {
  Health h = check_health_here();
  if (!comm_.parallel() || !comm_.any(!h.ok)) return h;
  // The reason of the first rank that failed, on every rank.
  const std::vector<std::string> reasons = comm_.gather(h.ok ? std::string() : h.reason);
  std::string first;
  for (std::size_t r = 0; r < reasons.size() && first.empty(); ++r)
    if (!reasons[r].empty()) first = fmt::format("{} (rank {})", reasons[r], r);
  return {false, comm_.broadcast(first)};
}

// Which of the three Navier-Stokes limits gave the step (this rank's particles), with the
// keys that set it: the force limit comes from the accelerations, and so from whatever makes
// them (a pressure floor far above the EOS's pressures, say), not from c or mu.
std::string Simulation::navier_stokes_limit() const {
  const FluidExtremes e = fluid_extremes(/*local_only=*/true);
  const double amax = e.a2_max, rho_min = e.rho_min;
  const double acoustic = limits_.acoustic(), force = limits_.force(std::sqrt(amax)),
               viscous = limits_.viscous(rho_min);
  if (!(std::isfinite(acoustic) || std::isfinite(force) || std::isfinite(viscous)) ||
      std::isnan(acoustic + force + viscous))
    return "the Navier-Stokes limits (particles.h or h_factor, fluid.c and mu, the accelerations: "
           "gravity.g, the pressures (fluid.c, gamma, pressure_floor, particles.rho0) and the pairwise "
           "forces (fluid.s_ff, the materials' s_sf); time.dt_safety)";
  if (acoustic <= force && acoustic <= viscous)
    return "the acoustic limit 0.25 (h/3)/c of the Navier-Stokes step (particles.h or h_factor, fluid.c; "
           "time.dt_safety)";
  if (viscous <= force)
    return "the viscous limit rho h^2/(9 mu) of the Navier-Stokes step (particles.h or h_factor, fluid.mu, "
           "the density; time.dt_safety)";
  return fmt::format("the force limit 0.25 sqrt((h/3)/|a|) of the Navier-Stokes step, at an acceleration of "
                     "{:.3g} m/s^2 (what makes the accelerations: gravity.g, the pressures of fluid.c, gamma, "
                     "pressure_floor and particles.rho0, the pairwise forces fluid.s_ff and the materials' "
                     "s_sf, particles.h or h_factor; time.dt_safety)",
                     std::sqrt(amax));
}

std::string Simulation::time_step_origin() const {
  if (cfg_.dt_fixed) return "time.dt (fixed)";
  if (!cfg_.navier_stokes) {
    const char* origin = nullptr;
    richards_only_dt(&origin);
    return origin;
  }
  if (richards_.active()) {
    // (as next_dt takes it: the room the Richards update leaves against the three limits)
    const FluidExtremes e = fluid_extremes(/*local_only=*/true);
    const double room = cfg_.richards_every == CaseConfig::kRichardsEveryAuto
                            ? richards_.dt_bound() - richards_.pending()
                            : richards_.dt_bound() / double(cfg_.richards_every);
    if (room < limits_.dt(std::sqrt(e.a2_max), e.rho_min))
      return cfg_.richards_every == CaseConfig::kRichardsEveryAuto
                 ? "the Richards bound of the coupled run (the porous materials' K_s, vg_alpha, vg_n and the "
                   "heads; physics.richards_dt_safety)"
                 : "the Richards bound divided by physics.richards_every (the porous materials' K_s, vg_alpha, vg_n "
                   "and the heads; physics.richards_dt_safety)";
  }
  return navier_stokes_limit();
}

std::string Simulation::time_step_problem() const {
  const double dt = dt_;
  // (a step merely short makes a long run, which check's estimate and the progress line
  // show; these make none at all)
  const bool tiny = !(std::isfinite(dt) && dt >= std::numeric_limits<double>::min()) || time_ + dt == time_;
  // (more than 1e13 steps to time.end: no machine gets there; at t = 0 any positive step
  // advances the time, so this is what catches a step of 1e-300 s there)
  const double steps_left = cfg_.t_end > time_ ? (cfg_.t_end - time_) / dt : 0.0;
  const bool endless = !cfg_.max_steps && steps_left > 1e13;
  if (!tiny && !endless) return {};
  const std::string what =
      cfg_.dt_fixed ? "time.dt"
      : !cfg_.navier_stokes
          ? "the Richards bound (the porous materials' K_s, vg_alpha, vg_n and the heads; "
            "physics.richards_dt_safety)"
          : richards_.active() && richards_.dt_bound() < limits_.dt(0.0, cfg_.rho0)
              ? "the Richards bound of the coupled run (the porous materials' K_s, vg_alpha, vg_n "
                "and the heads; physics.richards_dt_safety)"
              : navier_stokes_limit();
  if (!tiny)
    return fmt::format("the time step is {:.6g} s at t = {:.6g} s: {:.3g} steps to time.end = {:.6g} s, "
                       "more than any run can take; it comes from {}", dt, time_, steps_left, cfg_.t_end, what);
  return fmt::format("the time step is {:.6g} s at t = {:.6g} s: too small for the time to "
                     "advance; it comes from {}", dt, time_, what);
}

std::string Simulation::step_advice() const {
  return cfg_.dt_fixed ? fmt::format("reduce the time step (time.dt = {:.6g} s is fixed)", *cfg_.dt_fixed)
                       : std::string("reduce the time step (time.dt_safety)");
}

Health Simulation::check_health_here() const {
  if (lost_particle_) return {false, "lost particle: " + lost_reason_};
  if (std::string r = time_step_problem(); !r.empty()) return {false, r};
  if (std::string r = richards_.health(p_); !r.empty())
    return {false, cfg_.dt_fixed ? fmt::format("{}; and {}: a step beyond the Richards bound is split into "
                                               "at most {} pieces", r, step_advice(), kRichardsMaxPieces)
                                 : r};
  // (the sound speed of now: fluid.c may follow a schedule)
  const double v_max = cfg_.max_mach * limits_.c, v2_max = v_max * v_max;
  for (std::size_t i = 0; i < p_.n_local; ++i) {
    if (p_.kind[i] != Kind::fluid) continue;
    const double s = p_.x[i] + p_.y[i] + p_.z[i] + p_.vx[i] + p_.vy[i] + p_.vz[i] + p_.rho[i];
    if (!std::isfinite(s))
      return {false, fmt::format("non-finite state (NaN/Inf) at particle id {} (position {:.6g} "
                                 "{:.6g} {:.6g}, density {:.6g}): {} or check the parameters",
                                 p_.id[i], p_.x[i], p_.y[i], p_.z[i], p_.rho[i], step_advice())};
    // Only compression signals a blow-up: free-surface particles sit near rho0/2.
    const double dev = (p_.rho[i] - cfg_.rho0) / cfg_.rho0;
    if (dev > cfg_.max_compression)
      return {false, fmt::format("density blow-up: particle id {} has rho = {:.6g} kg/m^3, "
                                 "(rho-rho0)/rho0 = {:.3g} > stop.max_compression = {:.3g}; "
                                 "{} or check c and the forces",
                                 p_.id[i], p_.rho[i], dev, cfg_.max_compression, step_advice())};
    // Viscous and force instabilities can grow the velocities while the step, which they set,
    // shrinks, so that no density or position test fires: a speed far above c is one.
    const double v2 = p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
    if (v2 > v2_max)
      return {false, fmt::format("speed blow-up: particle id {} moves at {:.6g} m/s, more than stop.max_mach "
                                 "= {:.3g} times the sound speed c = {:.6g} m/s; {}, or check the viscosity, "
                                 "the pairwise-force strengths (fluid.s_ff, the materials' s_sf: N, not an "
                                 "angle or a surface tension) and any initial or inflow velocity",
                                 p_.id[i], std::sqrt(v2), cfg_.max_mach, limits_.c, step_advice())};
  }
  return {};
}

}  // namespace pfsph

namespace pfsph {

Simulation::WaterFields Simulation::water_fields_of(const Particles& q) const {
  const std::size_t n = q.n_local;
  WaterFields f;
  f.theta.resize(n); f.psi.resize(n); f.saturation.resize(n); f.storage.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const RichardsMaterial* m = q.kind[i] == Kind::solid ? richards_.material(q.material[i]) : nullptr;
    const double th = m ? m->vg.theta(q.psi[i]) : q.theta[i];
    f.theta[i] = float(th);
    f.psi[i] = float(q.psi[i]);
    f.saturation[i] = float(m ? m->vg.Se(q.psi[i]) : q.theta[i]);
    f.storage[i] = float(q.theta[i]);
  }
  if (std::any_of(cfg_.bodies.begin(), cfg_.bodies.end(), [](const BodySpec& b) { return b.water.held(); })) {
    f.held.resize(n);
    for (std::size_t i = 0; i < n; ++i) f.held[i] = q.head_fixed[i] != 0 ? 1.0f : 0.0f;
  }
  return f;
}

}  // namespace pfsph

#pragma once
// The Richards stage of a time step (spec §4, Chapter 6): water exchange over porous–porous
// and fluid–porous pairs (physics/richards.hpp), an explicit update of the storage W (the
// state, Particles::theta) with the head following from it, constant-head particles held,
// and the water balance. Simulation calls it once per step; it owns no particles.
//
// Conservation: every pair term is bit-antisymmetric, so the fluxes of a pair are equal and
// opposite and sum_i V0 W_i changes only by what constant-head particles take in or give
// out (counted in boundary_in) and what the [[matrix_source]] terms give or take (counted in
// source_in) — to round-off. Determinism: the per-particle sums come from
// the pair-loop driver (thread-count independent); every reduction here runs serially in
// index order.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/cell_grid.hpp"
#include "core/pair_loop.hpp"
#include "core/communicator.hpp"
#include "core/particles.hpp"
#include "core/vec3.hpp"
#include "io/case_config.hpp"
#include "physics/richards.hpp"

namespace pfsph {

struct WaterBalance {
  double fluid = 0;        // V0 sum Theta_f over fluid particles, m^3
  double matrix = 0;       // V0 sum W over porous particles, m^3
  double boundary_in = 0;  // net water given by constant-head particles since the start, m^3
  // boundary_in of each fixed_head body (by BodyWater::held_group, file order), m^3
  std::vector<double> boundary_in_by_body;
  // Water the [[matrix_source]] terms gave the matrix (taken, < 0) since the start, m^3: in
  // all, and by source (file order); what they requested (the integral of their rate).
  double source_in = 0;
  std::vector<double> source_in_by_source, source_requested_by_source;
  double injected = 0;     // water of inserted fluid particles (Theta_f = 1 each), m^3
  double removed = 0;      // water of fluid particles removed (outlets, escape), m^3
  double remainder = 0;    // pooled water of desaturated particles carried to the next step, m^3
  double initial = 0;      // fluid + matrix at the start, m^3
  double water = 0;        // the water in the system now: V0 (sum Theta_f + sum Theta(psi)) + remainder, m^3
  // Relative drift of the balance (Eq. 6.17): (fluid + matrix + removed - injected -
  // boundary_in - source_in - initial) over the water in the system (Theta, not the storage W, which
  // can be near zero or negative in a dry matrix: physics/richards.hpp), or over |initial|
  // or the water injected when either is larger (a system that has drained). Not over the
  // water the pores could hold: a dry matrix's pores hold up to 200 times its water, which
  // would make a drift look that much smaller.
  double drift() const {
    const double scale = std::max({water, std::abs(initial), injected});
    return scale > 0
               ? (fluid + matrix + remainder + removed - injected - boundary_in - source_in - initial) / scale
               : 0.0;
  }
};

class RichardsCoupling {
 public:
  // Materials, kernel, particle mass and volume V0 = m0/rho0, gravity; active when `p` has
  // porous particles.
  void setup(const CaseConfig& cfg, double mass, const Particles& p);
  // Bytes of its per-particle fields and of the static pair list (Simulation::memory_bytes).
  std::size_t memory_bytes() const;
  // The porous materials' saturated conductivity set to cfg's (a K_s schedule, sim/
  // time_dependent.cpp); the next compute_rates uses it.
  void set_conductivities(const CaseConfig& cfg);
  // Held particles of a fixed-head body whose psi varies in time (Particles::head_fixed >= 2)
  // set to psi(t) + psi_gradient . (r - psi_origin) with cfg's psi (evaluate_schedules at t),
  // their storage following; the water that takes or gives is counted in boundary_in.
  // Idempotent, serial in index order (the same whatever the thread count).
  void set_held_heads(const CaseConfig& cfg, Particles& p);
  // Free-drainage boundaries (BodyWater::free_drainage): each of their local particles takes
  // the kernel-weighted mean head of the free porous particles within h, or, with none
  // within h (deeper in the boundary), of every porous partner (boundary particles included,
  // with the heads they had before this call: one Jacobi sweep, the same whatever the
  // thread count); its storage follows, and the water that takes or gives is counted in
  // boundary_in. The head then has no gradient across the boundary, so the flux into it is
  // K(psi) times the unit gradient of the elevation. Call before compute_rates, then bring
  // the remote ghosts' water up to date (several ranks).
  void set_drainage_heads(Particles& p, const CellGrid& grid);
  bool has_drainage() const { return !drainage_group_.empty(); }
  // True when the case has porous particles (otherwise every call below is a no-op).
  bool active() const { return active_; }
  // Several ranks: active on every rank when some rank has porous particles (the stage's
  // collectives need all ranks).
  void set_active(bool on) { active_ = on; }
  // A fresh run: turns each porous particle's initial head (or water content, psi = NaN,
  // see geometry/bodies.cpp) into its storage W, and records the initial water.
  void initialise(Particles& p);
  // The fluid particles that can reach a porous one before the next rebuild (within
  // grid.cut), and the porous particles such a fluid particle can reach, by local index
  // (Simulation::mark_solids_near_fluid finds them after every neighbour rebuild): only they
  // take part in the fluid–porous exchange.
  void set_near(std::vector<std::uint8_t> fluid_near, std::vector<std::uint8_t> porous_near) {
    fluid_near_ = std::move(fluid_near);
    porous_near_fluid_ = std::move(porous_near);
  }
  // Fluid particles removed without a rebuild (dead[x] for each old index x): the marks of
  // the others stay (a porous particle near only removed fluid keeps its mark, which adds
  // nothing: it has no fluid partner within h).
  void drop_removed(const std::vector<std::uint8_t>& dead);
  bool is_porous(const Particles& p, std::size_t i) const {
    return p.kind[i] == Kind::solid && p.material[i] < porous_.size() && porous_[p.material[i]];
  }
  // The porous particles changed (several ranks, rebalanced): the static list is made again.
  void reset_static_pairs() { static_ = StaticPairs{}; }
  // True when the porous–porous pairs come from the static pair list (see below).
  bool static_pairs_in_use() const { return static_.used; }
  std::size_t static_pair_count() const { return static_.used ? static_.partner.size() : 0; }
  // Off: every pair goes through the search (the reference the static list is tested against).
  void allow_static_pairs(bool on) {
    allow_static_ = on;
    static_ = StaticPairs{};
  }
  // dW_i/dt of every taking-part local particle from the current state (positions, rho of
  // the locals, psi), and the time-step bound.
  // The neighbour structure's range tables of the last rebuild (Simulation's), if any.
  struct Tables { const RangeTable* fluid; const RangeTable* active_solids; };
  void compute_rates(const Particles& p, const CellGrid& grid, const PairPositions& pos,
                     const Tables* tables = nullptr);
  // W += dt dW/dt (held particles keep psi; what they take in or give is counted), psi(W).
  // The [[matrix_source]] terms add, over the simulated time [t0, t0 + dt], the integral of
  // their rate shared evenly by their N particles (count_sources), an extraction limited per
  // particle to its storage at the source's psi_min.
  void apply(Particles& p, double dt, double t0);
  // The source a local particle takes water from: -1, or the index of the [[matrix_source]]
  // whose box holds its centre, a free (not held, not free-drainage) porous particle.
  int source_of(const Particles& p, std::size_t i) const {
    if (sources_.empty() || p.head_fixed[i] || !is_porous(p, i)) return -1;
    for (std::size_t k = 0; k < sources_.size(); ++k)
      if (sources_[k].contains(p.x[i], p.y[i], p.z[i])) return int(k);
    return -1;
  }
  // N of every source: its particles on all ranks (solids do not move, nor change their
  // hold; collective). Called once the particles are placed, at the start and at a restart.
  void count_sources(const Particles& p, const Communicator& comm);
  const std::vector<double>& source_counts() const { return source_count_; }
  // The same by material: entry k * (materials) + m, source k's particles of material m.
  const std::vector<double>& source_material_counts() const { return source_material_count_; }
  // The held (fixed_head, free_drainage) porous particles each box holds (all ranks): they
  // get none of its rate, which its free particles share.
  const std::vector<double>& source_held_counts() const { return source_held_count_; }
  // Particle updates whose extraction the floor limited, by source (this rank's part).
  const std::vector<double>& source_limited() const { return source_limited_; }
  // Sub-cycling (physics.richards_every = N): the time of the steps since the last update,
  // which the next update applies at once. Part of the checkpoint.
  void add_pending(double dt) { pending_dt_ += dt; }
  double pending() const { return pending_dt_; }
  double take_pending() {
    const double t = pending_dt_;
    pending_dt_ = 0;
    return t;
  }
  // safety * min_i C_eff,i / sum_j a_ij over the free porous particles (physics/richards.hpp);
  // +inf when nothing limits it.
  double dt_bound() const { return dt_bound_; }
  // Several ranks: the bound of all ranks (after each compute_rates; collective).
  void reduce_dt_bound(const Communicator& comm) { dt_bound_ = comm.min(dt_bound_); }
  // Water in the system now (the balance's fluid and matrix parts are summed here; the
  // caller adds `injected`).
  // The largest Theta_f an update has left on this rank's fluid particles: above 1 where
  // the matrix's total head rose above the water's and gave it water (spec §4 defines no
  // exfiltration; the particle's mass stays m0).
  double max_fluid_theta() const { return max_fluid_theta_; }
  WaterBalance balance(const Particles& p) const;
  // Counts the water of local fluid particles about to be removed (sinks, escape).
  void note_removed(const Particles& p, const std::vector<std::uint32_t>& indices);
  // Removal and redistribution (spec §4, Fig. 6.1): the water of every fluid particle with
  // Theta_f < 0.99 and the carried remainder are pooled; in id order as many of those
  // particles as the pool allows are refilled to Theta_f = 1; the others are returned
  // (sorted local indices) for removal at the end of the step, and what is left of the pool
  // (less than one particle's worth) is carried. Serial, in id order: the same whatever the
  // thread count. With a parallel `comm` the pool is that of all ranks: every rank takes the
  // same decisions from the gathered (id, Theta_f) of the low particles, in id order as on
  // one process, and applies those of its own particles; the remainder is the same on every
  // rank (collective).
  std::vector<std::uint32_t> redistribute(Particles& p, const Communicator& comm = Communicator::serial());
  static constexpr double kRefillThreshold = 0.99;
  // Non-finite storage or head; empty when healthy.
  std::string health(const Particles& p) const;
  // Accumulators a bit-identical restart needs (initial water, boundary_in, removed, remainder).
  // With a parallel `comm` the accumulators each rank keeps for its particles (initial
  // water, boundary inflow, removed water) are stored as the sums over the ranks and, on the
  // root's copy, each rank's own (collective); the carried remainder is the same on every
  // rank already.
  std::string state(const Communicator& comm = Communicator::serial()) const;
  // A restart on as many ranks as wrote the state takes each rank's own accumulators back;
  // on another number of ranks the root takes the totals and the others start at zero.
  void restore_state(const std::string& bytes, const Communicator& comm = Communicator::serial());

  // Van Genuchten water content Theta(psi) (<= Theta_s) and effective saturation for output.
  const RichardsMaterial* material(std::uint16_t index) const {
    return index < materials_.size() && materials_[index] ? &*materials_[index] : nullptr;
  }
  double volume() const { return v0_; }

 private:
  void refresh_fields(const Particles& p);
  std::vector<std::uint32_t> redistribute_all_ranks(Particles& p, const std::vector<std::uint32_t>& low,
                                                    const Communicator& comm);

  // Porous–porous pairs never change (solids do not move): per porous local particle i the
  // list of its porous partners within h (a ghost partner by its source's local index) with
  // dW/dr / r at the pair's distance, built once for the solid segment's order (rebuilt when
  // the solid count changes, as Simulation's static solid density). Each step then needs
  // neither the candidate search nor distances nor the kernel for those pairs. The pair's
  // conductivity and densities are read per step; its term is symmetric to the bit, as in
  // RichardsExchange. Used when the material is isotropic and the list stays under
  // kMaxStaticPairs entries (8 bytes each); otherwise every pair goes through the search.
  struct StaticPairs {
    std::vector<std::uint32_t> offset;   // entries of solid i: [offset[i], offset[i + 1])
    std::vector<std::uint32_t> partner;  // local index (a ghost's source)
    std::vector<float> w;                // dW/dr / r, 1/m^5
    std::vector<double> shift;           // image elevation minus its source's, m; empty if all 0
    // Several ranks: entries whose partner is a ghost (a remote ghost or an image of one:
    // no local source), by the index of the ghosts' solid segment starting at
    // ghost_solid_begin; compute_rates moves them when that start moves.
    std::vector<std::uint32_t> ghost_entries;
    std::size_t ghost_solid_begin = 0;
    std::size_t n_solid = std::size_t(-1);
    bool used = false;
  };
  static constexpr std::size_t kMaxStaticPairs = std::size_t(64) << 20;
  void build_static_pairs(const Particles& p, const CellGrid& grid, const PairPositions& pos);

  bool active_ = false;
  bool allow_static_ = true;
  StaticPairs static_;
  std::vector<std::uint8_t> porous_near_fluid_;  // locals: porous within reach of fluid
  bool anisotropic_ = false;  // some porous material has Kx, Ky, Kz not all equal
  std::vector<std::optional<RichardsMaterial>> materials_;  // by material index; empty: impermeable
  std::vector<std::uint8_t> porous_;                          // by material index
  RichardsExchange exchange_;
  double pending_dt_ = 0;   // s: steps not yet applied (sub-cycling)
  double v0_ = 0;           // particle volume m0/rho0, m^3
  double safety_ = 0.5;
  Vec3 up_;                 // unit vector against gravity (0 without gravity)
  double h_ = 0;

  // per particle (locals and ghosts)
  std::vector<double> head_;
  std::vector<float> inv_rho_, kx_, ky_, kz_, sx_, sy_, sz_, fluid_, part_, porous_flag_;
  std::vector<std::uint8_t> fluid_near_;  // locals: fluid within reach of porous
  // per local particle
  std::vector<double> rate_;      // dW/dt, 1/s
  std::vector<double> held_rate_;  // (apply: the held particles' summed rate by group)
  std::vector<double> pair_sum_;  // sum_j a_ij, 1/(m s), for the time step
  double dt_bound_ = 1e300;
  double initial_ = 0, boundary_in_ = 0, removed_ = 0, remainder_ = 0;  // remainder: Theta units
  // boundary_in_'s share of each held body (BodyWater::held_group), m^3; on several ranks
  // each rank's part, as boundary_in_ (the sum over the groups rounds apart from the total
  // only in the last bits: the total stays its own sum, as before the split).
  std::vector<double> boundary_in_by_group_;
  std::vector<std::uint8_t> drainage_group_;  // by held group: 1 free_drainage (empty: none)
  // [[matrix_source]] terms (cfg's, file order): N of each (all ranks), the water requested
  // (the same on every rank) and given (this rank's part; < 0 taken), m^3, the particle
  // updates the floor limited (this rank's), and the floor, each source's storage at its
  // psi_min by material index (NaN: not porous).
  std::vector<MatrixSourceSpec> sources_;
  std::vector<double> source_material_count_;
  std::vector<double> source_held_count_;
  std::vector<double> source_count_, source_requested_, source_applied_, source_limited_;
  std::vector<double> source_floor_;          // [source * materials + material]
  std::vector<double> source_given_;          // (apply: each local particle's share, Theta units)
  std::vector<double> drainage_psi_;          // (set_drainage_heads: the new heads)
  double max_fluid_theta_ = 0;  // the largest Theta_f any update left (this process's part of the run)
};

}  // namespace pfsph

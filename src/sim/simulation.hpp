#pragma once
// One PF-SPH system and its time step (spec §3). The step's data flow is drawn in
// docs/architecture.md. Simulation owns the particles, the neighbour structure and the
// physics terms; it does no I/O (the Runner does).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/cell_grid.hpp"
#include "core/communicator.hpp"
#include "core/decomposition.hpp"
#include "core/domain.hpp"
#include "core/halo.hpp"
#include "core/pair_loop.hpp"
#include "core/particles.hpp"
#include "io/case_config.hpp"
#include "io/checkpoint.hpp"
#include "physics/density.hpp"
#include "physics/eos.hpp"
#include "physics/momentum.hpp"
#include "physics/timestep.hpp"
#include "physics/wall_treatment.hpp"
#include "sim/inflow_outflow.hpp"
#include "sim/richards_coupling.hpp"

namespace pfsph {

struct Diagnostics {
  std::size_t n_fluid = 0, n_solid = 0;
  double kinetic_energy = 0;        // J, fluid
  double max_density_deviation = 0; // max |rho - rho0|/rho0 over fluid
  double total_mass = 0;            // kg, fluid
  double momentum[3] = {0, 0, 0};   // kg m/s, fluid
  double max_speed = 0;             // m/s
};

// Wall seconds of the step loop by stage (run.json performance.stage_seconds): where a
// run's time goes, so a user (and a benchmark) can see which part of the model costs.
struct StageSeconds {
  double neighbours = 0;  // rebuilds and halo position updates
  double density = 0;     // density summation, EOS
  double forces = 0;      // accelerations
  double richards = 0;    // exchange rates, update, redistribution and removals
  double flows = 0;       // inflow and outflow
  double other = 0;       // integration, wall treatment, time step
};

// Why a run cannot go on; empty when healthy.
struct Health {
  bool ok = true;
  std::string reason;
};

// A [[matrix_source]]'s box area across gravity, within the domain (m^2): what its rate falls
// on, so that rate / area is the flux density (m/s) of its rain or evaporation. 0 without
// gravity or with gravity off the axes (no "across" to speak of).
double matrix_source_area(const CaseConfig& c, const MatrixSourceSpec& m);

class Simulation {
 public:
  // Builds the bodies. With a parallel `comm` (several MPI ranks) every rank builds the
  // particles of its slab only (core/decomposition.hpp; the slabs placed first from a build
  // that stores nothing); every member function below marked collective must then be called
  // by all ranks together.
  explicit Simulation(const CaseConfig& cfg, Communicator comm = Communicator::serial());
  // Restart: particles come from a checkpoint instead of the bodies. With `engine_state`
  // (from engine_state() at the checkpoint) the continuation is bit-identical to the
  // uninterrupted run; without it, the neighbour structure is rebuilt. On several ranks
  // every rank passes the checkpoint's particles (all of them) and keeps its own.
  Simulation(const CaseConfig& cfg, Particles restored, double time, double dt,
             std::uint64_t step, const std::string& engine_state = {},
             Communicator comm = Communicator::serial());
  // The same from an opened checkpoint file (its meta's time, dt, step and engine state):
  // each rank reads only its own share of the particles.
  Simulation(const CaseConfig& cfg, const CheckpointFile& f, Communicator comm = Communicator::serial());
  // The derived state a bit-identical continuation needs besides the particle arrays: the
  // neighbour structure as built (cell ranges, ghosts, active solids, displacement bound).
  // On several ranks: the slabs, each rank's count of particles (the checkpoint holds them
  // in rank order), the counters and each rank's structure (a restart on as many ranks
  // takes it up). A pure read of the state: the run goes on as without it. Collective.
  std::string engine_state() const;
  // The next step rebuilds the neighbour structure (check_case times a rebuild's step).
  void rebuild_at_next_step() { rebuild_pending_ = true; }
  const Communicator& comm() const { return comm_; }
  const SlabDecomposition& slabs() const { return slabs_; }
  std::uint64_t rebalances() const { return rebalances_; }  // slabs cut again during the run
  // Rebalancing (several ranks): when the busiest rank has this much more than the mean
  // work, at a rebuild, at least this many steps after the last time.
  static constexpr double kRebalanceAbove = 1.2;
  static constexpr std::uint64_t kRebalanceEvery = 100;
  // The empty work profile the first slabs of a run on several ranks are placed from (bins
  // a quarter of the lattice spacing along decomposition_axis; core/decomposition.hpp).
  static WorkProfile start_profile(const CaseConfig& cfg);
  // The axis the slabs of several ranks cut (run.decomposition_axis, else the longest).
  static int decomposition_axis(const CaseConfig& cfg);
  // The number of ranks that wrote a checkpoint, from its engine state (1: one process; 0:
  // not known, a checkpoint without an engine state).
  static int ranks_of_engine_state(const std::string& engine_state);
  // What each particle of the case weighs in the slabs' balance (core/decomposition.hpp).
  static WorkWeights work_weights(const CaseConfig& cfg);
  // Particles on all ranks (locals).
  std::size_t total_particles() const { return comm_.parallel() ? total_particles_ : p_.n_local; }
  // Fluid particles on all ranks (the progress line's; inflows, sinks and a matrix absorbing
  // water change it). One process: now. Several: as summed at the last neighbour rebuild
  // (a change of the count rebuilds at the next step, so at most one step old), which needs
  // no collective where only the root prints.
  std::size_t total_fluid_particles() const {
    return comm_.parallel() ? total_fluid_ : p_.count(Kind::fluid);
  }

  void step();             // advance one time step (collective)
  Diagnostics diagnostics() const;   // (collective: sums over the ranks)
  Health check_health() const;       // (collective: the first failing rank's reason)
  // Empty, or why the next time step cannot carry the run on: not a positive normal number,
  // or too small to advance the time.
  std::string time_step_problem() const;
  // "reduce the time step (...)": the key that sets it, time.dt when it is fixed.
  std::string step_advice() const;
  struct FluidExtremes {
    double a2_max, rho_min;  // largest |a|^2 (m^2/s^4), smallest density (kg/m^3)
  };
  FluidExtremes fluid_extremes(bool local_only = false) const;
  std::string navier_stokes_limit() const;  // (the limit that gave the step, and its keys)
  // What gives the next step, with its keys (this rank's particles; `pfsph check`): time.dt, the
  // Richards bound, or navier_stokes_limit().
  std::string time_step_origin() const;

  const Particles& particles() const { return p_; }
  const CaseConfig& config() const { return cfg_; }
  double time() const { return time_; }
  double dt() const { return dt_; }
  std::uint64_t step_count() const { return step_; }
  std::uint64_t rebuilds() const { return rebuilds_; }
  double skin() const { return skin_; }                  // fraction of h, now
  double largest_skin() const { return largest_skin_; }  // the largest of the run so far
  // run.skin = "auto": the skin chosen at a rebuild the displacement triggers, so that the
  // next such rebuild falls about kAutoSkinTargetDrifts steps later at the speed of the
  // last interval, between cfg.skin and kAutoSkinMax (docs/performance.md, "The skin").
  static constexpr double kAutoSkinTargetDrifts = 5.0, kAutoSkinMax = 0.3;
  // Particles were inserted at the end of the last step; the next step rebuilds.
  bool rebuild_pending() const { return rebuild_pending_; }
  std::uint64_t wall_corrections() const { return comm_.sum(wall_corrections_); }  // (collective)
  const StageSeconds& stage_seconds() const { return stage_seconds_; }
  // Sources, sinks and escape removal: counters and reports (inflow_outflow.hpp).
  // (collective on several ranks: the removal counts summed over the ranks)
  const InflowOutflow& flows() const;
  // time.stop_when_no_fluid: no fluid particle on any rank, and no source that will add one
  // before `until` (s; 0: no end). (collective on several ranks)
  bool out_of_fluid(double until) const;
  // Whether the held heads have matrix to exchange with: false when there are held particles
  // (fixed_head) and none of them has a free porous particle within h (a gap between the held
  // body and the matrix: it would hold its head and move no water). One held body that
  // touches is enough: a second one with a gap is not found. Call on a freshly built
  // simulation (every solid in the cells). Collective.
  bool held_heads_touch_matrix() const;
  // The warning for a Richards-only case whose held heads touch no free matrix ("" when they
  // do, or with the Navier-Stokes part: fluid that reaches a held body exchanges with it).
  // Collective.
  std::string held_heads_warning() const;
  // Free-drainage bodies that cannot work as documented, from the built particles: none of
  // a body's particles has free matrix within h (it drains nothing), or every one has (it
  // is thinner than h, and its heads follow from too few layers). One text per such body.
  // Collective.
  std::vector<std::string> drainage_warnings() const;
  // [[matrix_source]] terms whose largest rate, over the box's area across gravity, is a flux
  // above the K_s of a porous material of the box's particles (its largest K_s in time, along
  // gravity): that material cannot carry the water away at the unit gradient, so its
  // particles saturate and their head rises above 0 (no ponding or runoff), and the Richards
  // step falls towards the saturated one. One text per such source; not collective.
  std::vector<std::string> matrix_source_warnings() const;
  // [[matrix_source]] terms (file order): the free porous particles each acts on (all ranks),
  // and the particle updates whose extraction its floor (psi_min) limited (collective).
  const std::vector<double>& matrix_source_particles() const { return richards_.source_counts(); }
  std::vector<double> matrix_source_limited() const { return comm_.sum(richards_.source_limited()); }
  std::uint64_t next_id() const { return next_id_; }  // id of the next inserted particle
  double particle_mass() const { return mass_; }
  // Richards part (spec §4): the water balance now, the accumulators a restart needs
  // (checkpoint richards_state), and per-particle output (theta = Theta_f or the van
  // Genuchten Theta(psi), psi, saturation = Theta_f or Se, storage = the state W).
  WaterBalance water_balance() const;  // (collective: sums over the ranks)
  // The largest Theta_f the Richards stage has left on a fluid particle in this process's
  // part of the run, 0 if none took part (RichardsCoupling::max_fluid_theta; collective).
  double max_fluid_theta() const { return comm_.max(richards_.max_fluid_theta()); }
  // (collective: on several ranks, the accumulators summed; a restart keeps them on the root)
  std::string richards_state() const { return richards_.state(comm_); }
  // physics.richards_every = "auto": the Richards stage runs at least every this many steps.
  static constexpr int kRichardsAutoMaxSteps = 8;
  // apply_richards splits an update beyond the Richards bound into at most this many pieces.
  static constexpr int kRichardsMaxPieces = 1000;
  // Simulated time since the Richards stage last ran (sub-cycling), and the stage's bound.
  double richards_pending() const { return richards_.pending(); }
  double richards_dt_bound() const { return richards_.dt_bound(); }
  // Whether the Richards stage runs: some body is porous (a porous material no body uses is not).
  bool richards_active() const { return richards_.active(); }
  // Porous–porous pairs from the static list (default) or through the search (tests).
  void allow_static_richards_pairs(bool on) { richards_.allow_static_pairs(on); }
  bool static_richards_pairs_in_use() const { return richards_.static_pairs_in_use(); }
  std::size_t static_richards_pair_count() const { return richards_.static_pair_count(); }
  // (and a checkpoint before Richards state version 5, whose held particles were numbered
  // among the bodies with a psi schedule only, renumbered as held groups are now)
  void restore_richards_state(const std::string& bytes);
  // `held` (1 held, 0 free; Particles::head_fixed) only in a case with a held-head body: the
  // analyses leave the boundary out of the matrix they measure.
  struct WaterFields { std::vector<float> theta, psi, saturation, storage, held; };
  WaterFields water_fields() const { return water_fields_of(p_); }
  WaterFields water_fields_of(const Particles& particles) const;
  // Bytes held by this system (particles, neighbour structure, per-step arrays).
  std::size_t memory_bytes() const;
  const CellGrid& grid() const { return grid_; }
  // The forces of the current state without stepping (used by analysis: virial pressure).
  const MomentumEquation& momentum_equation() const { return momentum_; }
  const DensitySummation& density_summation() const { return density_; }

 private:
  Health check_health_here() const;  // this rank's particles only
  void setup_physics();
  void build_share();      // (several ranks: build_own_share, then a start gate)
  void build_own_share();  // this rank's particles of the case's bodies
  std::vector<std::uint64_t> choose_share(std::uint64_t n, const std::string& engine_state,
                                          const std::function<std::vector<double>(int)>& coordinate,
                                          const std::function<std::vector<float>()>& work);
  void decompose(const std::string& engine_state);
  void read_share(const CheckpointFile& f);
  void continue_restart(const std::string& engine_state);
  void migrate();
  void rebalance_if_needed();
  void rebuild_neighbours();
  void refresh_pair_positions();
  void refresh_partner_constants();
  bool apply_time_dependent(double t);  // sim/time_dependent.cpp
  void restore_engine_state(const std::string& bytes);
  std::string parallel_structure() const;
  void restore_parallel_structure(const std::string& bytes);
  // Every index a restored neighbour structure holds within the particles (throws naming
  // a damaged checkpoint); images_only: one process's, whose ghosts' sources are locals.
  void check_restored_structure(const std::vector<std::uint32_t>& sources,
                                const std::vector<double> (&shifts)[3], bool images_only) const;
  void mark_solids_near_fluid(bool activate);
  void build_fluid_ranges(bool keep_positions);
  void build_active_solid_ranges();
  void remove_fluid(const std::vector<std::uint32_t>& gone);
  void compute_static_solid_density();
  void settle_inactive_solids();  // (at a rebuild: the solids no fluid reaches, their static density)
  void compute_density(bool all_solids = false);
  void compute_accelerations();
  void apply_wall_treatment();
  void apply_inflow_outflow();
  void apply_inflow_outflow_parallel();
  void compute_richards_rates();
  void apply_richards(double t, double start);  // (after compute_richards_rates; start: the simulated time t begins at)
  void update_water_ghosts();
  Particles gather_near_sources() const;
  void step_richards_only();
  double next_dt() const;
  double richards_only_dt(const char** origin) const;  // (Richards-only: the step, and what gave it)
  double next_schedule_point(double t) const;  // (Richards-only steps land on them)
  double search_radius() const;
  double auto_skin() const;
  void apply_skin();
  double escape_margin() const;

  CaseConfig cfg_;
  Communicator comm_;
  SlabDecomposition slabs_;   // this rank's slab (one rank: the whole domain)
  WorkWeights work_weights_ = work_weights(cfg_);  // of the case's particles, for the slabs' balance
  Domain domain_;             // the whole domain
  Domain local_domain_;       // this rank's part: the grid and the periodic images cover it
  double pair_origin_[3] = {0, 0, 0};  // origin of the float pair positions (the same on every rank)
  std::size_t total_particles_ = 0;    // locals on all ranks (several ranks)
  std::size_t total_fluid_ = 0;        // fluid locals on all ranks (several ranks)
  // Sums the locals and the fluid locals over the ranks (one collective) into the two above.
  void count_totals();
  std::uint64_t rebalances_ = 0, last_rebalance_step_ = 0;
  Particles p_;
  CellGrid grid_;
  Halo halo_;
  double mass_ = 0;
  TaitEOS eos_;
  DensitySummation density_;
  MomentumEquation momentum_;
  WallTreatment wall_;
  TimeStepLimits limits_;
  bool physics_ready_ = false;  // setup_physics has made the terms above
  std::vector<float> p_over_rho2_;  // P/rho^2 (locals and ghosts)
  std::vector<float> inv_rho_;      // 1/rho
  std::vector<float> xf_, yf_, zf_;  // positions relative to the grid origin, for pair loops
  std::vector<float> fluid_flag_;        // 1 fluid, 0 solid
  std::vector<float> partner_strength_;  // s_ff or the material's s_sf, N
  std::vector<std::uint8_t> solid_active_;  // solid within reach of fluid (density needed)
  std::vector<double> static_solid_sum_;    // sum_{solid j} W_ij (+ W(0)) per solid, 1/m^3
  RangeTable fluid_ranges_;  // the fluid's candidate partners, found at the last rebuild
  RangeTable active_solid_ranges_;  // the active solids' fluid partners, same
  std::vector<double> built_positions_;  // fluid x, y, z at the last rebuild (for a restart)

  double time_ = 0, dt_ = 0;
  std::uint64_t step_ = 0;
  double displacement_since_build_ = 0;  // upper bound of any particle's displacement, m
  // The skin now (fraction of h): cfg_.skin, or with run.skin = "auto" chosen at each
  // rebuild the displacement triggers (auto_skin); drifts since the last rebuild, its input.
  double skin_ = cfg_.skin;
  double largest_skin_ = cfg_.skin;  // (the largest used, for run.json)
  std::uint64_t drifts_since_build_ = 0;
  bool rebuild_pending_ = false;  // particles inserted: rebuild at the next step's drift
  std::uint64_t rebuilds_ = 0, wall_corrections_ = 0;
  std::uint64_t removals_without_rebuild_ = 0;  // steps whose removals needed no rebuild
  InflowOutflow flows_;
  mutable InflowOutflow flows_summary_;  // flows() on several ranks
  // gather_near_sources: this rank's solids near the sources (with their periodic images),
  // found for these boxes and this placement of the solids (CellGrid::solid_generation).
  struct NearSolids {
    Particles found;
    std::vector<std::pair<Vec3, Vec3>> boxes;
    std::uint64_t generation = ~std::uint64_t(0);
    std::size_t count = 0;
  };
  mutable NearSolids near_solids_;
  RichardsCoupling richards_;
  std::uint64_t next_id_ = 0;
  StageSeconds stage_seconds_;
  bool lost_particle_ = false;
  std::string lost_reason_;
};

}  // namespace pfsph

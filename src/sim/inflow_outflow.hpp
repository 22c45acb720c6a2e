#pragma once
// Inflow sources and outflow sinks (issue 3; spec §6: "particles added in a small region each
// step so that the injected volume equals Q t (LAMMPS `fix pour` in the thesis); particles
// leaving through the bottom are counted and removed").
//
// Once per step, after the step's physics (Simulation::step):
//  - sources ([[inflow]]): each source owes  requested(t) - injected,  requested(t) being the
//    integral of its Q over [start, min(t, end)]. It inserts floor(owed / V0) particles,
//    V0 = m0 / rho0 = dx^3, on free sites of its lattice (as many as there are; the rest is
//    carried to the next step and the step counted as a shortfall). So with enough room the
//    inserted volume trails Q t by less than one particle.
//    A source with mode = "buffer" (an inlet buffer) instead holds n_L layers of particles
//    on its lattice, moved rigidly downstream through its box at the speed u(t) that
//    delivers Q (u = Q s / (n_site V0): n_site free sites per layer of spacing s). A layer
//    whose centre reaches the box's downstream face is released: its particles become
//    ordinary fluid and count as injected. A new layer enters at the upstream face each
//    time the buffer has moved by s. drive() sets the buffer particles' positions and
//    velocities after each step's physics (they exert and feel the pair forces' partners'
//    fields, but nothing moves them but the buffer), so new water joins the stream inside a
//    liquid moving at u, not as particles dropped onto its free surface (which releases
//    about sigma dx^2 of surface energy per particle: speeds near 1 m/s at the inlet).
//  - sinks ([[outflow]]): fluid particles inside a sink's region are removed and counted.
//  - escape = "remove": fluid particles more than cut/2 outside a closed side are removed and
//    counted as escaped instead of stopping the run.
// All of it is sequential and ordered (sources and sinks in file order, sites in an order
// drawn from one SplitMix64 per source), so the result does not depend on the thread count;
// the counters and generator states are part of the checkpoint (state()/restore()).
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/domain.hpp"
#include "core/particles.hpp"
#include "io/case_config.hpp"

namespace pfsph {

class FractureShape;

// SplitMix64 (Steele, Lea & Flood 2014): one 64-bit word of state, so it checkpoints as one
// number and gives the same sequence on every platform (unlike std:: distributions).
struct SplitMix64 {
  std::uint64_t state = 0;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  // [0, n), n > 0 (multiply-shift; the bias is below 2^-40 for any lattice size here).
  std::uint64_t below(std::uint64_t n) {
    return std::uint64_t((static_cast<unsigned __int128>(next()) * n) >> 64);
  }
};

// Q(t) of a source, m^3/s: its schedule interpolated linearly, constant beyond the ends
// (start/end not applied).
double inflow_rate(const InflowSpec& f, double t);
// Volume a source has asked for up to time t: integral of Q over [start, min(t, end)], m^3.
double requested_volume(const InflowSpec& f, double t);

// The insertion lattice of a source: sites lo + (i + 1/2) spacing on each axis below hi.
struct SiteLattice {
  explicit SiteLattice(const InflowSpec& f);
  std::size_t size() const { return std::size_t(n[0]) * n[1] * n[2]; }
  Vec3 site(std::size_t k) const;  // x fastest
  Vec3 lo;
  double spacing;
  int n[3];
};

// Up to `wanted` free sites of f's lattice. Sites are tried layer by layer across
// f.downstream, the most downstream layer first (all sites one layer when f.downstream is
// zero), in an order drawn from `rng` within a layer (a Fisher-Yates shuffle done as far as
// needed), each moved by a random offset of up to
// f.jitter * spacing per axis (kept inside the box); a site is free when no particle of `p`
// (locals and ghosts, fluid and solid) and no site chosen before it lies closer than
// f.min_distance, across periodic sides of `d` too (p's ghosts are the particles' images;
// the sites' images are added here), and, when `allowed` is given, allowed(site) (a source's
// `within`: the site, jitter included, lies in a fracture's gap). Cost: one pass over p (a
// hash of those near the box, and a grid over the box) plus the sites tried.
// The box's sites in the order choose_free_sites tries their groups: by layer across
// f.downstream, most downstream first (stable: site index within a layer). The same every
// call, so a source computes it once (a box of 1e6 sites sorted them at every insertion).
struct SiteOrder {
  std::vector<std::uint32_t> order;  // site indices
  std::vector<std::int64_t> layer;   // per site index
  static SiteOrder of(const InflowSpec& f);
};
// (`order`: the source's SiteOrder::of(f); computed here when not given. `planned`: points
// not in p that the sites keep min_distance from as well, their periodic images included:
// the particles earlier sources insert in the same plan(), so overlapping boxes do not put
// particles on top of each other.)
std::vector<Vec3> choose_free_sites(const InflowSpec& f, const Particles& p, const Domain& d,
                                    std::size_t wanted, SplitMix64& rng,
                                    const std::function<bool(Vec3)>& allowed = {},
                                    const SiteOrder* order = nullptr,
                                    std::span<const Vec3> planned = {});

// Warnings about sources without `within` whose box reaches the empty space beside a fracture
// with backing = "follow" (inside the fracture's width and length, neither in its gap nor in
// a wall): such a box fills that space too (docs/case-format.md, `within`).
std::vector<std::string> sources_beside_walls(const CaseConfig& cfg);
// The warnings `check` and a new `run` add to the case's own (not `export`'s): sources beside
// follow-backed walls (above) and a case with no water to move (io no_water_warning).
void add_run_warnings(CaseConfig& cfg);

struct SourceReport {
  std::string name;
  double requested_volume = 0;  // m^3, integral of Q up to now
  double injected_volume = 0;   // m^3, n_injected * V0
  double buffered_volume = 0;   // m^3, in the buffer's layers (mode = "buffer"), not yet released
  std::uint64_t n_injected = 0;
  std::uint64_t shortfall_steps = 0;  // steps on which the source found too few free sites
  double batch_volume = 0;  // m^3, the whole drops it inserts at once (batch V0): a smaller deficit is no shortfall
};
struct SinkReport {
  std::string name;
  std::uint64_t n_removed = 0;
  double removed_volume = 0;  // m^3, n_removed * V0
};

class InflowOutflow {
 public:
  InflowOutflow() = default;
  // Seeds the generators from run.seed; builds the fractures that sources' `within` names
  // (an error when such a box holds no lattice site in the gap).
  explicit InflowOutflow(const CaseConfig& cfg);
  // Anything to do at the end of a step (a source, a sink, or escape = "remove").
  bool active() const { return !sources_.empty() || !sinks_.empty() || remove_escaped_; }

  struct NewParticle {
    Vec3 r, v;
  };
  struct Plan {
    std::vector<std::uint32_t> removed;  // local indices, increasing
    std::vector<NewParticle> inserted;   // sources in file order, sites in drawn order
    bool empty() const { return removed.empty() && inserted.empty(); }
  };
  // The end-of-step changes at time t, counted as done (the caller applies them: removes,
  // then appends, giving the appended particles the ids next_id, next_id + 1, ... in order).
  // Sites are chosen against all of p, the particles about to be removed included, and
  // against the sites earlier sources (file order) chose in this call.
  // `margin` is how far outside a closed side a particle counts as escaped.
  Plan plan(const Particles& p, const Domain& d, double t, double margin, std::uint64_t next_id) {
    return plan(p, p, d, t, margin, next_id);
  }
  // The same with the sources' sites chosen against `near` (on several ranks: every rank's
  // particles within reach of the sources, the same set on every rank, so that every rank
  // draws the same sites; sources_reach() says where) and the removals among p's locals.
  Plan plan(const Particles& near, const Particles& p, const Domain& d, double t, double margin,
            std::uint64_t next_id);
  // Boxes (lo, hi) holding every particle a source's choice of sites can depend on.
  std::vector<std::pair<Vec3, Vec3>> sources_reach() const;
  // Buffers whose sites are not known yet (a restart) find them among `near`'s solids now
  // (several ranks: before drive(), which would look at one rank's particles only).
  void find_missing_buffer_sites(const Particles& near);
  // A new run's start: a pour source whose box holds no site clear of `near`'s solids (by its
  // min_distance) can never insert, solids never move: CaseError naming it, before any step
  // (it had stopped the run at its first insertion, after `pfsph check` passed).
  void refuse_blocked_boxes(const Particles& near);
  // Several ranks: the counts of removals (per sink, then escaped), which each rank keeps
  // for its own particles, where the sources' counts are the same on every rank.
  std::vector<std::uint64_t> removal_counts() const;
  void set_removal_counts(const std::vector<std::uint64_t>& counts);
  // Buffer sources: put their particles (found by id among p's locals) where the buffer is
  // at time t, with its velocity and zero acceleration. Called after a step's physics.
  void drive(Particles& p, double t);
  // Whether the particle with this id is in a buffer's layers (moved by drive()).
  bool is_buffered(std::uint64_t id) const;

  // Totals over all sources / sinks, and per source / sink.
  double requested_volume(double t) const;
  std::uint64_t n_injected() const;
  // Particles the sources have created: injected plus those still in buffers (the water
  // balance counts these).
  std::uint64_t n_created() const;
  std::uint64_t n_removed() const;
  std::uint64_t escaped() const { return escaped_; }
  // Whether a source will add fluid particles after time t and up to `until` (s; 0 or
  // less: no end): a buffer before its end, or a pour source that owes a whole batch by then.
  bool will_inject(double t, double until) const;
  double particle_volume() const { return v0_; }
  std::vector<SourceReport> source_reports(double t) const;
  std::vector<SinkReport> sink_reports() const;

  // Counters and generator states (checkpoint) at time t; restore() checks they fit this
  // case. Each source's requested volume at t is part of the state: a restart whose Q
  // differs from the run's up to t goes on from that volume (Q changed on a restart applies
  // from the restart on), one whose Q is the same keeps the plain integral (bit-identical).
  std::string state(double t) const;
  void restore(std::string_view bytes, double t);

 private:
  // One layer of a buffer: its index k (centre at up + s/2 + offset(t) - k s along the
  // downstream axis) and the id of its first particle (the layer's ids are consecutive).
  struct Layer {
    std::int64_t k = 0;
    std::uint64_t first_id = 0;
  };
  struct Source {
    InflowSpec spec;
    SplitMix64 rng;
    // spec.within: the fracture whose gap holds the sites (shared: the walls never change).
    std::shared_ptr<const FractureShape> gap;
    std::function<bool(Vec3)> allowed() const;
    std::shared_ptr<const SiteOrder> site_order;  // mode = "pour": made at the first insertion
    std::uint64_t n_injected = 0, shortfall_steps = 0;
    bool box_checked = false;  // pour: its box looked at for a site clear of the solids (at the first shortfall)
    // mode = "buffer": the layer's free sites (across the axis; found from the solids when
    // first needed), the layers in the box (oldest first), the index of the next layer.
    std::vector<Vec3> sites;
    bool sites_found = false;
    // Sites per layer: sites.size() once found; from the checkpoint before that (the
    // counters need it before the first step after a restart finds the sites again).
    std::uint64_t n_site = 0;
    std::vector<Layer> layers;
    std::int64_t next_layer = 0;
    bool buffer() const { return spec.mode == "buffer"; }
    // After a restart whose Q differs from the checkpoint's run: the requested volume at
    // the restart time `since` (the integral of the new Q counts from there on).
    bool continued = false;
    double since = 0, volume_then = 0;
    int n_layers_box() const;  // n_L: layers the box holds
    double upstream() const;   // the upstream face's downstream coordinate, m
  };
  double requested(const Source& s, double t) const;      // integral of Q up to t, m^3
  double buffer_offset(const Source& s, double t) const;  // distance moved by time t, m
  double buffer_speed(const Source& s, double t) const;   // u(t), m/s
  void find_buffer_sites(Source& s, const Particles& p) const;
  void plan_buffer(Source& s, const Particles& p, double t, std::uint64_t next_id, Plan& plan);
  struct Sink {
    OutflowSpec spec;
    std::uint64_t n_removed = 0;
  };
  // Requested minus injected volume of a source at time t, m^3.
  double owed_volume(const Source& s, double t) const;
  std::string blocked_box_message(const Source& s) const;
  std::vector<Source> sources_;
  std::vector<Sink> sinks_;
  bool remove_escaped_ = false;
  std::uint64_t escaped_ = 0;
  double v0_ = 0;  // volume of one particle, m^3
  std::string file_;  // the case file, for errors found during the run (a buffer's sites)
};

}  // namespace pfsph

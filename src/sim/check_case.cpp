// `pfsph check` (check_case.hpp).
#include "sim/check_case.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fmt/format.h>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/cell_grid.hpp"
#include "core/warning_log.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/checkpoint.hpp"
#include "io/vtk.hpp"
#include "geometry/bodies.hpp"
#include "geometry/fracture.hpp"
#include "physics/timestep.hpp"
#include "sim/inflow_outflow.hpp"
#include "sim/resource_use.hpp"
#include "sim/simulation.hpp"

namespace pfsph {

namespace {

// The water the inflows add by time t, in particles (their requested volume over V0; what
// the outflows remove is not subtracted, so this bounds the fluid from above).
// The sites of an inflow's box: the most it can place in one step (all of them free).
double inflow_box_sites(const InflowSpec& f) {
  return double(f.sites_along(0)) * double(f.sites_along(1)) * double(f.sites_along(2));
}
// The Richards exchange's step bound with the matrix saturated throughout: every porous body
// not held at psi = 0 with no gradient, each material at the largest K_s of its schedule.
// (Built as a run builds it: the bound is the exchange's own, physics/richards.hpp.)
double saturated_matrix_bound(CaseConfig cfg) {
  for (BodySpec& b : cfg.bodies)
    if (b.water.given && !b.water.held()) {
      b.water.theta_given = false;
      b.water.psi = 0.0;
      b.water.psi_gradient = Vec3{};
    }
  for (SolidMaterial& m : cfg.materials) {
    if (m.K_s_schedule.empty()) continue;
    double k = m.K_s[0];
    for (const auto& [t, v] : m.K_s_schedule) k = std::max(k, v);
    m.K_s[0] = m.K_s[1] = m.K_s[2] = k;
    m.K_s_schedule.clear();
  }
  cfg.warnings.clear();
  return Simulation(cfg).richards_dt_bound();
}

// The water fields every snapshot carries (runner.cpp's water_fields: their names and sizes,
// values left empty), for the size of a snapshot file.
std::vector<SnapshotField> snapshot_water_fields(const CaseConfig& cfg) {
  std::vector<SnapshotField> f = {{"theta", 1, {}}, {"psi", 1, {}}, {"saturation", 1, {}}, {"storage", 1, {}}};
  if (std::any_of(cfg.bodies.begin(), cfg.bodies.end(), [](const BodySpec& b) { return b.water.held(); }))
    f.push_back({"head_fixed", 1, {}});
  return f;
}

// The particles the inflows insert by time t at steps of dt: the requested volume Q t / V0,
// but no more than each box's sites at every step since its start (a source with too few
// free sites carries the rest: InflowOutflow::plan).
double inflow_particles(const CaseConfig& cfg, double t, double dt) {
  const double v0 = cfg.dx * cfg.dx * cfg.dx;
  double n = 0;
  for (const auto& f : cfg.inflows) {
    const double steps = std::max(0.0, std::ceil((std::min(t, f.end) - f.start) / dt));
    n += std::min(requested_volume(f, t) / v0, inflow_box_sites(f) * steps);
  }
  return n;
}

// Cost of the fluid on this machine with this case's parameters: a block of fluid periodic
// on every axis (every particle with a full neighbourhood, as inside a stream), moving as a
// whole fast enough that every step rebuilds the neighbour structure (as a run with a
// source does: each insertion rebuilds), a few steps timed. Seconds per fluid
// particle-step and bytes per fluid particle.
struct FluidCost {
  double seconds_per_particle_step = 0;
  double bytes_per_particle = 0;
  std::size_t particles = 0;
};
FluidCost measure_fluid_cost(const CaseConfig& cfg) {
  CaseConfig probe = cfg;
  const double side = 30 * cfg.dx;  // 27 000 particles, their periodic images a thin shell
  for (int a = 0; a < 3; ++a) {
    probe.lo[a] = 0.0;
    probe.hi[a] = side;
    probe.periodic[a] = true;
  }
  BodySpec block;
  block.name = "fluid-cost-probe";
  block.kind = "fluid";
  block.shape = "box";
  block.lo = {0, 0, 0};
  block.hi = {side, side, side};
  // skin h per step at the acoustic step: more than the half skin that triggers a rebuild
  block.velocity = {cfg.skin * cfg.h / (0.25 * (cfg.h / 3.0) / cfg.c), 0, 0};
  probe.bodies = {block};
  probe.inflows.clear();
  probe.outflows.clear();
  probe.matrix_sources.clear();  // (the probe has no matrix for them)
  probe.skin_auto = false;  // (it must rebuild every step, as the inflow's insertions make it)
  Simulation sim(probe);
  sim.step();  // (the first step builds what the others reuse)
  const int steps = 3;
  const auto t0 = Clock::now();
  for (int k = 0; k < steps; ++k) sim.step();
  FluidCost c;
  c.particles = sim.particles().n_local;
  c.seconds_per_particle_step = seconds_since(t0) / (steps * double(std::max<std::size_t>(c.particles, 1)));
  c.bytes_per_particle = double(sim.memory_bytes()) / double(std::max<std::size_t>(c.particles, 1));
  return c;
}

}  // namespace

namespace {
// A count or a size in bytes for check --json: a JSON integer (rounded, as the text's "%.0f"),
// or the number itself where it is beyond 1e15 (the text's "%.3g").
nlohmann::json whole(double v) {
  return std::isfinite(v) && std::abs(v) < 1e15 ? nlohmann::json(std::int64_t(std::llround(v))) : nlohmann::json(v);
}
// `check --ranks N`: the slabs a run on N ranks would get (placed from the particles as
// built, as Simulation does), each rank's particles and the ghosts its neighbours send it (those
// within cut of its faces), and the memory that gives at this case's bytes per particle.
// The lines `check --ranks N` prints, for the particles as built (call before any step).
// (`json`: the same figures, check --json's "ranks")
std::string decomposition_report(const Simulation& sim, int ranks, nlohmann::json& json) {
  std::string out;
  const CaseConfig& cfg = sim.config();
  const Particles& p = sim.particles();
  Domain d;
  for (int a = 0; a < 3; ++a) { d.lo[a] = cfg.lo[a]; d.hi[a] = cfg.hi[a]; d.periodic[a] = cfg.periodic[a]; }
  const double cut = cfg.h * (1.0 + cfg.skin);
  WorkProfile work = Simulation::start_profile(cfg);  // (as a run on several ranks places them)
  const int axis = Simulation::decomposition_axis(cfg);
  const WorkWeights weights = Simulation::work_weights(cfg);
  for (std::size_t i = 0; i < p.n_local; ++i)
    work.add(d.wrap(axis, p.coordinate(axis)[i]), weights(p.kind[i], p.material[i]));
  const SlabDecomposition s = SlabDecomposition::balanced(work, d, ranks, 0, cut * (1.0 + 1e-9), axis);
  const double* c = p.coordinate(s.axis);
  std::vector<std::size_t> fluid(std::size_t(ranks), 0), solid(std::size_t(ranks), 0),
      halo(std::size_t(ranks), 0);
  std::vector<double> share(std::size_t(ranks), 0.0);  // (each rank's work, WorkWeights)
  double total_work = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const double v = d.wrap(s.axis, c[i]);
    const int o = s.owner(v);
    (p.kind[i] == Kind::fluid ? fluid : solid)[std::size_t(o)] += 1;
    const double w = weights(p.kind[i], p.material[i]);
    share[std::size_t(o)] += w;
    total_work += w;
    SlabDecomposition t = s;  // (what this particle's rank sends across its faces)
    t.rank = o;
    if (t.lower() >= 0 && v < t.lo() + cut) ++halo[std::size_t(t.lower())];
    if (t.upper() >= 0 && v >= t.hi() - cut) ++halo[std::size_t(t.upper())];
  }
  const double bytes = double(sim.memory_bytes()) / double(std::max<std::size_t>(p.n_local, 1));
  std::string cuts, shares, works;
  std::size_t largest = 0;
  json = {{"count", ranks}, {"axis", std::string(1, "xyz"[s.axis])}, {"cuts", nlohmann::json::array()},
          {"per_rank", nlohmann::json::array()}};
  for (int r = 0; r < ranks; ++r) {
    const std::size_t k = std::size_t(r);
    if (r > 0) json["cuts"].push_back(s.bounds[k]);
    json["per_rank"].push_back({{"rank", r},
                                {"fluid", fluid[k]},
                                {"solid", solid[k]},
                                {"ghosts", halo[k]},
                                {"work_share", total_work > 0 ? share[k] / total_work : 0.0}});
    if (r > 0) cuts += fmt::format("{}{:.6g}", r > 1 ? ", " : "", s.bounds[k]);
    shares += fmt::format("{}{} + {} ({} ghosts)", r ? "; " : "", fluid[k], solid[k], halo[k]);
    works += fmt::format("{}{:.3f}", r ? " / " : "", total_work > 0 ? share[k] / total_work : 0.0);
    largest = std::max(largest, fluid[k] + solid[k] + halo[k]);
  }
  // Uneven slabs (each at least the search radius wide, so a short axis or water in few
  // layers cannot be split evenly): the busiest rank sets the pace of all.
  {
    std::size_t no_fluid = 0, n_fluid = 0;
    double most = 0;
    for (int r = 0; r < ranks; ++r) {
      n_fluid += fluid[std::size_t(r)];
      most = std::max(most, total_work > 0 ? share[std::size_t(r)] / total_work : 0.0);
    }
    for (int r = 0; r < ranks && n_fluid > 0; ++r) no_fluid += fluid[std::size_t(r)] == 0;
    const double ratio = most * ranks;  // (the busiest share over the mean)
    if (ratio > 1.25 || no_fluid > 0)
      warn(fmt::format("{}: on {} ranks the slabs along {} share the work unevenly as built ({} of the whole{}): "
                       "the busiest rank has {:.2f} times the mean, and the run goes at its pace (the slabs are "
                       "cut again as the water moves, but each stays at least the search radius {:.3g} m wide); "
                       "fewer ranks or another run.decomposition_axis may use them better",
                       cfg.file, ranks, "xyz"[s.axis], works,
                       no_fluid ? fmt::format("; {} of the ranks get no fluid", no_fluid) : std::string(), ratio, cut));
  }
  out += fmt::format("ranks: {} slabs along {}, cut at {} m\n", ranks, "xyz"[s.axis], cuts);
  out += fmt::format("per rank (fluid + solid, and the ghosts from its neighbours): {}\n", shares);
  std::string porous;  // (the porous weight, when the case has a porous material)
  for (std::size_t m = 0; m < cfg.materials.size() && porous.empty(); ++m)
    if (cfg.materials[m].porous) porous = fmt::format(", porous solid {:.3g}", weights(Kind::solid, std::uint16_t(m)));
  out += fmt::format("work per rank (fluid 1, inert solid {:.2g}{} per particle): {} of the whole\n",
                     double(WorkWeights::kSolidWeight), porous, works);
  out += fmt::format("memory per rank: {:.3g} GiB for the largest share as built (the slabs are cut "
                     "again when the water gathers on some ranks), and in each process on top of it the "
                     "program itself (the memory line's MB) and the 20-23 MB an MPI process costs by itself; "
                     "each rank builds (or reads from a checkpoint) only its slab's particles, and snapshots "
                     "and checkpoints are written part by part, so no rank holds the whole set\n",
                     bytes * double(largest) / (1 << 30));
  json["memory_bytes_largest_rank"] = whole(bytes * double(largest));
  // (the steps below are timed on this one process: the ranks' rate is measured, not modelled)
  const int threads = omp_get_max_threads();
  out += fmt::format("run time on {} ranks: the estimate below is one process's on {} thread{} (on a 2-core "
                     "machine 2 ranks of 1 thread ran at 0.84-0.98 times the rate of one process on 2 threads: "
                     "README, \"On several processes\")\n",
                     ranks, threads, threads == 1 ? "" : "s");
  return out;
}
}  // namespace

namespace {
// check --json's "time_step": the step as built, whether fixed, what sets it (the text's
// words), and the limits (seconds, times time.dt_safety; null where none applies): the
// acoustic 0.25 (h/3)/c and viscous rho0 h^2/(9 mu) limits of the Navier-Stokes step and
// the Richards exchange's bound at the initial state.
nlohmann::json time_step_report(const CaseConfig& cfg, double dt, const std::string& origin, bool porous_matrix,
                                double richards_bound) {
  const TimeStepLimits l{cfg.h, cfg.c, cfg.mu, cfg.dt_safety};
  auto seconds = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json limits = {{"acoustic", cfg.navier_stokes ? seconds(cfg.dt_safety * l.acoustic()) : nlohmann::json()},
                           {"viscous", cfg.navier_stokes ? seconds(cfg.dt_safety * l.viscous(cfg.rho0)) : nlohmann::json()},
                           {"richards", porous_matrix ? seconds(richards_bound) : nlohmann::json()}};
  return {{"dt", dt}, {"fixed", cfg.dt_fixed.has_value()}, {"origin", cfg.dt_fixed ? "time.dt (fixed)" : origin},
          {"limits", limits}};
}
// check --json's "run_time": the estimate's range in seconds (low = high where the text gives
// one figure) and the text's qualification ("" for none).
nlohmann::json run_time_report(double low, double high, std::string note) {
  note.erase(0, note.find_first_not_of(' '));
  return {{"low_seconds", low}, {"high_seconds", high}, {"note", note}};
}

// check --json's file: "-" is stdout (the text then went to stderr), else written atomically.
void write_check_json(const std::string& path, const nlohmann::json& j) {
  const std::string text = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  if (path == "-") {
    std::fputs(text.c_str(), stdout);
    std::fflush(stdout);
  } else {
    try {
      write_file_atomic(path, text);
    } catch (const std::runtime_error& e) {
      throw OutputWriteError(e.what());  // (exit 5, as analyze's outputs)
    }
  }
}
}  // namespace

int check_case(const std::string& case_path, const std::vector<std::string>& overrides, int threads,
               int ranks, const std::string& json_path) {
  // (with --json -, the JSON alone on stdout: the text goes to stderr)
  FILE* const text = json_path == "-" ? stderr : stdout;
  nlohmann::json report;
  // The JSON, once every figure and warning is in (every successful end of the check).
  auto finish = [&]() {
    report["warnings"] = warnings_said();
    if (!json_path.empty()) write_check_json(json_path, report);
    return 0;
  };
  if (threads > 0) omp_set_num_threads(threads);
  // (what the process holds before the case is read: its code and libraries, which the
  // memory figures below, of the particles and their structures, leave out)
  const double program_bytes = double(peak_rss_bytes());
  try {
    CaseConfig cfg = load_case(case_path, overrides);
    throw_initial_state_error(cfg);
    add_run_warnings(cfg);
    for (const auto& w : cfg.warnings) warn(w);
    const auto t0 = Clock::now();
    Simulation sim(cfg);
    if (const std::string w = sim.held_heads_warning(); !w.empty()) warn(w);
    for (const std::string& w : sim.drainage_warnings()) warn(w);
    for (const std::string& w : sim.matrix_source_warnings()) warn(w);
    const double build_s = seconds_since(t0);
    // Time a few real steps (fewer for big cases) for an honest estimate on this machine.
    const std::size_t n = sim.particles().n_local;
    // (with a source, 2 at least: the rebuild an insertion forces comes at the next step)
    int steps = n > 2'000'000 ? (cfg.inflows.empty() ? 1 : 2) : 3;
    // A sub-cycled Richards stage (physics.richards_every = N, or "auto": at most
    // kRichardsAutoMaxSteps) runs once a cycle: time a whole short cycle, so that its cost is
    // in the estimate.
    const std::uint64_t cycle = cfg.richards_every == CaseConfig::kRichardsEveryAuto
                                    ? std::uint64_t(Simulation::kRichardsAutoMaxSteps)
                                    : cfg.richards_every;
    if (cfg.navier_stokes && cycle <= std::uint64_t(Simulation::kRichardsAutoMaxSteps))
      steps = std::max(steps, int(cycle));
    // The case as built, as `pfsph run` starts it (the timing steps below may insert
    // particles: those count in the inflow lines further down).
    const Diagnostics d = sim.diagnostics();
    const double dt_built = sim.dt(), memory_built = double(sim.memory_bytes());
    const double richards_bound_built = sim.richards_dt_bound();  // (check --json's time_step.limits)
    const std::string dt_origin = cfg.dt_fixed ? std::string() : sim.time_step_origin();  // (of dt_built)
    const std::string decomposition = ranks > 1 ? decomposition_report(sim, ranks, report["ranks"]) : std::string();
    double step_seconds = 0;
    for (int s = 0; s < steps; ++s) {
      const auto t1 = Clock::now();
      sim.step();
      step_seconds += seconds_since(t1);
      // The run's own test after every step (the time step among it): a case that fails it
      // at once would stop there.
      if (const Health h = sim.check_health(); !h.ok)
        throw std::runtime_error(fmt::format("{}: a run would stop at step {} (t = {:.6g} s): {}", case_path,
                                             sim.step_count(), sim.time(), h.reason));
    }
    const double per_step = step_seconds / steps;
    // The steps above start from rest and seldom rebuild the neighbour structure; a fast flow
    // rebuilds every few steps (and an empty grid's rebuild costs most): one step timed with a
    // rebuild gives the bound.
    double rebuild_step = 0;
    if (cfg.navier_stokes && n > 0 && n <= 2'000'000) {
      sim.rebuild_at_next_step();
      const auto t1 = Clock::now();
      sim.step();
      rebuild_step = seconds_since(t1);
      if (const Health h = sim.check_health(); !h.ok)
        throw std::runtime_error(fmt::format("{}: a run would stop at step {} (t = {:.6g} s): {}", case_path,
                                             sim.step_count(), sim.time(), h.reason));
    }
    // (what the first steps build, as the Richards part's pair list, counts too)
    const double memory_now = std::max(memory_built, double(sim.memory_bytes()));
    // (a run takes at least one step: Runner::done; it stops at whichever limit comes first)
    double steps_to_end = cfg.t_end > 0 ? std::max(1.0, std::ceil(cfg.t_end / dt_built - 1e-3)) : 0;
    if (cfg.t_end > 0 && cfg.dt_fixed && !cfg.dt_schedule.empty()) {
      // A fixed step that varies in time: counted as the run takes them (each step the value
      // at its start; the end reached within a thousandth of a step), up to 1e8 steps, the
      // rest at the last step's value.
      double t = 0, dt = piecewise_linear(cfg.dt_schedule, 0.0);
      std::uint64_t k = 0;
      for (; k < 100000000 && cfg.t_end - t > 1e-3 * dt; ++k) {
        t += dt;
        dt = piecewise_linear(cfg.dt_schedule, t);
      }
      steps_to_end = std::max(1.0, double(k) + std::max(0.0, std::ceil((cfg.t_end - t) / dt - 1e-3)));
    }
    if (cfg.t_end > 0 && !cfg.dt_fixed && (!cfg.c_schedule.empty() || !cfg.mu_schedule.empty())) {
      // "auto" with c or mu varying in time: the acoustic and viscous limits follow their
      // schedules; the force limit stays the first step's where it set that step (rho0 for
      // the smallest density), counted up to 1e8 steps as above.
      auto c_at = [&](double t) { return cfg.c_schedule.empty() ? cfg.c : piecewise_linear(cfg.c_schedule, t); };
      auto mu_at = [&](double t) { return cfg.mu_schedule.empty() ? cfg.mu : piecewise_linear(cfg.mu_schedule, t); };
      auto limits = [&](double t) {
        const TimeStepLimits l{cfg.h, c_at(t), mu_at(t), cfg.dt_safety};
        return cfg.dt_safety * std::min(l.acoustic(), l.viscous(cfg.rho0));
      };
      const double force = dt_built < 0.999 * limits(0.0) ? dt_built : std::numeric_limits<double>::infinity();
      double t = 0, dt = std::min(force, limits(0.0));
      std::uint64_t k = 0;
      for (; k < 100000000 && cfg.t_end - t > 1e-3 * dt; ++k) {
        t += dt;
        dt = std::min(force, limits(t));
      }
      steps_to_end = std::max(1.0, double(k) + std::max(0.0, std::ceil((cfg.t_end - t) / dt - 1e-3)));
    }
    const double total_steps = cfg.max_steps ? (cfg.t_end > 0 ? std::min(double(cfg.max_steps), steps_to_end)
                                                              : double(cfg.max_steps))
                                             : steps_to_end;
    // (porous particles, not a porous material alone: a case may define one no body uses)
    const bool porous_matrix = sim.richards_active();
    std::fprintf(text, "case: %s (%s)\n", case_path.c_str(), cfg.name.c_str());
    report["case"] = case_path;
    report["name"] = cfg.name;
    report["particles"] = {{"fluid", d.n_fluid}, {"solid", d.n_solid}, {"total", d.n_fluid + d.n_solid}};
    report["memory"] = {{"bytes_per_particle", memory_now / double(std::max<std::size_t>(n, 1))},
                        {"bytes", whole(memory_now)},
                        {"program_bytes", whole(program_bytes)},
                        {"peak_rss_bytes", peak_rss_bytes()}};
    report["time_step"] = time_step_report(cfg, dt_built, dt_origin, porous_matrix, richards_bound_built);
    std::fprintf(text, "particles: %zu fluid, %zu solid, %zu total\n", d.n_fluid, d.n_solid, d.n_fluid + d.n_solid);
    for (const std::string& line : describe_file_bodies(cfg)) std::fprintf(text, "%s\n", line.c_str());
    // [[matrix_source]]: the free porous particles each shares its rate among (the run
    // refuses a source with none)
    for (std::size_t k = 0; k < cfg.matrix_sources.size(); ++k) {
      const MatrixSourceSpec& m = cfg.matrix_sources[k];
      const double count = sim.matrix_source_particles()[k];
      // (the flux density over the box's area across gravity: what a soil physicist quotes)
      const double area = matrix_source_area(cfg, m);
      const std::string flux =
          area > 0 ? fmt::format(" (a flux of {:.4g} m/s, {:.4g} mm/h, over the box's {:.4g} m^2 across gravity)",
                                 std::abs(m.rate) / area, std::abs(m.rate) / area * 3.6e6, area)
                   : std::string();
      // (a schedule: its range, as fluxes where the area is known; a storm may start at 0)
      std::string varies;
      if (!m.rate_schedule.empty()) {
        double lo = m.rate, hi = m.rate;  // (piecewise linear: its extremes are at its points)
        for (const auto& pt : m.rate_schedule) lo = std::min(lo, pt.second), hi = std::max(hi, pt.second);
        varies = area > 0 ? fmt::format(" at t = 0 (its rate varies in time, from {:.4g} to {:.4g} mm/h)",
                                        lo / area * 3.6e6, hi / area * 3.6e6)
                          : fmt::format(" at t = 0 (its rate varies in time, from {:.4g} to {:.4g} m^3/s)", lo, hi);
      }
      std::fprintf(text, "matrix source '%s': %s %.6g m^3/s%s%s over %.0f free porous particles (%.4g m^3/s each)\n",
                   m.name.c_str(), m.rate >= 0 ? "gives" : "takes", std::abs(m.rate), flux.c_str(), varies.c_str(),
                   count, m.rate / count);
      report["matrix_source"].push_back({{"name", m.name}, {"particles", std::uint64_t(count)}, {"rate", m.rate},
                                         {"area", area}, {"flux", area > 0 ? nlohmann::json(m.rate / area) : nlohmann::json()},
                                         {"rate_varies", !m.rate_schedule.empty()}, {"psi_min", m.psi_min}});
    }
    std::fprintf(text, "memory: %.0f bytes/particle, %.3g GiB in all, and %.0f MB for the program itself (peak RSS so "
                "far %.3g GiB)\n",
                memory_now / double(std::max<std::size_t>(n, 1)), memory_now / (1 << 30), program_bytes / 1e6,
                double(peak_rss_bytes()) / (1 << 30));
    // (a forgotten [gravity] leaves g along -y, across a column laid out along z)
    std::fprintf(text, "gravity: g = [%g, %g, %g] m/s^2%s\n", cfg.g.x, cfg.g.y, cfg.g.z,
                !cfg.g_given ? " (the default: the case gives no gravity.g)"
                : cfg.g_schedule[0].empty() ? ""
                                            : " at t = 0 (gravity.g varies in time)");
    std::fprintf(text, "time step: %.4e s (%s)\n", dt_built,
                cfg.dt_fixed ? "fixed" : ("from the constraints: " + dt_origin).c_str());
    if (cfg.dt_fixed && porous_matrix && sim.richards_dt_bound() < 1e299) {
      // A fixed step beyond the Richards bound is split into at most kRichardsMaxPieces
      // pieces (Simulation::apply_richards); beyond that many bounds each piece exceeds it,
      // and past about 1.84 times it (h = 3.42 dx) the explicit update is unstable.
      // (the saturated matrix's bound needs a second build: in Richards-only mode, where the
      // step is that bound's and such cases are small, and only for a step beyond the initial
      // bound (wetting lowers it 10 to 30 times, not 1000); a coupled case's fixed step is the
      // Navier-Stokes one, far below 1000 bounds, and may hold millions of solids)
      const double bound0 = sim.richards_dt_bound();
      const double bound_wet = cfg.navier_stokes || *cfg.dt_fixed <= bound0
                                   ? bound0
                                   : std::min(bound0, saturated_matrix_bound(cfg));
      const double most = double(Simulation::kRichardsMaxPieces) * bound_wet, dt = *cfg.dt_fixed;
      if (dt > most)
        warn(fmt::format("{}: time.dt = {:g} s is {:.3g} times the Richards exchange's step bound "
                     "{} ({:.4g} s, physics.richards_dt_safety = {:g} of the monotone limit): a step is split into at "
                     "most {} pieces, each then {:.3g} times the bound (the update goes unstable beyond about {:.3g} "
                     "times it at h = 3.42 dx); give time.dt = {:.3g} s or less, or \"auto\"",
                     case_path, dt, dt / bound_wet,
                     bound_wet < bound0 ? "of the matrix saturated throughout" : "at the initial state", bound_wet,
                     cfg.richards_dt_safety, Simulation::kRichardsMaxPieces, dt / most, 1.84 / cfg.richards_dt_safety,
                     most));
    }
    {
      // Empty space costs too: every rebuild visits every cell of the neighbour grid.
      Domain dom;
      for (int a = 0; a < 3; ++a) {
        dom.lo[a] = cfg.lo[a];
        dom.hi[a] = cfg.hi[a];
      }
      // Empty space, not small cells: a lattice filling the grid would have
      // (cut/dx)^3 / (8 x 2 x 2) particles a cell, so the threshold of 50 cells a particle
      // is taken relative to that where a small h makes the cells fine (h < 3.2 dx).
      const double cut = cfg.h * (1.0 + cfg.skin);
      const double cells = CellGrid::cells_for(dom, cut);
      const double dense_cells_per_particle = 32.0 * std::pow(cfg.dx / cut, 3);
      const double filled = double(n) * dense_cells_per_particle / cells;  // (the lattice's share of the grid)
      if (cells > 1e6 && cells > 50.0 * std::max(1.0, dense_cells_per_particle) * double(std::max<std::size_t>(n, 1)))
        warn(fmt::format("{}: the neighbour grid has {:.3g} cells for {} particles "
                     "(the domain is mostly empty: the particles fill {:.2g} % of it); every rebuild "
                     "visits each cell: a domain closer to the bodies runs faster and needs less memory",
                     case_path, cells, n, 100.0 * filled));
    }
    for (const BodySpec& b : cfg.bodies) {
      if (b.shape != "fracture") continue;
      // Walls of solid particles at rest hold no slip about 0.65 dx behind the gap's boundary
      // (docs/validation.md section 19, study poiseuille-flow): between flat walls the mean
      // velocity of saturated flow is 1 + 6 d/b + 6 (d/b)^2 times the parallel-plate law's.
      // (measured at h = 3.42 dx only: at another h the factor is not printed)
      const double b_ap = b.fracture.aperture, d = 0.65 * cfg.dx;
      const FractureSpec& fs = b.fracture;
      const bool rough = fs.roughness != "flat" || (fs.walls == "independent" && fs.facing_roughness != "flat");
      if (fs.walls == "independent" && rough) {
        // The local aperture, wall 2's bottom less wall 1's top along w, on the height nodes:
        // independent walls open and close, and where they come within a particle spacing no
        // particle passes (mated ones keep b everywhere).
        const FractureShape shape(fs, cfg.dx);
        const int nu = std::max(1, int(std::lround(fs.width / cfg.dx)));
        const int nv = std::max(1, int(std::lround(fs.length / cfg.dx)));
        double sum = 0, least = std::numeric_limits<double>::infinity();
        std::size_t closed = 0, tight = 0;
        for (int k = 0; k < nv; ++k)
          for (int i = 0; i < nu; ++i) {
            const double u = (i + 0.5) * cfg.dx, v = (k + 0.5) * cfg.dx;
            const double a = shape.wall2_bottom(u, v) - shape.wall1_top(u, v);
            sum += a;
            least = std::min(least, a);
            closed += a <= 0 ? 1 : 0;
            tight += a < cfg.dx ? 1 : 0;
          }
        const double nodes = double(nu) * double(nv);
        std::fprintf(text, "fracture '%s': nominal aperture %.4g m = %.3g dx between independent rough walls; the local "
                    "aperture (wall 2's bottom less wall 1's top, on %.0f height nodes) has mean %.4g m and least "
                    "%.4g m, under dx (no particle passes) on %.3g %% of the nodes, closed (the walls touch or "
                    "cross) on %.3g %%\n",
                    b.name.c_str(), b_ap, b_ap / cfg.dx, nodes, sum / nodes, least, 100.0 * tight / nodes,
                    100.0 * closed / nodes);
        if (closed > 0)
          warn(fmt::format("{}: fracture '{}': the independent walls touch or cross on {:.3g} % of "
                       "the fracture (local aperture down to {:.4g} m, aperture = {:.4g} m, delta = {:.4g} m): water passes "
                       "only around those contacts; a larger aperture or a smaller delta keeps the gap open",
                       case_path, b.name, 100.0 * closed / nodes, least, b_ap, fs.delta));
      } else if (std::abs(cfg.h / cfg.dx - 3.42) < 0.05) {
        std::fprintf(text, "fracture '%s': aperture %.4g m = %.3g dx%s; saturated flow between flat walls of solid "
                    "particles at this resolution carries about %.3g times the parallel-plate flux (no slip "
                    "0.65 dx inside each wall at h = 3.42 dx; docs/validation.md, poiseuille-flow%s)\n",
                    b.name.c_str(), b_ap, b_ap / cfg.dx, rough ? " everywhere (mated rough walls)" : "",
                    1.0 + 6.0 * d / b_ap + 6.0 * d * d / (b_ap * b_ap),
                    rough ? "; measured for flat walls only" : "");
      } else {
        std::fprintf(text, "fracture '%s': aperture %.4g m = %.3g dx%s\n", b.name.c_str(), b_ap, b_ap / cfg.dx,
                    rough ? " everywhere (mated rough walls)" : "");
      }
    }
    if (ranks > 1) std::fputs(decomposition.c_str(), text);
    std::fprintf(text, total_steps < 1e15 ? "steps to the end: %.0f\n" : "steps to the end: %.3g\n", total_steps);
    report["steps_to_end"] = whole(total_steps);  // (a run ends within 1e-3 dt of time.end)
    if (cfg.snapshot_every > 0 && total_steps > 0) {
      // Output volume: a snapshot at each multiple of snapshot_every, at most one a step.
      const double snapshots = 2.0 + total_steps * std::min(1.0, dt_built / cfg.snapshot_every);
      if (cfg.snapshot_every < dt_built || snapshots > 10000) {
        const std::vector<SnapshotField> water = snapshot_water_fields(cfg);
        const double kSnapshotBytesPerParticle =
            double(snapshot_file_bytes(1000000, water) - snapshot_file_bytes(0, water)) / 1e6;
        const double written = double(d.n_fluid) + (cfg.write_solids_every_snapshot ? double(d.n_solid) : 0.0);
        warn(fmt::format("{}: output.snapshot_every = {:g} s {}: about {:.3g} snapshots "
                     "of {:.3g} MB, {:.3g} GB in all",
                     case_path, cfg.snapshot_every,
                     cfg.snapshot_every < dt_built
                         ? fmt::format("is below the time step ({:.4g} s), so every step writes one", dt_built)
                         : "writes more than 10000 snapshots",
                     snapshots, written * kSnapshotBytesPerParticle / 1e6,
                     snapshots * written * kSnapshotBytesPerParticle / 1e9));
      }
    }
    {
      // Disk: the snapshots (the first with every solid; later ones with every solid or, by
      // default, the porous ones only) and the checkpoints (the last two kept), at the fluid
      // there is now plus, with inflows, what they add before outflows remove any.
      const std::vector<SnapshotField> water = snapshot_water_fields(cfg);
      std::size_t porous_solids = 0;
      const Particles& pt = sim.particles();
      for (std::size_t i = 0; i < pt.n_local; ++i)
        porous_solids += pt.kind[i] == Kind::solid && cfg.materials[pt.material[i]].porous ? 1 : 0;
      porous_solids = std::size_t(sim.comm().sum(std::uint64_t(porous_solids)));
      const double t_end_est = sim.time() + total_steps * dt_built;
      double added_mean = 0, added_end = 0;
      if (!cfg.inflows.empty() && cfg.navier_stokes && total_steps > 0) {
        constexpr int kSamples = 64;
        const double now = inflow_particles(cfg, sim.time(), dt_built);
        for (int k = 0; k < kSamples; ++k)
          added_mean += inflow_particles(cfg, sim.time() + (k + 0.5) / kSamples * (t_end_est - sim.time()), dt_built) - now;
        added_mean = std::max(0.0, added_mean / kSamples);
        added_end = std::max(0.0, inflow_particles(cfg, t_end_est, dt_built) - now);
      }
      const double later_solids = cfg.write_solids_every_snapshot ? double(d.n_solid) : double(porous_solids);
      const double snapshots =
          cfg.snapshot_every > 0 && total_steps > 0 ? 2.0 + total_steps * std::min(1.0, dt_built / cfg.snapshot_every) : 0.0;
      const double first = double(snapshot_file_bytes(d.n_fluid + d.n_solid, water));
      const double later = double(snapshot_file_bytes(std::uint64_t(double(d.n_fluid) + added_mean + later_solids), water));
      const double snap_total = snapshots > 0 ? first + (snapshots - 1) * later : 0.0;
      const double meta = double(sim.engine_state().size() + sim.richards_state().size()) + 65536.0;
      const double ckpt = double(checkpoint_file_bytes(std::uint64_t(double(n) + added_end), std::uint64_t(meta)));
      const bool two = cfg.checkpoint_every > 0 && total_steps >= double(cfg.checkpoint_every);
      auto size = [](double b) {
        return b >= 1e9 ? fmt::format("{:.3g} GB", b / 1e9) : fmt::format("{:.3g} MB", b / 1e6);
      };
      std::fprintf(text, "disk: %s%s; checkpoints of about %s (%s), about %s in all%s\n",
                  snapshots > 0 ? fmt::format("about {:.0f} snapshots, {} for the first{}", snapshots, size(first),
                                              snapshots > 1.5 ? fmt::format(", {} each after it", size(later)) : "")
                                        .c_str()
                                : "no snapshots (output.snapshot_every = 0)",
                  snapshots > 1.5 && !cfg.write_solids_every_snapshot && later_solids < double(d.n_solid)
                      ? " (the solids in the first only, output.solids_every_snapshot = false)"
                      : "",
                  size(ckpt).c_str(), two ? "the last two kept" : "one, at the end", size(snap_total + (two ? 2 : 1) * ckpt).c_str(),
                  cfg.inflows.empty() ? "" : " (with the inflows' water, before outflows remove any)");
      report["disk"] = {{"snapshots", whole(snapshots)},
                        {"first_snapshot_bytes", whole(snapshots > 0 ? first : 0.0)},
                        {"snapshot_bytes", whole(snapshots > 1.5 ? later : 0.0)},
                        {"checkpoint_bytes", whole(ckpt)},
                        {"checkpoints_kept", two ? 2 : 1},
                        {"total_bytes", whole(snap_total + (two ? 2 : 1) * ckpt)}};
    }
    if (const auto keys = time_dependent_keys(cfg); !keys.empty()) {
      std::string list;
      for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
      std::fprintf(text, "time-dependent: %s\n", list.c_str());
    }
    std::fprintf(text, "measured: %.3g s per step on %d thread%s (%.3g particle-steps/s); building took %.3g s\n",
                per_step, omp_get_max_threads(), omp_get_max_threads() == 1 ? "" : "s", double(n) / per_step,
                build_s);
    report["measured"] = {{"seconds_per_step", per_step},
                          {"threads", omp_get_max_threads()},
                          {"particle_steps_per_s", double(n) / per_step},
                          {"build_seconds", build_s},
                          {"rebuild_step_seconds", rebuild_step > 0 ? nlohmann::json(rebuild_step) : nlohmann::json()}};
    if (rebuild_step > 1.2 * per_step && total_steps > 0)
      std::fprintf(text, "a step that rebuilds the neighbour structure: %.3g s (%.2g times); if every step did (fast flow, "
                  "a sparse grid): %s to the end\n",
                  rebuild_step, rebuild_step / per_step, human_seconds(total_steps * rebuild_step).c_str());
    if (!cfg.navier_stokes && !cfg.dt_fixed && total_steps > 0) {
      // The Richards-only step is the exchange's stability bound, which shrinks where the
      // matrix wets (k_r rises, C_m falls to rho g S_s): a column wetted from a held head
      // took 10 times the initial state's steps (tests/data/e2e-column.toml to 300 s: 9535
      // against 940; tests/cli_plausibility_test.sh (8c)). The bound
      // of the matrix saturated throughout (psi = 0, K_s at its schedule's largest) is
      // that of the wetted state, so both are printed.
      const double dt_wet = saturated_matrix_bound(cfg);
      if (dt_wet < 0.99 * dt_built) {
        double wet_steps = cfg.t_end > 0 ? std::max(1.0, std::ceil(cfg.t_end / dt_wet - 1e-3)) : total_steps;
        if (cfg.max_steps) wet_steps = std::min(wet_steps, double(cfg.max_steps));
        std::fprintf(text, "time step of the matrix saturated throughout: %.4e s (%.0f steps to the end)\n", dt_wet,
                    wet_steps);
        report["time_step"]["saturated_matrix_dt"] = dt_wet;
        report["saturated_matrix_steps_to_end"] = whole(wet_steps);
        report["run_time"] = run_time_report(total_steps * per_step, wet_steps * per_step,
                                             "from the initial state's time step to the matrix saturated throughout");
        std::fprintf(text, "estimated run time: %s at the initial state's time step to %s saturated throughout (the "
                    "Richards-only step follows the matrix's state: it shrinks where the matrix wets, towards the "
                    "saturated bound, and grows where it dries, so a run may also take fewer steps)\n",
                    human_seconds(total_steps * per_step).c_str(), human_seconds(wet_steps * per_step).c_str());
      } else {
        std::fprintf(text, "estimated run time: %s (at the initial state's time step)\n",
                    human_seconds(total_steps * per_step).c_str());
        report["run_time"] = run_time_report(total_steps * per_step, total_steps * per_step, "at the initial state's time step");
      }
      return finish();
    }
    // (the estimate is to time.end or time.max_steps; the fluid may run out before)
    const char* may_stop =
        cfg.stop_when_no_fluid ? " (to the end; less if the fluid runs out first: time.stop_when_no_fluid)" : "";
    // A coupled case's Richards stage runs more often as the matrix wets (its stable step
    // shrinks as K rises): the initial dry state's cost is the least (cases/droplet-imbibition
    // to 0.3 s, 1 thread: 28 s estimated, 32.6 s run, 25.7 of them in the Richards stage).
    const char* wetting = porous_matrix && cfg.navier_stokes
                              ? " or more (at the initial state: the Richards stage runs more often as the matrix "
                                "wets; `run` prints the rate as it goes)"
                              : "";
    if (cfg.inflows.empty() || !cfg.navier_stokes || total_steps <= 0) {
      // (the steps timed rebuild nothing; water that falls or flows fast rebuilds the neighbour
      // structure on most steps: cases/fracture-smooth-small.toml, 1 thread, rebuilt on 514
      // of its 878 steps and took about twice the steps' estimate; so the range, where a
      // rebuild costs more)
      const std::string upto = rebuild_step > 1.2 * per_step && total_steps > 0 && total_steps * per_step < 1e9
                                   ? " to " + human_seconds(total_steps * rebuild_step) +
                                         " (no step to every step rebuilding the neighbour structure)"
                                   : std::string();
      std::fprintf(text, "estimated run time: %s%s%s%s\n", human_seconds(total_steps * per_step).c_str(), upto.c_str(),
                  wetting, may_stop);
      report["run_time"] = run_time_report(total_steps * per_step,
                                           upto.empty() ? total_steps * per_step : total_steps * rebuild_step,
                                           std::string(upto.empty() ? "" : "no step to every step rebuilding the "
                                                                           "neighbour structure") +
                                               wetting + may_stop);
      return finish();
    }
    // With inflows the fluid grows during the run and with it the cost of a step and the
    // memory: the steps timed above carry the particles there are now; the water added by
    // time t costs the fluid's measured price per particle-step on top, averaged over the
    // run (and held in memory at the end).
    // (the run ends at the first of time.end and time.max_steps, as "steps to the end" says:
    // a generous max_steps beside time.end had sized the inflow by the step limit alone)
    const double t_run = !cfg.max_steps ? cfg.t_end
                         : cfg.t_end > 0 && double(cfg.max_steps) >= steps_to_end
                             ? cfg.t_end
                             : double(cfg.max_steps) * sim.dt();
    // (from the case as built: the timing steps' insertions are among them)
    const double dt_run = sim.dt();
    bool capped = false;
    for (const auto& f : cfg.inflows) {
      // The largest rate of the source (its schedule is linear between its points).
      double q_max = 0;
      for (const auto& pt : f.schedule) q_max = std::max(q_max, pt.second);
      const double per_step = q_max * dt_run / (cfg.dx * cfg.dx * cfg.dx), sites = inflow_box_sites(f);
      if (per_step > sites) {
        capped = true;
        warn(fmt::format("{}: inflow '{}' requests up to {:.3g} particles a step "
                     "(inflow.{}.Q up to {:.3g} m^3/s at dt = {:.4g} s), more than the {:.0f} sites of its "
                     "box, the most it can place in one step: it will insert less and fall behind "
                     "(run.json: shortfall_steps, deficit_volume); is Q in m^3/s?",
                     case_path, f.name, per_step, f.name, q_max, dt_run, sites));
      }
    }
    const double added_end = inflow_particles(cfg, t_run, dt_run);
    constexpr int kSamples = 256;
    double added_mean = 0;
    for (int k = 0; k < kSamples; ++k)
      added_mean += inflow_particles(cfg, (k + 0.5) / kSamples * t_run, dt_run) - inflow_particles(cfg, sim.time(), dt_run);
    added_mean = std::max(0.0, added_mean / kSamples);
    const FluidCost fc = measure_fluid_cost(cfg);
    const double mem_end = memory_now + std::max(0.0, added_end) * fc.bytes_per_particle;
    std::fprintf(text, "inflow: adds up to %.4g fluid particles by the end (the requested volume Q t / V0%s, "
                "before outflows remove any): %.4g particles, %.3g GiB then\n",
                std::max(0.0, added_end),
                capped ? ", at most the box's sites every step: less than requested" : "",
                double(n) + std::max(0.0, added_end), mem_end / (1 << 30));
    std::fprintf(text, "fluid cost: %.3g s per fluid particle-step on %d thread%s (%.3g bytes each), "
                "measured on a periodic block of %zu fluid particles that rebuilds every step\n",
                fc.seconds_per_particle_step, omp_get_max_threads(), omp_get_max_threads() == 1 ? "" : "s",
                fc.bytes_per_particle, fc.particles);
    std::fprintf(text, "estimated run time: %s (%s for the particles there are now, %s for the %.3g "
                "added on average)%s%s\n",
                human_seconds(total_steps * (per_step + added_mean * fc.seconds_per_particle_step)).c_str(),
                human_seconds(total_steps * per_step).c_str(),
                human_seconds(total_steps * added_mean * fc.seconds_per_particle_step).c_str(), added_mean, wetting,
                may_stop);
    const double with_inflow = total_steps * (per_step + added_mean * fc.seconds_per_particle_step);
    report["run_time"] = run_time_report(with_inflow, with_inflow, std::string(wetting) + may_stop);
    report["inflow"] = {{"added_particles_by_end", std::max(0.0, added_end)},
                        {"particles_at_end", double(n) + std::max(0.0, added_end)},
                        {"memory_bytes_at_end", whole(mem_end)},
                        {"added_particles_mean", added_mean},
                        {"capped_by_sites", capped},
                        {"fluid_seconds_per_particle_step", fc.seconds_per_particle_step},
                        {"fluid_bytes_per_particle", fc.bytes_per_particle}};
    return finish();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "pfsph: error: out of memory while checking %s: the case needs more memory "
                 "than this machine gives (a larger particles.dx or a smaller domain needs less)\n",
                 case_path.c_str());
    return 2;
  } catch (const OutputWriteError& e) {  // (--json not written: exit 5)
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 5;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace pfsph

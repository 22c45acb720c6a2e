#pragma once
// The resolved parameter set of a case: what a case file (docs/case-format.md) says, with
// every default filled in. Plain data; parsed by case_file.cpp, echoed into run.json and the
// checkpoint, consumed by Simulation and the geometry builders. SI units throughout.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/vec3.hpp"
#include "physics/pair_conductivity.hpp"
#include "physics/wall_rules.hpp"

namespace pfsph {

// A scalar given as a piecewise-linear function of simulated time (docs/case-format.md,
// "Time-dependent values"): through the points (t_k, v_k), t strictly increasing, constant
// before the first point and after the last. Empty: the value is constant.
using TimeSeries = std::vector<std::pair<double, double>>;

inline double piecewise_linear(const TimeSeries& s, double t) {
  if (s.empty()) return 0.0;
  if (t <= s.front().first) return s.front().second;
  if (t >= s.back().first) return s.back().second;
  std::size_t k = 1;
  while (s[k].first <= t) ++k;  // s[k-1].first <= t < s[k].first
  const auto& [t0, v0] = s[k - 1];
  const auto& [t1, v1] = s[k];
  const double v = v0 + (v1 - v0) * (t - t0) / (t1 - t0);
  if (std::isfinite(v) && std::isfinite(t1 - t0)) return v;
  // (times or values near the largest double: t1 - t0 or v1 - v0 overflowed; halves do not)
  const double f = (0.5 * t - 0.5 * t0) / (0.5 * t1 - 0.5 * t0);
  return (1.0 - f) * v0 + f * v1;
}

struct SolidMaterial {
  std::string name;
  double s_sf = 0.0;  // solid–fluid pairwise-force strength (spec §3), N; with a schedule, its value now
  TimeSeries s_sf_schedule{};  // s_sf(t) (e.g. Eq. 6.27's ramp); empty: constant
  // Porous matrix (Richards domain, spec §4, physics/richards.hpp); impermeable when false.
  bool porous = false;
  double theta_s = 0.0;             // saturated water content (porosity)
  double theta_r = 0.0;             // residual water content
  double K_s[3] = {0.0, 0.0, 0.0};  // saturated hydraulic conductivity (diagonal), m/s
  TimeSeries K_s_schedule{};        // K_s(t) of an isotropic material; empty: constant
  double S_s = 0.0;                 // specific storage, 1/Pa
  double vg_alpha = 0.0;            // van Genuchten alpha, 1/m
  double vg_n = 0.0;                // van Genuchten n (> 1); m = 1 - 1/n
};

// Initial water of a porous body (spec §4): a water content Theta, or a head
// psi(r) = psi + psi_gradient . (r - psi_origin); fixed_head keeps the body's heads fixed
// (a constant-head boundary, Chapter 6.3.1). A fixed head may follow psi(t) at psi_origin
// (psi_schedule): the held heads are then psi(t) + psi_gradient . (r - psi_origin).
struct BodyWater {
  // The keys below were read: a solid body of a porous material (which must give them), or a
  // file body without kind that gives them for its porous particles.
  bool given = false;
  bool theta_given = false;
  double theta = 0.0;      // initial water content (Theta_r < theta <= Theta_s)
  double psi = 0.0;        // head at psi_origin, m: the initial one, or psi(t) of a schedule
  TimeSeries psi_schedule{};  // psi(t) of a fixed-head body; empty: constant
  int held_group = -1;     // held() bodies: index among them, in file order (Particles::head_fixed)
  Vec3 psi_gradient;       // m/m
  Vec3 psi_origin;         // m
  bool fixed_head = false;
  // A free-drainage boundary (unit gradient): the body's particles take, at every Richards
  // stage, the kernel-weighted mean head of their porous neighbours, so the head does not
  // change across the boundary and water leaves at K(psi) (sim/richards_coupling.cpp).
  bool free_drainage = false;
  // A boundary body: its particles are not updated by the exchange, and the water they
  // give or take is counted in water_boundary_in (Particles::head_fixed).
  bool held() const { return fixed_head || free_drainage; }
};

// A height-field surface: solid fills  y_local < S(x_local, z_local)  down to a thickness,
// in a frame rotated by `inclination_deg` about the z axis (0 = horizontal, flow along +x
// downhill when gravity points -y).  Parameters follow Chapter 4.5 / spec §6.
struct SurfaceSpec {
  std::string type = "flat";  // flat | bars | blocks | sinusoidal | dual-sinusoidal | self-affine
  double base = 0.0;          // y of the nominal surface top (m) in the local frame
  double thickness = 0.0;     // solid depth below the lowest point of S (m); 0 = 5 dx
  double H = 0.0;             // bar/block height (m)
  double l = 0.0;             // bar/block width (m)
  double d = 0.0;             // gap between bars/blocks (m)
  double A = 0.0;             // sinusoid magnitude (m)
  double T = 0.0;             // sinusoid period (m)
  double inclination_deg = 0; // rotation of the surface about the z axis
  std::string bars_along = "z";  // bars: long axis along "z" (default) or "x"
  // self-affine (geometry/self_affine.hpp): S = base + h, h periodic over the body's lateral
  // extent with one node per lattice spacing, zero mean and max |h| = delta.
  double zeta = 0.0;             // Hurst exponent, 0 < zeta < 1
  double delta = 0.0;            // largest displacement from the mean plane (m)
  std::uint64_t seed = 0;        // random seed of the height field
  double dx = 0.0;               // height-node spacing (m); the case reader sets particles.dx
};

// A planar fracture (geometry/fracture.hpp, Chapter 5): two solid walls with an aperture
// between their nominal planes. Local frame (u, v, w) at `origin`: u along global x (the
// width, across the flow), v along the fracture plane (up-dip; the flow runs towards -v),
// w normal to the walls. At inclination 0 (a vertical fracture) v = global y and w = global
// z; inclination_deg = phi tilts the plane about the x axis, from the vertical:
//   v = (y - o.y) cos phi - (z - o.z) sin phi,   w = (y - o.y) sin phi + (z - o.z) cos phi.
// Wall 1 ("floor" when tilted) fills  back_1 <= w < h_1(u, v), wall 2 fills
// aperture + h_2(u, v) <= w < back_2, with flat backs (backing = "flat": back_1 =
// -(delta_1 + thickness), back_2 = aperture + delta_2 + thickness) or backs that follow the
// surface at depth `thickness` (backing = "follow"),
// for 0 <= u < width, 0 <= v < length. h = 0 on a flat wall, a self-affine field otherwise
// (max |h| = delta); walls = "mated": h_2 = h_1 (the facing wall is the first one shifted by
// the aperture, uniform gap, Fig. 5.1); "independent": h_2 from its own seed.
struct FractureSpec {
  Vec3 origin;                   // m, local (0, 0, 0): lower corner of the aperture
  double width = 0.0;            // m, along x
  double length = 0.0;           // m, along v
  double aperture = 0.0;         // b, m, between the nominal wall planes
  double thickness = 0.0;        // m, solid depth of each wall below its lowest point / surface
  std::string backing = "flat";  // flat | follow (see above)
  double inclination_deg = 0.0;  // phi from the vertical, degrees, -90..90
  std::string walls = "mated";   // mated | independent
  std::string roughness = "flat";         // wall 1 (and 2 when mated): flat | self-affine
  std::string facing_roughness = "flat";  // wall 2 when independent
  double zeta = 0.0;             // self-affine: Hurst exponent
  double delta = 0.0;            // self-affine: max |h|, m
  std::uint64_t seed = 0;        // wall 1 height field
  std::uint64_t facing_seed = 0; // wall 2 height field (independent)
};

// shape = "file": particles read from a LAMMPS data, CSV or XYZ file (io/particle_files.hpp).
struct ParticleFileSpec {
  std::string path;              // as written in the case file
  std::string resolved;          // relative to the case file's directory
  std::string format = "auto";   // auto | lammps | csv | xyz
  // File type label -> "fluid" or a [[material]] name (empty: see docs/case-format.md).
  std::vector<std::pair<std::string, std::string>> types;
  bool kind_given = false;       // `kind` (and `material`) set: every particle gets them
  bool velocity_given = false;   // `velocity` set: it replaces the file's velocities
  Vec3 offset;                   // m, added to every position
};

struct BodySpec {
  std::string name;
  std::string kind = "fluid";   // fluid | solid
  std::string shape = "box";    // box | sphere | cylinder | surface | fracture | file
  std::string material;         // solid bodies: a [[material]] name
  std::uint16_t material_index = 0;
  // box: the box (m); surface: lateral extent in x and z (local frame; y unused, the solid's
  // depth is set by the surface). Both default to the domain's lo/hi when the case file
  // omits them. Unused for spheres and cylinders.
  Vec3 lo, hi;
  Vec3 center;                  // sphere centre / the middle of a cylinder's axis (m)
  double radius = 0.0;          // sphere / cylinder radius (m)
  int axis = 1;                 // cylinder: its axis, 0 = x, 1 = y, 2 = z
  double length = 0.0;          // cylinder: length along the axis (m)
  Vec3 velocity;                // initial velocity (m/s)
  SurfaceSpec surface;          // shape = surface
  BodyWater water;              // porous solid bodies: initial water, constant head
  FractureSpec fracture;        // shape = fracture
  ParticleFileSpec file;        // shape = file
  // What to do with lattice sites an earlier body already took: "error" (default) or "skip"
  // (e.g. walls given as a box around a fluid block: the walls skip the fluid's sites).
  std::string overlap = "error";
  int source_line = 0;          // line of the [[body]] table in the case file (for errors)
};

struct DampingSpec {
  double until = 0.0;  // s; damping active for t < until
  double rate = 0.0;   // 1/s; velocities multiplied by exp(-rate dt) each step
};

// A region of space (inflow/outflow, src/sim/inflow_outflow.hpp): an axis-aligned box
// lo <= r < hi, or the half-space on one side of a plane normal to an axis.
struct RegionSpec {
  std::string shape = "box";   // box | plane
  Vec3 lo, hi;                 // box corners, m
  int axis = 1;                // plane: 0 = x, 1 = y, 2 = z
  double position = 0.0;       // plane: coordinate of the plane on `axis`, m
  bool below = true;           // plane: the region is r[axis] < position (else > position)
  bool contains(Vec3 r) const {
    if (shape == "plane") return below ? r[axis] < position : r[axis] > position;
    return r.x >= lo.x && r.x < hi.x && r.y >= lo.y && r.y < hi.y && r.z >= lo.z && r.z < hi.z;
  }
};

// [[inflow]]: fluid particles inserted in a box so that the inserted volume follows the
// integral of Q(t) (the thesis's LAMMPS `fix pour`).
struct InflowSpec {
  std::string name;
  Vec3 lo, hi;                 // insertion box, m
  // Q(t) in m^3/s: piecewise linear through (t, Q) points, constant beyond the first and last
  // (a constant Q is one point). Simulation times, s.
  std::vector<std::pair<double, double>> schedule;
  double start = 0.0;          // s; nothing is requested before start
  double end = 1e300;          // s; nor after end
  Vec3 velocity;               // initial velocity of inserted particles, m/s
  double min_distance = 0.0;   // m; no inserted particle closer than this to any other
  double spacing = 0.0;        // m; insertion lattice spacing
  double jitter = 0.0;         // random offset of a site per axis, fraction of spacing
  // Site order: "layers" fills the box layer by layer from its downstream face (random
  // within a layer), so new particles join the stream; "random" tries all sites at random.
  std::string fill = "layers";
  // Particles are inserted in groups of `batch` (a drop of that many) once that many are
  // owed: a slow source then drips drops instead of lone particles.
  int batch = 1;
  Vec3 downstream;             // unit vector: velocity's direction, else gravity's; 0: none
  // "pour": particles inserted on free sites (the thesis's fix pour); "buffer": an inlet
  // buffer, layers of particles moved through the box at the speed that delivers Q and
  // released at its downstream face (InflowOutflow::drive). A buffer's downstream is along
  // an axis: buffer_axis (0-2) and buffer_sign (+1 or -1).
  std::string mode = "pour";
  int buffer_axis = 0, buffer_sign = 1;
  // The name of a fracture body, or "": sites only inside that fracture's open gap
  // (h_1 <= w < b + h_2 in its frame), so a box spanning a rough aperture's wander next to
  // walls with backing = "follow" does not fill the empty space beside the walls.
  std::string within;
  int source_line = 0;

  // Insertion lattice sites along `axis`: lo + (i + 1/2) spacing below hi. The case reader
  // and the source count them here, so they agree. Clamped far beyond any usable lattice.
  int sites_along(int axis) const {
    const double n = std::ceil((hi[axis] - lo[axis]) / spacing - 0.5 - 1e-9);
    return n > 2e9 ? 2000000000 : std::max(0, int(n));
  }
};

// [[outflow]]: fluid particles inside the region are removed at the end of every step.
struct OutflowSpec {
  std::string name;
  RegionSpec region;
  int source_line = 0;
};

// [[matrix_source]]: water added to (rate > 0: rain, irrigation) or taken from (rate < 0:
// evaporation, pumping) the porous matrix, spread evenly over the free porous particles whose
// centres lie in the box (lo <= r <= hi; not those of a fixed_head or free_drainage body):
// each of the N such particles of all ranks gets rate/N (sim/richards_coupling.cpp).
// Extraction stops at a particle's storage at psi_min. Boxes of two sources do not overlap.
struct MatrixSourceSpec {
  std::string name;
  Vec3 lo, hi;            // m
  double rate = 0.0;      // m^3/s at t = 0 (the constant rate without a schedule)
  TimeSeries rate_schedule{};  // rate(t), m^3/s; empty: constant
  double psi_min = -1e6;  // m: extraction takes no particle below its storage at this head
  int source_line = 0;
  double rate_at(double t) const { return rate_schedule.empty() ? rate : piecewise_linear(rate_schedule, t); }
  // The volume requested over [a, b], m^3: the exact integral of the piecewise-linear rate.
  double volume(double a, double b) const {
    if (!(b > a)) return 0.0;
    if (rate_schedule.empty()) return rate * (b - a);
    double v = 0, t0 = a;
    for (const auto& pt : rate_schedule) {
      if (pt.first <= t0) continue;
      const double t1 = std::min(pt.first, b);
      v += 0.5 * (rate_at(t0) + rate_at(t1)) * (t1 - t0);
      t0 = t1;
      if (t0 >= b) break;
    }
    if (t0 < b) v += 0.5 * (rate_at(t0) + rate_at(b)) * (b - t0);
    return v;
  }
  bool contains(double x, double y, double z) const {
    return x >= lo.x && x <= hi.x && y >= lo.y && y <= hi.y && z >= lo.z && z <= hi.z;
  }
};

struct CaseConfig {
  std::string file;   // path of the case file
  std::string name = "case";
  bool name_given = false;  // [case] name is in the file (else `name` is the file's stem)
  std::string description;
  // Keys given that have no effect with the switches chosen (a term turned off, e.g. by a
  // --set): legal, but said, once, by run and check.
  std::vector<std::string> warnings;
  // What only the initial state makes wrong (a body's velocity beyond stop.max_mach c): the
  // message, refused by a new run, check and export (throw_initial_state_error), not by a restart,
  // whose particles come from its checkpoint, nor by analyze (a later leg's c may be lower).
  std::string initial_state_error;

  // [domain]
  Vec3 lo, hi;
  bool periodic[3] = {false, false, false};
  // A fluid particle more than cut/2 outside a closed side: "stop" the run (lost particle) or
  // "remove" it (counted as escaped).
  std::string escape = "stop";

  // [particles]
  double dx = 0.0;     // lattice spacing, m
  double h = 0.0;      // kernel support radius (cut-off), m
  double rho0 = 1000.0;

  // [fluid]
  double c = 0.0;      // speed of sound, m/s
  double gamma = 7.0;
  // Pressures below this are raised to it (Pa); -inf: the plain Tait EOS (the dissertation).
  double pressure_floor = -1e300;
  double mu = 1.296e-3;  // dynamic viscosity, Pa s; with a schedule, its value now
  TimeSeries mu_schedule;    // mu(t); empty: constant
  TimeSeries c_schedule;     // c(t); empty: constant
  double s_ff = 0.0;     // fluid–fluid pairwise-force strength, N; with a schedule, its value now
  TimeSeries s_ff_schedule;  // s_ff(t); empty: constant

  // [[material]]
  std::vector<SolidMaterial> materials;

  // [physics] switches (named terms)
  bool pairwise_force = true;
  bool wall_treatment = true;
  double wall_omega = 1.0;   // spec §3: push-back distance factor
  TimeSeries wall_omega_schedule;  // wall_omega(t); empty: constant
  WallVelocity wall_velocity = WallVelocity::invert;  // what the correction does to v
  WallPenetration wall_penetration = WallPenetration::proximity_ratio;  // whom it corrects
  // false: Richards-only mode (no fluid particles; no density, momentum or motion; the
  // time step is the Richards bound, physics/richards.hpp)
  bool navier_stokes = true;
  double richards_dt_safety = 0.5;  // factor on the Richards time-step bound (<= 1 monotone)
  PairConductivity richards_pair_conductivity = PairConductivity::arithmetic;  // spec §4
  // Coupled runs: the Richards stage every N-th step, over the N steps' time (the step obeys
  // dt <= bound / N); 1 = every step. 0 = "auto": the stage runs once the time since its
  // last update would reach its own bound, or after kRichardsAutoMaxSteps steps
  // (Simulation::step).
  std::uint64_t richards_every = 1;
  static constexpr std::uint64_t kRichardsEveryAuto = 0;

  // [gravity]
  Vec3 g{0, -9.81, 0};       // with a schedule, its value now
  bool g_given = false;      // gravity.g is in the case (check says when the default -y holds)
  TimeSeries g_schedule[3];  // g_x(t), g_y(t), g_z(t) on the same times; empty: constant

  // [time]
  double t_end = 0.0;
  std::uint64_t max_steps = 0;   // 0 = unlimited
  std::optional<double> dt_fixed;  // with a schedule, its value now
  TimeSeries dt_schedule;          // a fixed step that varies in time; empty: constant
  double dt_safety = 1.0;        // multiplies the three constraints
  // The run ends after the first step that leaves no fluid particle (absorbed, drained or
  // removed) while no source will add one before the end (InflowOutflow::will_inject).
  bool stop_when_no_fluid = false;

  // [run]
  DampingSpec damping;
  double skin = 0.05;           // neighbour-search skin as a fraction of h (with skin_auto: the least)
  bool skin_auto = false;       // run.skin = "auto": the skin follows the flow (Simulation::auto_skin)
  std::uint64_t seed = 1;
  int decomposition_axis = -1;  // several ranks: the axis cut into slabs (0-2); -1: the longest

  // [output]
  double snapshot_every = 0.0;             // s; 0 = only first and last
  std::uint64_t series_every = 50;         // steps
  std::uint64_t checkpoint_every = 5000;   // steps; 0 = only on signal and at the end
  bool write_solids_every_snapshot = true;

  // [stop]
  double max_compression = 3.0;  // (rho - rho0)/rho0 above which the run stops (blow-up)
  double max_mach = 10.0;        // a fluid speed above max_mach c stops the run (blow-up)

  std::vector<BodySpec> bodies;
  std::vector<InflowSpec> inflows;
  std::vector<OutflowSpec> outflows;
  std::vector<MatrixSourceSpec> matrix_sources;
};

// Sets every scheduled value of `c` (docs/case-format.md, "Time-dependent values") to its
// value at time t and says what changed: pairwise-force strengths, the engine scalars (c, mu,
// wall_omega), conductivities. Gravity, a fixed time.dt and held heads (a fixed-head body's
// psi; the step sets its particles every time, sim/time_dependent.cpp) are set too. Used by the time step
// (sim/time_dependent.cpp) and by analyses of a snapshot at its time.
struct ScheduleChanges {
  bool strengths = false, physics = false, conductivity = false;
};
inline ScheduleChanges evaluate_schedules(CaseConfig& c, double t) {
  ScheduleChanges ch;
  auto update = [t](double& value, const TimeSeries& s, bool& changed) {
    if (s.empty()) return;
    const double now = piecewise_linear(s, t);
    if (now != value) value = now, changed = true;
  };
  update(c.s_ff, c.s_ff_schedule, ch.strengths);
  for (SolidMaterial& m : c.materials) update(m.s_sf, m.s_sf_schedule, ch.strengths);
  for (int a = 0; a < 3; ++a)
    if (!c.g_schedule[a].empty()) c.g[a] = piecewise_linear(c.g_schedule[a], t);
  update(c.c, c.c_schedule, ch.physics);
  update(c.mu, c.mu_schedule, ch.physics);
  update(c.wall_omega, c.wall_omega_schedule, ch.physics);
  if (c.dt_fixed && !c.dt_schedule.empty()) *c.dt_fixed = piecewise_linear(c.dt_schedule, t);
  for (SolidMaterial& m : c.materials) {
    bool changed = false;
    update(m.K_s[0], m.K_s_schedule, changed);
    if (!changed) continue;
    m.K_s[1] = m.K_s[2] = m.K_s[0];
    ch.conductivity = true;
  }
  for (BodySpec& b : c.bodies)
    if (!b.water.psi_schedule.empty()) b.water.psi = piecewise_linear(b.water.psi_schedule, t);
  return ch;
}

}  // namespace pfsph

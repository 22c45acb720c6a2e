#pragma once
// The resolved parameter set of a case: what a case file (docs/case-format.md) says, with
// every default filled in. Plain data; parsed by case_file.cpp, echoed into run.json and the
// checkpoint, consumed by Simulation and the geometry builders. SI units throughout.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/vec3.hpp"

namespace pfsph {

struct SolidMaterial {
  std::string name;
  double s_sf = 0.0;  // solid–fluid pairwise-force strength (spec §3), N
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

struct BodySpec {
  std::string name;
  std::string kind = "fluid";   // fluid | solid
  std::string shape = "box";    // box | sphere | surface
  std::string material;         // solid bodies: a [[material]] name
  std::uint16_t material_index = 0;
  // box: the box (m); surface: lateral extent in x and z (local frame; y unused, the solid's
  // depth is set by the surface). Both default to the domain's lo/hi when the case file
  // omits them. Unused for spheres.
  Vec3 lo, hi;
  Vec3 center;                  // sphere centre (m)
  double radius = 0.0;          // sphere radius (m)
  Vec3 velocity;                // initial velocity (m/s)
  SurfaceSpec surface;          // shape = surface
  // What to do with lattice sites an earlier body already took: "error" (default) or "skip"
  // (e.g. walls given as a box around a fluid block: the walls skip the fluid's sites).
  std::string overlap = "error";
  int source_line = 0;          // line of the [[body]] table in the case file (for errors)
};

struct DampingSpec {
  double until = 0.0;  // s; damping active for t < until
  double rate = 0.0;   // 1/s; velocities multiplied by exp(-rate dt) each step
};

struct CaseConfig {
  std::string file;   // path of the case file
  std::string name = "case";
  std::string description;

  // [domain]
  Vec3 lo, hi;
  bool periodic[3] = {false, false, false};

  // [particles]
  double dx = 0.0;     // lattice spacing, m
  double h = 0.0;      // kernel support radius (cut-off), m
  double rho0 = 1000.0;

  // [fluid]
  double c = 0.0;      // speed of sound, m/s
  double gamma = 7.0;
  double mu = 1.296e-3;  // dynamic viscosity, Pa s
  double s_ff = 0.0;     // fluid–fluid pairwise-force strength, N

  // [[material]]
  std::vector<SolidMaterial> materials;

  // [physics] switches (named terms)
  bool pairwise_force = true;
  bool wall_treatment = true;
  double wall_omega = 1.0;   // spec §3: push-back distance factor

  // [gravity]
  Vec3 g{0, -9.81, 0};

  // [time]
  double t_end = 0.0;
  std::uint64_t max_steps = 0;   // 0 = unlimited
  std::optional<double> dt_fixed;
  double dt_safety = 1.0;        // multiplies the three constraints

  // [run]
  DampingSpec damping;
  double skin = 0.05;           // neighbour-search skin as a fraction of h
  std::uint64_t seed = 1;

  // [output]
  double snapshot_every = 0.0;             // s; 0 = only first and last
  std::uint64_t series_every = 50;         // steps
  std::uint64_t checkpoint_every = 5000;   // steps; 0 = only on signal and at the end
  bool write_solids_every_snapshot = true;

  // [stop]
  double max_compression = 3.0;  // (rho - rho0)/rho0 above which the run stops (blow-up)

  std::vector<BodySpec> bodies;
};

}  // namespace pfsph

#pragma once
// Case files (TOML, docs/case-format.md): parse, apply --set overrides, validate, fill
// defaults, and echo the resolved parameter set as JSON (run.json, checkpoints).
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/case_config.hpp"

namespace pfsph {

// Any problem with a case file or an override. what() is the complete, user-facing message:
// "<file>:<line>: key '<key>': expected ..., got ..." (or "<file>: --set k=v: ..." when the
// offending value came from an override).
struct CaseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads `path`, applies `overrides` ("dotted.key=value", value parsed as a TOML value; a bare
// word is taken as a string; "body.<name>.key" and "material.<name>.key" address array
// entries by name), validates everything and returns the resolved configuration.
// Throws CaseError.
// `warn_from`: the first override whose replacing of a whole table is warned of (a restart's
// own, after the run's earlier ones that overrides.txt gives again).
CaseConfig load_case(const std::string& path, const std::vector<std::string>& overrides = {},
                     std::size_t warn_from = 0);
// Throws cfg.initial_state_error (a CaseError), if there is one: for a new run, check and export.
void throw_initial_state_error(const CaseConfig& cfg);

// An initial speed beyond stop.max_mach times the sound speed c (the run would stop at its
// first step): the message's text, "" when the speed is within it (a body's velocity, a
// particle file's Velocities).
std::string too_fast(double speed, double max_mach, double c);

// The byte offset of the first byte of `text` that is not valid UTF-8 (a TOML text must be),
// or text.size() when all of it is. `--set` values and a run's overrides.txt are checked
// with it, so that the message names them rather than quoting the TOML parser.
std::size_t invalid_utf8_at(std::string_view text);

// `text` as a message may quote it: each control byte (below 0x20, and 0x7f: a NUL cut the
// message short, an ESC drove the terminal) and each byte that is not UTF-8 (of a binary
// file) becomes '?'. Every message that quotes user text (case.name, a particle file's token
// or type label) passes it through this.
std::string shown_text(std::string_view text);

// The full resolved parameter set, keyed like the case file's tables.
nlohmann::json case_to_json(const CaseConfig& cfg);

// The keys of cfg that vary in time ("Time-dependent values"), each with its number of
// schedule points, e.g. "body.held-bottom.psi (5 points)"; `pfsph check` lists them.
std::vector<std::string> time_dependent_keys(const CaseConfig& cfg);

// --- Geometry facts the validation needs; the geometry builders use the same definitions.

struct Box3 {
  Vec3 lo, hi;
};

// Frame of a surface body: the global frame rotated by inclination_deg about the z axis
// through (lo.x, base). Local x runs along the surface (downhill for a positive angle when
// gravity points -y), local y along its normal; local = global at inclination 0.
struct SurfaceFrame {
  explicit SurfaceFrame(const BodySpec& b);
  Vec3 to_local(Vec3 r) const;
  Vec3 to_global(Vec3 l) const;
  double x0, y0, cos_a, sin_a;
};

// Frame of a fracture body (FractureSpec in case_config.hpp): local (u, v, w) = (across the
// flow, up the fracture plane, normal to the walls), origin at fracture.origin, rotated by
// inclination_deg about the x axis. At inclination 0: u = x - o.x, v = y - o.y, w = z - o.z.
struct FractureFrame {
  explicit FractureFrame(const FractureSpec& f);
  Vec3 to_local(Vec3 r) const {
    const double dy = r.y - origin.y, dz = r.z - origin.z;
    return {r.x - origin.x, dy * cos_a - dz * sin_a, dy * sin_a + dz * cos_a};
  }
  Vec3 to_global(Vec3 l) const {
    return {origin.x + l.x, origin.y + l.y * cos_a + l.z * sin_a,
            origin.z - l.y * sin_a + l.z * cos_a};
  }
  Vec3 origin;
  double cos_a, sin_a;
};

// Largest displacement of fracture wall 1 or 2 from its nominal plane: delta when it is
// self-affine, else 0.
double fracture_wall_delta(const FractureSpec& f, int wall);

// Lowest / highest value of the height field S (local y, m). For a self-affine surface
// base -+ delta, known without generating it (max |h| = delta: one of the two is attained).
double surface_lowest(const SurfaceSpec& s);
double surface_highest(const SurfaceSpec& s);

// Axis-aligned box (global frame) holding every point of the body. For a surface: the local
// box lo.x..hi.x, (lowest - thickness)..highest, lo.z..hi.z rotated to the global frame; for
// a fracture its two walls' slab; for a file body everything (unknown before reading).
Box3 body_bounds(const BodySpec& b);

// For `run` and `check` (not `export`, whose walls alone are the point): a Navier-Stokes case
// without a fluid body or a source has no water to move. "" otherwise.
std::string no_water_warning(const CaseConfig& c);

}  // namespace pfsph

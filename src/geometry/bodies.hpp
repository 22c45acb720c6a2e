#pragma once
// Initial particles from the case's [[body]] sections, all on the one global lattice.
#include "core/particles.hpp"
#include "core/vec3.hpp"
#include "io/case_config.hpp"

#include <functional>
#include <string>
#include <vector>

namespace pfsph {

// Appends the particles of every body in file order (sites ordered x fastest, then y, z),
// each with its kind, material index and initial velocity. A site belongs to a body when it
// lies inside the body's shape (box: lo <= r < hi; sphere: |r - center| <= radius;
// cylinder: distance from the axis <= radius and -length/2 <= (r - center) along the axis
// < length/2; surface: see surfaces.hpp; fracture: see fracture.hpp); on periodic axes
// shapes wrap around. A file body (io/particle_files.hpp) adds the file's particles at their
// own positions (wrapped into the domain on periodic axes; outside it on a closed axis is an
// error), each taking the lattice cell it falls in. Throws CaseError when two bodies claim
// the same site or cell (unless the later one has overlap = "skip"), two particles of one
// file share a cell, or a body gets no site. body_end, when given, receives for each body
// the end of its particles (body i holds [body_end[i-1], body_end[i])). Cost: O(particles +
// rows of the bounding boxes); memory: the particles plus 2 bytes per site in the 4096-site
// pages bodies touch.
//
// With `keep`, only the particles keep.keep(kind, material, position) accepts are stored (a rank of
// several keeps its slab's); every particle is still made and checked, so the ids (the
// particle's number among all the case makes), the errors and each body's count are those of
// a whole build, and the stored ones come in the same order. keep.expected, when known, is
// how many will be kept (the arrays are reserved for that many); keep.warn false silences
// the warnings about particle files (printed once, by one rank's build).
struct BodyFilter {
  std::function<bool(Kind, std::uint16_t material, const Vec3&)> keep;  // (material 0 for fluid)
  std::size_t expected = 0;
  bool warn = true;
};
void build_bodies(const CaseConfig& cfg, Particles& p,
                  std::vector<std::size_t>* body_end = nullptr, const BodyFilter* keep = nullptr);

// Calls visit(kind, material, position) for every particle build_bodies would make, in its order,
// storing none (the slabs of several ranks are placed from this before each rank builds its
// own): the memory of a build without the particles.
// One line per file body (`shape = "file"`): how many particles of each of its file's types
// it made and what they became, e.g. "body 'walls' reads walls.data: type 1: 4800 'rock',
// type 2: 1600 fluid" (builds the bodies again, keeping none; no warnings). Empty without
// file bodies.
std::vector<std::string> describe_file_bodies(const CaseConfig& cfg);

void visit_bodies(const CaseConfig& cfg,
                  const std::function<void(Kind, std::uint16_t material, const Vec3&)>& visit);

// The shape test alone (global point r, no lattice), for tests and tools; dx is the lattice
// spacing (height-node spacing of fracture walls). It sets the shape up on every call (a
// rough surface generates its height field each time): for many points construct a
// SurfaceShape / FractureShape once instead. File bodies contain nothing.
bool inside_body(const BodySpec& b, Vec3 r, double dx = 0);

}  // namespace pfsph

#pragma once
// Initial particles from the case's [[body]] sections, all on the one global lattice.
#include "core/particles.hpp"
#include "core/vec3.hpp"
#include "io/case_config.hpp"

namespace pfsph {

// Appends the particles of every body in file order (sites ordered x fastest, then y, z),
// each with its kind, material index and initial velocity. A site belongs to a body when it
// lies inside the body's shape (box: lo <= r < hi; sphere: |r - center| <= radius; surface:
// see surfaces.hpp); on periodic axes shapes wrap around. Throws CaseError when two bodies
// claim the same site (unless the later one has overlap = "skip") or a body gets no site.
void build_bodies(const CaseConfig& cfg, Particles& p);

// The shape test alone (global point r, no lattice), for tests and tools. It sets the shape
// up on every call (a self-affine surface generates its height field each time): for many
// points construct a SurfaceShape once instead.
bool inside_body(const BodySpec& b, Vec3 r);

}  // namespace pfsph

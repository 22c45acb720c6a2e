#pragma once
// Wetting state of a droplet on a rough surface (dissertation Chapter 4.5-4.9, Table 4.2-4.3):
// Cassie (the liquid rests on the roughness tops, air in the gaps under it), Wenzel (the
// liquid fills the gaps) or between, from how much of the gaps under the droplet holds fluid.
//
// Pure geometry on plain positions, no I/O. The surface is horizontal (normal +y) with its
// roughness tops (bar or block tops, sinusoid crests) at y = top and its gap floors at
// y = top - depth. The lattice is the case's: sites at lattice_site + (i, j, k) dx.
//
//   droplet:   the largest cluster of the fluid (linked at 1.5 dx, minimum image on the
//              periodic axes of `periodic`), moved by whole periods so that it is contiguous
//              (unwrap_at_widest_gap: a droplet straddling a periodic face is one body).
//   footprint: the lattice columns (x, z) the droplet covers where it meets the roughness:
//              its particles in the top band top - dx <= y < top + dx (the top layer of the
//              roughness and the first fluid layer resting on it) are binned into columns; a
//              column lies in the footprint when it lies between the band's first and last
//              column of its x row and of its z column (so holes of a disordered layer are
//              filled, and a convex base is covered exactly). Not the contact-angle fit's base
//              radius: this needs no fit, and follows a base that is not round.
//   gap sites: the lattice sites of the footprint's columns strictly between the gap floors
//              and the tops (top - depth < y < top) that hold no solid particle, in columns
//              with a solid particle below the floors (a column beside the surface body is
//              open space, not a gap). Upper half: top - depth/2 <= y < top; lower half:
//              top - depth <= y < top - depth/2.
//   fill:      the droplet's particles whose nearest lattice site is one of a half's gap
//              sites, over that half's gap sites: ~1 when full at rho0 (the liquid is a little
//              denser; the layer of ~dx/2 kept clear at the walls makes it less). A particle
//              nearer a solid site (pressed into a block's top layer) is in no gap.
//   state:     wetting_state_of(fill of the lower half).
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "analysis/clusters.hpp"
#include "core/vec3.hpp"

namespace pfsph {

// The rule (validation/validate.py, state_of): the lower half of the gaps holds (almost) no
// liquid in a Cassie state, because the menisci spanning the gaps sag by the Laplace pressure
// only: a meniscus of width d under the pressure dP ~ 2 sigma / R of a droplet of radius R
// sags by about d^2 dP / (8 sigma) = d^2 / (4 R), 0.0125 mm = 0.25 dx for the d = 0.2 mm gaps
// under an R = 0.8 mm droplet at dx = 0.05 mm: less than one lattice layer, so it stays in
// the upper half. Liquid in the lower half has therefore entered the gaps; when the lower
// half is half full or more the droplet wets the floors (Wenzel).
constexpr double kCassieBelow = 0.1;  // fill_lower < 0.1: Cassie
constexpr double kWenzelFrom = 0.5;   // fill_lower >= 0.5: Wenzel; between: Cassie-Wenzel

// "Cassie", "Cassie-Wenzel" or "Wenzel" by the rule above (fill_lower not a number: throws
// std::invalid_argument).
std::string wetting_state_of(double fill_lower);

struct WettingStateOptions {
  double top = 0;    // y of the roughness tops, m
  double depth = 0;  // gap depth H, m: floors at top - depth (> 0)
  double dx = 0;     // lattice spacing, m (> 0)
  // A lattice site (a case's sites lie at domain.lo + (i + 1/2) dx).
  Vec3 lattice_site{0, 0, 0};
  // The periodic domain (its x and z; y is not used).
  PeriodicLengths periodic;
  double link = 0;  // cluster linking distance, m; 0 => 1.5 dx
};

// One half of the gaps under the droplet.
struct GapHalf {
  double y_lo = 0, y_hi = 0;  // the band, y_lo <= y < y_hi
  std::size_t n_fluid = 0;    // droplet particles at its gap sites (their nearest site)
  std::size_t n_sites = 0;    // gap sites in it, in the footprint
  double fill = std::numeric_limits<double>::quiet_NaN();  // n_fluid / n_sites (NaN without sites)
};

struct WettingState {
  std::size_t n_fluid = 0;     // fluid particles given
  std::size_t n_droplet = 0;   // in the droplet (the largest cluster)
  Vec3 centroid;               // the droplet's (unwrapped; inside the domain on a periodic axis)
  double lowest = 0;           // the droplet's lowest particle, y
  std::size_t n_contact = 0;   // droplet particles in the top band (they make the footprint)
  std::size_t n_columns = 0;   // footprint columns
  std::size_t n_gap_columns = 0;  // footprint columns holding at least one gap site
  // The footprint's extent: its columns' cell edges (unwrapped coordinates), m.
  double x_lo = 0, x_hi = 0, z_lo = 0, z_hi = 0;
  GapHalf upper, lower;
  std::size_t n_below_top = 0;  // droplet particles below y = top (anywhere)
  std::string state;            // wetting_state_of(lower.fill)
};

// Throws std::invalid_argument for bad options (dx <= 0, depth <= 0, a non-finite top or
// lattice site, a bad period) and std::runtime_error, in plain words without this function's
// name (the caller says which snapshot and surface), when there is no fluid, the droplet does
// not reach the top band (not landed), its footprint holds no gap site (a flat surface, or a
// base on one block's top), or the lower half holds no lattice layer (depth < 2 dx).
WettingState measure_wetting_state(const std::vector<Vec3>& fluid, const std::vector<Vec3>& solid,
                                   const WettingStateOptions& opt);

}  // namespace pfsph

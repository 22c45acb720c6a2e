#pragma once
// Static contact angle of a sessile droplet (dissertation §4.3.2, Eq. 4.16 and 4.18; Fig. 4.2).
//
// Pure geometry on plain positions, no I/O. The droplet is the largest connected cluster of the
// given fluid positions (linking distance 1.5 dx; across the periodic faces of `periodic`, by
// the minimum image; then its points alone are unwrapped, so other fluid covering the period
// does not split it). Two vertical slices through its centroid, one
// per horizontal axis, are cut; in each slice the outline particles are fitted with a circle and
//   theta = 90 deg + asin(l / R),
// where l is the signed distance from the circle centre to the surface plane (positive when the
// centre lies above it). This single formula is Eq. 4.16 with "+" for angles above 90 deg and
// "-" below. R is the fitted radius plus outline_offset (default dx/2, see below): without it
// the circle through the outline particle centres is about dx/2 short, which biases the angle
// by ~+3.5 deg at 150 deg for R = 16 dx (~+1 deg at 122.7 deg).
//
// Outline of a slice: among its particles at least min_height_above_surface above the surface,
// the leftmost and rightmost of every row of height dx and the topmost of every column of width
// dx (each is an extreme of the slice, hence on its outline); one pass drops fit outliers
// (residual > max(3 rms, dx)) and refits.
//
// surface_y is the solid surface itself (fluid particles sit at least ~dx/2 above it), not the
// centre line of the top wall-particle layer. For rough surfaces (§4.5) pass the nominal
// surface on top of the blocks: the effective angle is measured relative to it; fluid in the
// depressions below it belongs to the droplet but is not part of any outline.
#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "analysis/clusters.hpp"
#include "core/vec3.hpp"

namespace pfsph {

struct CircleFit {
  double cx = 0, cy = 0, R = 0;  // centre and radius
  double rms = 0;                // root mean square of the geometric residuals |p - c| - R
  std::size_t n = 0;             // number of points fitted
};

// Least-squares circle through 2-D points: the algebraic (Kasa) fit as the starting guess,
// refined by Gauss-Newton iterations on the geometric distance. Throws std::invalid_argument
// for fewer than 3 points or degenerate input (coincident or collinear points).
CircleFit fit_circle(const std::vector<std::array<double, 2>>& pts);

struct ContactAngleOptions {
  double surface_y = 0;  // height of the (nominal) solid surface along up_axis, m
  double dx = 0;         // initial particle spacing, m (must be > 0)
  double h = 0;          // smoothing length, m (informational; not used by the measurement)
  double slice_half_width = 0;          // slice |z - z_c| <= this; 0 => dx
  double min_height_above_surface = 0;  // ignore outline particles closer than this to the
                                        // surface (distorted contact-line region); 0 => dx
  std::string up_axis = "y";            // "x", "y" or "z": the surface normal
  // Distance from the outermost particle centres out to the free surface, added to the fitted
  // radius (and to the apex) before Eq. 4.16: a particle stands for a cell of size dx, so the
  // liquid ends about dx/2 beyond the outline centres. < 0 => dx/2; 0 => the raw circle through
  // the particle centres (as in the dissertation). The circle centre is not changed.
  double outline_offset = -1;
  // The periodic domain (its horizontal axes): the fluid is clustered across the periodic faces
  // (minimum image) and the droplet's points are unwrapped (unwrap_at_widest_gap), so a droplet
  // straddling a face is one cluster with its centroid inside it, as on a closed axis, whatever
  // other fluid lies elsewhere. A droplet that fills the period along a horizontal axis (a ridge
  // or film across it) has no outline in the plane along that axis: that plane is not fitted.
  PeriodicLengths periodic;
  // A lattice site (the case's sites lie at domain.lo + (i + 1/2) dx): the outline's column
  // bins are the lattice cells, their edges half a cell from the sites, so which column a
  // particle of a lattice droplet falls in does not depend on rounding (nor on the particles'
  // order). Not finite: the bins are anchored at the droplet's centroid + dx/4 on each axis
  // (a lattice droplet's centroid lies on a site or a cell face, never a quarter cell off).
  Vec3 lattice_site{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                    std::numeric_limits<double>::quiet_NaN()};
};

// With up_axis = "y" the "x" quantities come from the xy-plane slice and the "z" quantities from
// the zy-plane slice. For another up axis the two horizontal axes in the order x, y, z take the
// roles of x and z (up "z": x then y; up "x": y then z).
//
// A droplet filling the period along the "x" axis (fills_x: a ridge along a periodic x) has no
// angle in the "x" plane: theta_x_deg, epsilon_deg, fit_x's centre, radius and rms and
// base_radius_x are NaN, n_surface_x is 0, and theta_mean_deg is theta_z_deg alone; the same
// with x and z swapped.
// Filling both: std::runtime_error (a film has no contact angle).
struct ContactAngle {
  double theta_x_deg = 0, theta_z_deg = 0;  // Eq. 4.16 in each plane (NaN: not fitted)
  double theta_mean_deg = 0;                // arithmetic mean of the fitted planes
  double epsilon_deg = 0;                   // |theta_x - theta_z| (Eq. 4.18); NaN with one plane
  bool fills_x = false, fills_z = false;    // the droplet fills the period along that axis
  CircleFit fit_x, fit_z;  // raw fits through the outline particle centres, in (horizontal, up)
                           // coordinates of each plane (R without outline_offset)
  // Base radius sqrt(Rs^2 - l^2) with Rs = R + outline_offset (0 if the circle misses the plane):
  // the fitted circle's half chord at the surface plane, not a measured contact line. A poorly
  // conditioned fit (a few outline particles of a droplet 3-4 layers high) can put it far from
  // the fluid's real footprint (fit_reliability_warning).
  double base_radius_x = 0, base_radius_z = 0;
  // The droplet's measured footprint: half the extent, along each plane's horizontal axis, of its
  // particles less than kFootprintBand dx above surface_y (the whole droplet, not only the
  // slice), plus outline_offset. 0 when none lies that low (n_footprint = 0); NaN for a plane
  // not fitted (the droplet filling the period along its axis).
  double footprint_radius_x = 0, footprint_radius_z = 0;
  std::size_t n_footprint = 0;  // the droplet's particles less than kFootprintBand dx above surface_y
  double height = 0;  // apex: highest droplet particle above surface_y plus outline_offset, m
  std::size_t n_surface_x = 0, n_surface_z = 0;  // outline particles used in each fit
  double lowest = 0;  // the droplet's lowest particle along up_axis (a coordinate, not above surface_y), m
  double layers = 0;  // (highest particle - surface_y) / dx + 1/2: the droplet's height in lattice layers
};

// The band above the surface whose fluid is the footprint (its bottom layer sits ~dx/2 above
// the surface, the next ~1.5 dx: a hair less than 1.5 so that a lattice's second layer is out).
inline constexpr double kFootprintBand = 1.5 - 1e-6;
// Thresholds of fit_reliability_warning.
inline constexpr std::size_t kReliableOutline = 12;  // outline particles per plane
inline constexpr double kReliableLayers = 5;         // layers high (warned below 5 - 1/2)

// Empty when the fit looks sound; else one sentence saying why its theta and base radius may be
// far off, naming the plane and the figures: in a fitted plane with a base, the fitted base radius
// and the footprint differ by more than max(2 dx, 20 % of the footprint); fewer than
// kReliableOutline outline particles in a plane; the droplet fewer than ~kReliableLayers layers
// high. It suggests a finer dx or a larger droplet. opt as given to measure_contact_angle.
std::string fit_reliability_warning(const ContactAngle& a, const ContactAngleOptions& opt);

// The droplet measure_contact_angle fits (the largest cluster of the fluid linked across the
// periodic faces, its points unwrapped): its particle count, its lowest and highest particle along up_axis, its
// centroid (unwrapped: inside the domain on a periodic axis) and the largest |p - centroid| on
// each axis. For the messages of a failed fit (the plane above the droplet) and the checks of
// a given surface height. No fluid: n = 0. Throws std::invalid_argument as measure_contact_angle.
struct ContactAngleDroplet {
  std::size_t n = 0;
  double lowest = 0, top = 0;
  Vec3 centroid, half_extent;
};
ContactAngleDroplet contact_angle_droplet(const std::vector<Vec3>& fluid, const ContactAngleOptions& opt);

// Throws std::invalid_argument for bad options (dx <= 0, unknown up_axis, negative widths) and
// std::runtime_error when the droplet is empty or a slice has too few outline particles (the
// message in plain words, without this function's name or surface_y: the caller says which
// surface it measured against).
ContactAngle measure_contact_angle(const std::vector<Vec3>& fluid,
                                   const ContactAngleOptions& opt);

}  // namespace pfsph

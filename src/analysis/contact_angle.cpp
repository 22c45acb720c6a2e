#include "analysis/contact_angle.hpp"

#include "analysis/clusters.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace pfsph {

namespace {

// Solves the 3x3 system A x = b by Gaussian elimination with partial pivoting.
// Returns false when a pivot is negligible relative to the matrix scale.
bool solve3(std::array<std::array<double, 3>, 3> A, std::array<double, 3> b,
            std::array<double, 3>& x) {
  double scale = 0;
  for (const auto& row : A)
    for (double v : row) scale = std::max(scale, std::abs(v));
  if (!(scale > 0)) return false;
  for (int c = 0; c < 3; ++c) {
    int p = c;
    for (int r = c + 1; r < 3; ++r)
      if (std::abs(A[r][c]) > std::abs(A[p][c])) p = r;
    if (std::abs(A[p][c]) <= 1e-14 * scale) return false;
    std::swap(A[p], A[c]);
    std::swap(b[p], b[c]);
    for (int r = c + 1; r < 3; ++r) {
      const double f = A[r][c] / A[c][c];
      for (int k = c; k < 3; ++k) A[r][k] -= f * A[c][k];
      b[r] -= f * b[c];
    }
  }
  for (int c = 2; c >= 0; --c) {
    double s = b[c];
    for (int k = c + 1; k < 3; ++k) s -= A[c][k] * x[k];
    x[c] = s / A[c][c];
  }
  return true;
}

// Sum of squared geometric residuals of circle (a, b, r) over scaled points.
double circle_cost(const std::vector<std::array<double, 2>>& q, double a, double b, double r) {
  double s = 0;
  for (const auto& p : q) {
    const double d = std::hypot(p[0] - a, p[1] - b) - r;
    s += d * d;
  }
  return s;
}

// ---- droplet cluster -------------------------------------------------------------------------

// ---- outline of one slice ----------------------------------------------------------------------

// Outline particles of a 2-D blob given as (horizontal s, up u) points, all with u >= u0:
// the leftmost and rightmost point of every row of height dx, and the topmost point of every
// column of width dx. Each such point is an extreme of the blob along some axis, hence on its
// outline; rows sample the steep flanks (including overhangs for angles above 90 deg), columns
// the flat top. The surface below is never sampled (no column bottoms).
std::vector<std::array<double, 2>> slice_outline(const std::vector<std::array<double, 2>>& q,
                                                 double u0, double s0, double dx) {
  // (columns: cells of width dx centred on s0 + k dx)
  struct Ext {
    std::size_t lo, hi;
  };
  std::unordered_map<std::int64_t, Ext> rows;
  std::unordered_map<std::int64_t, std::size_t> cols;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const auto r = static_cast<std::int64_t>(std::floor((q[i][1] - u0) / dx));
    auto [it, fresh] = rows.try_emplace(r, Ext{i, i});
    if (!fresh) {
      if (q[i][0] < q[it->second.lo][0]) it->second.lo = i;
      if (q[i][0] > q[it->second.hi][0]) it->second.hi = i;
    }
    const auto c = static_cast<std::int64_t>(std::floor((q[i][0] - s0) / dx + 0.5));
    auto [jt, fresh_c] = cols.try_emplace(c, i);
    if (!fresh_c && q[i][1] > q[jt->second][1]) jt->second = i;
  }
  std::vector<char> take(q.size(), 0);
  for (const auto& [r, e] : rows) take[e.lo] = take[e.hi] = 1;
  for (const auto& [c, i] : cols) take[i] = 1;
  std::vector<std::array<double, 2>> out;
  for (std::size_t i = 0; i < q.size(); ++i)
    if (take[i]) out.push_back(q[i]);
  return out;
}

constexpr std::size_t kMinOutline = 6;

struct PlaneResult {
  CircleFit fit;
  double theta_deg = 0, base_radius = 0;
  std::size_t n = 0;
};

// One vertical plane: horizontal axis `ah`, slicing axis `as`, up axis `au`.
// `slice_period`: the period along the slicing axis where the droplet fills it (a ridge along
// it: the slice's distance is the minimum image), else 0.
PlaneResult measure_plane(const std::vector<Vec3>& drop, int ah, int as, int au, double cs, double bin_origin,
                          double slice_period, const ContactAngleOptions& opt, double half_width, double min_h,
                          double offset, const char* plane_name) {
  const double u0 = opt.surface_y + min_h;
  std::vector<std::array<double, 2>> q;
  for (const Vec3& p : drop) {
    double d = p[as] - cs;
    if (slice_period > 0) d -= slice_period * std::round(d / slice_period);
    if (std::abs(d) <= half_width && p[au] >= u0) q.push_back({p[ah], p[au]});
  }
  auto outline = slice_outline(q, u0, bin_origin, opt.dx);
  auto too_few = [&](std::size_t n) {
    return std::runtime_error(fmt::format(
        "only {} outline particles in the {} slice through the droplet's centroid (at least {} needed; {} of the "
        "slice's particles lie {:.4g} m or more above the surface)",
        n, plane_name, kMinOutline, q.size(), min_h));
  };
  if (outline.size() < kMinOutline) throw too_few(outline.size());

  CircleFit fit;
  try {
    fit = fit_circle(outline);
  } catch (const std::invalid_argument& e) {
    std::string why = e.what();  // (fit_circle's, without its name)
    if (why.rfind("fit_circle: ", 0) == 0) why.erase(0, 12);
    throw std::runtime_error(std::string("the ") + plane_name + " outline cannot be fitted with a circle (" + why +
                             ")");
  }
  // One pass of outlier rejection (e.g. an interior particle exposed by disorder).
  const double tol = std::max(3.0 * fit.rms, opt.dx);
  std::vector<std::array<double, 2>> kept;
  for (const auto& p : outline)
    if (std::abs(std::hypot(p[0] - fit.cx, p[1] - fit.cy) - fit.R) <= tol) kept.push_back(p);
  if (kept.size() < outline.size() && kept.size() >= kMinOutline) {
    try {
      fit = fit_circle(kept);
      outline.swap(kept);
    } catch (const std::invalid_argument&) {
      // keep the first fit
    }
  }

  PlaneResult res;
  res.fit = fit;
  res.n = outline.size();
  const double l = fit.cy - opt.surface_y;  // signed: > 0 when the centre is above the surface
  const double rs = fit.R + offset;         // radius of the free surface
  const double s = std::clamp(l / rs, -1.0, 1.0);
  res.theta_deg = 90.0 + std::asin(s) * 180.0 / std::numbers::pi;
  res.base_radius = std::abs(l) < rs ? std::sqrt(rs * rs - l * l) : 0.0;
  return res;
}

}  // namespace

CircleFit fit_circle(const std::vector<std::array<double, 2>>& pts) {
  const std::size_t n = pts.size();
  if (n < 3)
    throw std::invalid_argument("fit_circle: need at least 3 points, got " + std::to_string(n));
  double mx = 0, my = 0;
  for (const auto& p : pts) {
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]))
      throw std::invalid_argument("fit_circle: non-finite point");
    mx += p[0];
    my += p[1];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double s2 = 0;
  for (const auto& p : pts) s2 += (p[0] - mx) * (p[0] - mx) + (p[1] - my) * (p[1] - my);
  const double scale = std::sqrt(s2 / static_cast<double>(n));
  if (!(scale > 0)) throw std::invalid_argument("fit_circle: all points coincide");

  // Centred, scaled coordinates: mean 0, mean squared radius 1.
  std::vector<std::array<double, 2>> q(n);
  for (std::size_t i = 0; i < n; ++i) q[i] = {(pts[i][0] - mx) / scale, (pts[i][1] - my) / scale};

  // Kasa: u^2 + v^2 = 2a u + 2b v + c in least squares. With centred data the normal equations
  // decouple into a 2x2 system for (a, b), and c = mean(u^2 + v^2) = 1.
  double suu = 0, svv = 0, suv = 0, suz = 0, svz = 0;
  for (const auto& p : q) {
    const double z = p[0] * p[0] + p[1] * p[1];
    suu += p[0] * p[0];
    svv += p[1] * p[1];
    suv += p[0] * p[1];
    suz += p[0] * z;
    svz += p[1] * z;
  }
  const double nn = static_cast<double>(n);
  const double det = suu * svv - suv * suv;
  // suu + svv = n, so det / n^2 is a scale-free measure of spread across the best-fit line.
  if (det <= 1e-12 * nn * nn) throw std::invalid_argument("fit_circle: points are collinear");
  double a = 0.5 * (suz * svv - svz * suv) / det;
  double b = 0.5 * (svz * suu - suz * suv) / det;
  double r = std::sqrt(1.0 + a * a + b * b);

  // Gauss-Newton on the geometric residuals d_i = |q_i - c| - r, with step halving.
  double cost = circle_cost(q, a, b, r);
  for (int it = 0; it < 50 && cost > 0; ++it) {
    std::array<std::array<double, 3>, 3> JtJ{};
    std::array<double, 3> Jtd{};
    for (const auto& p : q) {
      const double ex = p[0] - a, ey = p[1] - b;
      const double d = std::hypot(ex, ey);
      if (d == 0) continue;
      const std::array<double, 3> J = {-ex / d, -ey / d, -1.0};
      const double res = d - r;
      for (int k = 0; k < 3; ++k) {
        Jtd[k] += J[k] * res;
        for (int m = 0; m < 3; ++m) JtJ[k][m] += J[k] * J[m];
      }
    }
    std::array<double, 3> step{};
    if (!solve3(JtJ, {-Jtd[0], -Jtd[1], -Jtd[2]}, step)) break;
    double t = 1.0;
    bool improved = false;
    for (int k = 0; k < 30; ++k, t *= 0.5) {
      const double c2 = circle_cost(q, a + t * step[0], b + t * step[1], r + t * step[2]);
      if (c2 <= cost) {
        a += t * step[0];
        b += t * step[1];
        r += t * step[2];
        improved = c2 < cost;
        cost = c2;
        break;
      }
    }
    const double stepn = t * std::sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]);
    if (!improved || stepn < 1e-13 * (1.0 + r)) break;
  }

  CircleFit f;
  f.cx = mx + scale * a;
  f.cy = my + scale * b;
  f.R = scale * std::abs(r);
  f.rms = scale * std::sqrt(cost / nn);
  f.n = n;
  return f;
}

namespace {

// The checked options' up axis (0, 1, 2); std::invalid_argument for bad options.
int checked_up_axis(const ContactAngleOptions& opt) {
  if (!(opt.dx > 0) || !std::isfinite(opt.dx))
    throw std::invalid_argument("measure_contact_angle: dx must be positive");
  if (!std::isfinite(opt.surface_y))
    throw std::invalid_argument("measure_contact_angle: surface_y must be finite");
  if (!std::isfinite(opt.outline_offset))
    throw std::invalid_argument("measure_contact_angle: outline_offset must be finite");
  if (opt.slice_half_width < 0 || opt.min_height_above_surface < 0)
    throw std::invalid_argument(
        "measure_contact_angle: slice_half_width and min_height_above_surface must be >= 0");
  if (opt.up_axis == "x") return 0;
  if (opt.up_axis == "y") return 1;
  if (opt.up_axis == "z") return 2;
  throw std::invalid_argument("measure_contact_angle: up_axis must be \"x\", \"y\" or \"z\", got \"" +
                              opt.up_axis + "\"");
}

// The droplet: the largest cluster of the fluid, linked across the periodic horizontal faces
// (minimum image; never along the up axis: surface_y is fixed), then its points alone unwrapped
// (unwrap_at_widest_gap) so that it is contiguous with its mean inside the domain. Other fluid
// (a second droplet, a film) cannot hide the droplet's gap. fills[a]: the droplet fills the
// period along a (a ridge or film across the periodic domain): not moved there.
struct Droplet {
  std::vector<Vec3> pts;
  std::array<bool, 3> fills = {false, false, false};
};
Droplet find_droplet(const std::vector<Vec3>& fluid, const ContactAngleOptions& opt, int au) {
  for (const auto& p : fluid)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("measure_contact_angle: non-finite fluid position");
  Droplet d;
  if (fluid.empty()) return d;
  PeriodicLengths per = opt.periodic;
  per.L[au] = 0;
  const double link = 1.5 * opt.dx;
  const Clusters c = find_clusters(fluid, link, per);
  std::uint32_t best = 0;  // (on a tie, the cluster that appears first)
  for (std::uint32_t k = 1; k < c.count(); ++k)
    if (c.size[k] > c.size[best]) best = k;
  d.pts.reserve(c.size[best]);
  for (std::size_t i = 0; i < fluid.size(); ++i)
    if (c.label[i] == best) d.pts.push_back(fluid[i]);
  if (per.any()) {
    const std::array<bool, 3> moved = unwrap_at_widest_gap(d.pts, per, link);
    for (int a = 0; a < 3; ++a) d.fills[a] = per.L[a] > 0 && !moved[a];
  }
  return d;
}

}  // namespace

ContactAngleDroplet contact_angle_droplet(const std::vector<Vec3>& fluid, const ContactAngleOptions& opt) {
  const int au = checked_up_axis(opt);
  ContactAngleDroplet out;
  if (fluid.empty()) return out;
  const Droplet d = find_droplet(fluid, opt, au);
  out.n = d.pts.size();
  out.lowest = std::numeric_limits<double>::infinity();
  out.top = -out.lowest;
  for (const Vec3& p : d.pts) {
    out.centroid = out.centroid + p;
    out.lowest = std::min(out.lowest, p[au]);
    out.top = std::max(out.top, p[au]);
  }
  out.centroid = (1.0 / static_cast<double>(out.n)) * out.centroid;
  for (const Vec3& p : d.pts)
    for (int a = 0; a < 3; ++a) out.half_extent[a] = std::max(out.half_extent[a], std::abs(p[a] - out.centroid[a]));
  return out;
}

ContactAngle measure_contact_angle(const std::vector<Vec3>& fluid,
                                   const ContactAngleOptions& opt) {
  const int au = checked_up_axis(opt);
  // The two horizontal axes in the order x, y, z: the first plays "x", the second "z".
  const int h1 = au == 0 ? 1 : 0;
  const int h2 = au == 2 ? 1 : 2;

  if (fluid.empty()) throw std::runtime_error("no fluid particles");
  const Droplet d = find_droplet(fluid, opt, au);
  const std::vector<Vec3>& drop = d.pts;
  Vec3 c{};
  double top = -std::numeric_limits<double>::infinity();
  double lowest = std::numeric_limits<double>::infinity();
  for (const Vec3& p : drop) {
    c = c + p;
    top = std::max(top, p[au]);
    lowest = std::min(lowest, p[au]);
  }
  c = (1.0 / static_cast<double>(drop.size())) * c;
  // A droplet that fills the period along a horizontal axis (a ridge or film across the
  // periodic domain) has no outline in the plane along that axis: that plane is not fitted.
  if (d.fills[h1] && d.fills[h2])
    throw std::runtime_error(fmt::format(
        "the droplet fills the periodic domain along both {} and {} (a film): no outline to fit a circle to",
        "xyz"[h1], "xyz"[h2]));

  const double hw = opt.slice_half_width > 0 ? opt.slice_half_width : opt.dx;
  const double mh = opt.min_height_above_surface > 0 ? opt.min_height_above_surface : opt.dx;
  const double off = opt.outline_offset < 0 ? 0.5 * opt.dx : opt.outline_offset;
  const char* name_x = au == 0 ? "yx-plane" : (au == 1 ? "xy-plane" : "xz-plane");
  const char* name_z = au == 0 ? "zx-plane" : (au == 1 ? "zy-plane" : "yz-plane");
  // Column-bin origins: a lattice site (bins = lattice cells), else centroid + dx/4.
  auto bin_origin = [&](int a) {
    return std::isfinite(opt.lattice_site[a]) ? opt.lattice_site[a] : c[a] + 0.25 * opt.dx;
  };
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  PlaneResult none;  // (a plane not fitted)
  none.fit.cx = none.fit.cy = none.fit.R = none.fit.rms = nan;
  none.theta_deg = none.base_radius = nan;
  const PlaneResult px = d.fills[h1] ? none
                                     : measure_plane(drop, h1, h2, au, c[h2], bin_origin(h1),
                                                     d.fills[h2] ? opt.periodic.L[h2] : 0.0, opt, hw, mh, off, name_x);
  const PlaneResult pz = d.fills[h2] ? none
                                     : measure_plane(drop, h2, h1, au, c[h1], bin_origin(h2),
                                                     d.fills[h1] ? opt.periodic.L[h1] : 0.0, opt, hw, mh, off, name_z);

  ContactAngle out;
  out.theta_x_deg = px.theta_deg;
  out.theta_z_deg = pz.theta_deg;
  // (one plane not fitted: the mean is the other's angle, and there is no epsilon)
  out.theta_mean_deg = d.fills[h1] ? pz.theta_deg : d.fills[h2] ? px.theta_deg : 0.5 * (px.theta_deg + pz.theta_deg);
  out.epsilon_deg = std::abs(px.theta_deg - pz.theta_deg);
  out.fills_x = d.fills[h1];
  out.fills_z = d.fills[h2];
  out.fit_x = px.fit;
  out.fit_z = pz.fit;
  out.base_radius_x = px.base_radius;
  out.base_radius_z = pz.base_radius;
  out.height = top - opt.surface_y + off;
  out.n_surface_x = px.n;
  out.n_surface_z = pz.n;
  out.lowest = lowest;
  out.layers = (top - opt.surface_y) / opt.dx + 0.5;
  // The footprint: the droplet's fluid in the band just above the surface.
  {
    const double band = opt.surface_y + kFootprintBand * opt.dx;
    constexpr double inf = std::numeric_limits<double>::infinity();
    std::array<double, 3> lo = {inf, inf, inf}, hi = {-inf, -inf, -inf};
    for (const Vec3& p : drop) {
      if (!(p[au] < band)) continue;
      ++out.n_footprint;
      for (int a : {h1, h2}) {
        lo[a] = std::min(lo[a], p[a]);
        hi[a] = std::max(hi[a], p[a]);
      }
    }
    auto fp = [&](int a, bool fills) {
      if (fills) return nan;
      return out.n_footprint > 0 ? 0.5 * (hi[a] - lo[a]) + off : 0.0;
    };
    out.footprint_radius_x = fp(h1, d.fills[h1]);
    out.footprint_radius_z = fp(h2, d.fills[h2]);
  }
  return out;
}

std::string fit_reliability_warning(const ContactAngle& a, const ContactAngleOptions& opt) {
  const int au = checked_up_axis(opt);
  const char* name_x = au == 0 ? "yx-plane" : (au == 1 ? "xy-plane" : "xz-plane");
  const char* name_z = au == 0 ? "zx-plane" : (au == 1 ? "zy-plane" : "yz-plane");
  std::vector<std::string> why;
  auto plane = [&](const char* name, bool fills, double base, double foot, std::size_t n) {
    if (fills) return;
    if (base > 0 && foot > 0) {
      const double tol = std::max(2.0 * opt.dx, 0.2 * foot);
      if (std::abs(base - foot) > tol)
        why.push_back(fmt::format("in the {} the fitted circle's base radius {:.4g} m and the fluid's footprint "
                                  "radius {:.4g} m differ by {:.4g} m, more than max(2 dx, 20 %) = {:.4g} m",
                                  name, base, foot, std::abs(base - foot), tol));
    }
    if (n < kReliableOutline)
      why.push_back(fmt::format("the {} fit has only {} outline particles (fewer than {})", name, n, kReliableOutline));
  };
  plane(name_x, a.fills_x, a.base_radius_x, a.footprint_radius_x, a.n_surface_x);
  plane(name_z, a.fills_z, a.base_radius_z, a.footprint_radius_z, a.n_surface_z);
  if (a.layers < kReliableLayers - 0.5)
    why.push_back(fmt::format("the droplet is only {:.3g} layers (dx) high (fewer than {:g})", a.layers,
                              kReliableLayers));
  if (why.empty()) return "";
  std::string m = "the circle fit is unreliable: ";
  for (std::size_t k = 0; k < why.size(); ++k) m += (k ? "; " : "") + why[k];
  return m + fmt::format(": theta and the base radius may be far off (dx = {:.4g} m); use a finer dx or a larger "
                         "droplet",
                         opt.dx);
}

}  // namespace pfsph

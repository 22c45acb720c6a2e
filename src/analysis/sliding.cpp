#include "analysis/sliding.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <stdexcept>
#include <string>

#include "analysis/front_tracking.hpp"  // least_squares_slope

namespace pfsph {

SlidingSample sliding_sample(double time, const std::vector<Vec3>& positions,
                             const std::vector<Vec3>* velocity, const std::vector<double>* density,
                             double particle_mass) {
  if (positions.empty())
    throw std::invalid_argument(fmt::format("sliding droplet: no fluid particles at t = {} s", time));
  if (velocity && velocity->size() != positions.size())
    throw std::invalid_argument("sliding droplet: velocity and position counts differ");
  if (density && density->size() != positions.size())
    throw std::invalid_argument("sliding droplet: density and position counts differ");
  SlidingSample s;
  s.time = time;
  s.n = positions.size();
  Vec3 c;
  for (const auto& p : positions) c = c + p;
  s.centroid = (1.0 / double(s.n)) * c;
  if (velocity) {
    Vec3 u;
    for (const auto& v : *velocity) u = u + v;
    s.mean_velocity = (1.0 / double(s.n)) * u;
    s.has_velocity = true;
  }
  if (density && particle_mass > 0) {
    // V = N m0 / rho_core, rho_core the mean density within R_g/2 of the centroid (as
    // droplet-pressure's core): the summation density falls short near the free surface, so
    // sum m0/rho_i over all particles overstates V (16 % for an R = 0.5 mm droplet at rest).
    double r2sum = 0;
    for (const auto& p : positions) r2sum += dot(p - s.centroid, p - s.centroid);
    const double r_core = 0.5 * std::sqrt(5.0 / 3.0 * r2sum / double(s.n));  // R_g/2
    double rho_sum = 0;
    std::size_t n_core = 0;
    for (std::size_t i = 0; i < positions.size(); ++i)
      if (norm(positions[i] - s.centroid) <= r_core * (1 + 1e-12)) {
        rho_sum += (*density)[i];
        ++n_core;
      }
    if (n_core > 0 && rho_sum > 0) s.volume_measured = double(s.n) * particle_mass / (rho_sum / double(n_core));
  }
  return s;
}

void unwrap_near(std::vector<Vec3>& positions, Vec3 reference, const PeriodicLengths& p) {
  for (auto& r : positions)
    for (int a = 0; a < 3; ++a)
      if (p.L[a] > 0) r[a] -= p.L[a] * std::round((r[a] - reference[a]) / p.L[a]);
}

Vec3 periodic_centre(const std::vector<Vec3>& positions, const PeriodicLengths& p) {
  Vec3 c;
  if (positions.empty()) return c;
  for (int a = 0; a < 3; ++a) {
    double sum = 0, s = 0, co = 0;
    for (const auto& r : positions) {
      sum += r[a];
      if (p.L[a] > 0) {
        const double phi = 2 * std::numbers::pi * r[a] / p.L[a];
        s += std::sin(phi);
        co += std::cos(phi);
      }
    }
    if (p.L[a] > 0) {
      const double m = std::atan2(s, co) * p.L[a] / (2 * std::numbers::pi);
      c[a] = m - p.L[a] * std::floor((m - p.lo[a]) / p.L[a]);  // (into [lo, lo + L))
    } else {
      c[a] = sum / double(positions.size());
    }
  }
  return c;
}

const char* to_string(SlidingState s) {
  switch (s) {
    case SlidingState::steady: return "steady";
    case SlidingState::accelerating: return "accelerating";
    case SlidingState::decelerating: return "decelerating";
    case SlidingState::pinned: return "pinned";
  }
  return "?";
}

namespace {
long cell_of(double x, double reach) { return long(std::floor(x / reach)); }
}  // namespace

std::size_t SolidProximity::bucket(long i, long j, long k) const {
  const std::uint64_t h = std::uint64_t(i) * 73856093u ^ std::uint64_t(j) * 19349663u ^ std::uint64_t(k) * 83492791u;
  return std::size_t(h % buckets_);
}

SolidProximity::SolidProximity(const std::vector<Vec3>& solids, double reach, const PeriodicLengths& p)
    : reach_(reach), p_(p) {
  if (!(reach > 0 && std::isfinite(reach)))
    throw std::invalid_argument("solid proximity: the reach must be a finite number > 0");
  pts_ = solids;
  // On a periodic axis: into [lo, lo + L), and an image of each solid within reach of a face
  // beyond the other face (per axis in turn, so the corners' images too).
  for (int a = 0; a < 3; ++a) {
    if (!(p.L[a] > 0)) continue;
    const double L = p.L[a], lo = p.lo[a];
    for (auto& r : pts_) r[a] -= L * std::floor((r[a] - lo) / L);
    const std::size_t n = pts_.size();
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 r = pts_[i];
      if (r[a] - lo <= reach) {
        r[a] += L;
        pts_.push_back(r);
      } else if (lo + L - r[a] <= reach) {
        r[a] -= L;
        pts_.push_back(r);
      }
    }
  }
  if (pts_.empty()) return;
  buckets_ = 1;
  while (buckets_ < 2 * pts_.size()) buckets_ *= 2;
  start_.assign(buckets_ + 1, 0);
  std::vector<std::size_t> key(pts_.size());
  for (std::size_t i = 0; i < pts_.size(); ++i) {
    key[i] = bucket(cell_of(pts_[i].x, reach), cell_of(pts_[i].y, reach), cell_of(pts_[i].z, reach));
    ++start_[key[i] + 1];
  }
  for (std::size_t b = 0; b < buckets_; ++b) start_[b + 1] += start_[b];
  index_.resize(pts_.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < pts_.size(); ++i) index_[fill[key[i]]++] = std::uint32_t(i);
}

double SolidProximity::nearest(const std::vector<Vec3>& points) const {
  double best2 = reach_ * reach_;
  bool found = false;
  for (Vec3 q : points) {
    for (int a = 0; a < 3; ++a)
      if (p_.L[a] > 0) q[a] -= p_.L[a] * std::floor((q[a] - p_.lo[a]) / p_.L[a]);
    if (pts_.empty()) break;
    const long ci = cell_of(q.x, reach_), cj = cell_of(q.y, reach_), ck = cell_of(q.z, reach_);
    for (long i = ci - 1; i <= ci + 1; ++i)
      for (long j = cj - 1; j <= cj + 1; ++j)
        for (long k = ck - 1; k <= ck + 1; ++k) {
          const std::size_t b = bucket(i, j, k);
          for (std::uint32_t m = start_[b]; m < start_[b + 1]; ++m) {
            const Vec3 d = pts_[index_[m]] - q;
            const double d2 = dot(d, d);
            if (d2 <= best2) {
              best2 = d2;
              found = true;
            }
          }
        }
  }
  return found ? std::sqrt(best2) : std::numeric_limits<double>::infinity();
}

bool downhill_from_gravity(Vec3 g, Vec3 normal, Vec3& direction, double& alpha_deg) {
  const double gn = norm(g), nn = norm(normal);
  if (!(gn > 0 && nn > 0)) return false;
  const Vec3 n = (1.0 / nn) * normal;
  const Vec3 gt = g - dot(g, n) * n;
  const double gtn = norm(gt);
  if (gtn < 1e-9 * gn) return false;
  direction = (1.0 / gtn) * gt;
  alpha_deg = std::asin(std::min(1.0, gtn / gn)) * 180.0 / std::numbers::pi;
  return true;
}

SlidingResult analyze_sliding(const std::vector<SlidingSample>& samples, const SlidingOptions& o) {
  const double dn = norm(o.direction);
  if (!(dn > 0)) throw std::invalid_argument("sliding droplet: the downhill direction is zero");
  // (g = 0: a droplet moving without gravity, Bo = 0)
  if (!(o.sigma > 0 && o.mu > 0 && o.rho > 0 && o.g >= 0 && o.particle_volume > 0))
    throw std::invalid_argument(
        "sliding droplet: sigma, mu, rho and the particle volume must be > 0, and g >= 0");
  const Vec3 e = (1.0 / dn) * o.direction;
  for (std::size_t k = 1; k < samples.size(); ++k)
    if (!(samples[k].time > samples[k - 1].time))
      throw std::runtime_error(fmt::format("sliding droplet: snapshot times not increasing ({} then {})",
                                           samples[k - 1].time, samples[k].time));

  SlidingResult r;
  const std::size_t n = samples.size();
  for (const auto& s : samples) {
    SlidingPoint p;
    p.time = s.time;
    p.n = s.n;
    p.centroid = s.centroid;
    p.position = dot(s.centroid, e);
    if (s.has_velocity) {
      p.v_particles = dot(s.mean_velocity, e);
      p.v_cross = norm(s.mean_velocity - p.v_particles * e);
    }
    r.series.push_back(p);
  }
  for (std::size_t k = 0; k < n && n >= 2; ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? n - 1 : k + 1;
    r.series[k].v_centroid =
        (r.series[b].position - r.series[a].position) / (r.series[b].time - r.series[a].time);
  }

  std::vector<double> tw, xw, vw;
  const SlidingSample* first = nullptr;
  bool all_velocity = true;
  std::vector<std::size_t> win;  // (the window's snapshots)
  std::size_t n_range = 0;       // (snapshots in [t_from, t_to], in the air or not)
  for (std::size_t k = 0; k < n; ++k) {
    // (NaN: not known, taken as on the surface; +inf: no solid within reach)
    r.series[k].gap = samples[k].gap;
    r.series[k].airborne = o.contact_reach > 0 && samples[k].gap > o.contact_reach;
    if (samples[k].time < o.t_from || samples[k].time > o.t_to) continue;
    ++n_range;
    if (r.series[k].airborne) {
      r.airborne_times.push_back(samples[k].time);
      continue;
    }
    win.push_back(k);
    if (!first) first = &samples[k];
    all_velocity = all_velocity && samples[k].has_velocity;
    tw.push_back(samples[k].time);
    xw.push_back(r.series[k].position);
  }
  if (tw.size() < 2) {
    // (an open end is the run's: no "[-inf, inf]")
    const bool from = std::isfinite(o.t_from), to = std::isfinite(o.t_to);
    const std::string window = from && to ? fmt::format(" in the time window [{}, {}] s", o.t_from, o.t_to)
                               : from     ? fmt::format(" in the time window from t = {} s on", o.t_from)
                               : to       ? fmt::format(" in the time window up to t = {} s", o.t_to)
                                          : std::string();
    if (!r.airborne_times.empty())
      throw std::runtime_error(fmt::format(
          "sliding droplet: {} of the {} snapshot{} with fluid{} show{} the droplet on the surface (a fluid particle "
          "within {:.4g} m of a solid); need at least two: at t = {:.6g} .. {:.6g} s it is in the air (falling, "
          "not landed yet); take a window after it lands, or run on",
          tw.size(), n_range, n_range == 1 ? "" : "s", window, tw.size() == 1 ? "s" : "", o.contact_reach,
          r.airborne_times.front(), r.airborne_times.back()));
    throw std::runtime_error(fmt::format("sliding droplet: {} snapshot{} with fluid{}; need at least two",
                                         tw.size(), tw.size() == 1 ? "" : "s", window));
  }
  for (std::size_t k : win) vw.push_back(all_velocity ? r.series[k].v_particles : r.series[k].v_centroid);
  r.n_window = tw.size();
  r.t0 = tw.front();
  r.t1 = tw.back();
  double vs = 0;
  for (double v : vw) vs += v;
  r.v = vs / double(vw.size());
  r.v_centroid_fit = least_squares_slope(tw, xw);
  r.drift = least_squares_slope(tw, vw);
  r.drift_rel = r.v != 0 ? r.drift * (r.t1 - r.t0) / r.v : 0;

  // The steadiness test (the top of sliding.hpp).
  {
    const double mid = 0.5 * (r.t0 + r.t1);
    std::vector<double> tl, vl;
    for (std::size_t i = 0; i < tw.size(); ++i)
      if (tw[i] >= mid) {
        tl.push_back(tw[i]);
        vl.push_back(vw[i]);
      }
    r.drift_late = tl.size() >= 2 ? least_squares_slope(tl, vl) : r.drift;
    r.accel = std::abs(r.drift_late) > std::abs(r.drift) ? r.drift_late : r.drift;
    r.n_end = std::max<std::size_t>(1, (vw.size() + 3) / 4);
    double ve = 0;
    for (std::size_t i = vw.size() - r.n_end; i < vw.size(); ++i) ve += vw[i];
    r.v_end = ve / double(r.n_end);
    const double T = r.t1 - r.t0, dx = std::cbrt(o.particle_volume);
    r.drift_rel_max = r.v != 0 ? std::abs(r.accel) * T / std::abs(r.v) : INFINITY;
    if (o.g_along > 0) {
      r.accel_rel = r.accel / o.g_along;
      if (r.accel > 0 && r.accel < o.g_along) r.tau = r.v / (o.g_along - r.accel);
    }
    r.moves_little = std::abs(r.v) * T < 0.5 * dx;
    if (r.moves_little || std::abs(r.v_end) <= kStoppedFraction * std::abs(r.v))
      r.state = SlidingState::pinned;
    else if (r.drift_rel_max <= kSteadyDriftRel && !(o.g_along > 0 && std::abs(r.accel) > kSteadyAccelFraction * o.g_along))
      r.state = SlidingState::steady;
    else
      r.state = r.accel > 0 ? SlidingState::accelerating : SlidingState::decelerating;
  }

  r.n_particles = first->n;
  r.volume = double(first->n) * o.particle_volume;
  r.volume_measured = first->volume_measured;
  r.Ca = o.mu * r.v / o.sigma;                                        // Eq. 4.29
  r.Bo = o.rho * o.g * std::pow(r.volume, 2.0 / 3.0) / o.sigma;       // Eq. 4.30
  if (std::isfinite(r.volume_measured))
    r.Bo_measured = o.rho * o.g * std::pow(r.volume_measured, 2.0 / 3.0) / o.sigma;
  r.sin_alpha = std::sin(o.alpha_deg * std::numbers::pi / 180.0);
  r.Bo_sin_alpha = r.Bo * r.sin_alpha;                                // Eq. 4.28's abscissa
  return r;
}

}  // namespace pfsph

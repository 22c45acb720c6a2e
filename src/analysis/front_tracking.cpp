#include "analysis/front_tracking.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <stdexcept>

#include "analysis/clusters.hpp"

namespace pfsph {

namespace {

constexpr double nan = FrontOptions::nan;

// First time the series z(t) reaches `target`, linearly interpolated between the frames around
// the crossing; NaN when it never does. A dry entry (NaN) arrives nowhere, and is z = 0 (the
// front at the inlet) for the interpolation after it.
double arrival_time(const std::vector<double>& t, const std::vector<double>& z, double target,
                    bool* at_first = nullptr) {
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (std::isnan(z[k])) continue;
    const double zk = z[k];
    if (zk < target) continue;
    if (k == 0) {
      if (at_first) *at_first = true;
      return t[0];
    }
    const double zp = std::isnan(z[k - 1]) ? 0.0 : z[k - 1];
    return t[k - 1] + (target - zp) / (zk - zp) * (t[k] - t[k - 1]);
  }
  return nan;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

double population_sd(const std::vector<double>& v, double mean) {
  double s = 0;
  for (double x : v) s += (x - mean) * (x - mean);
  return std::sqrt(s / double(v.size()));
}

}  // namespace

AxisDirection parse_axis_direction(const std::string& text) {
  std::string t = text;
  AxisDirection a;
  a.sign = 1;
  if (!t.empty() && (t[0] == '-' || t[0] == '+')) {
    a.sign = t[0] == '-' ? -1 : 1;
    t = t.substr(1);
  }
  if (t == "x" || t == "y" || t == "z") {
    a.axis = t[0] - 'x';
    return a;
  }
  throw std::invalid_argument(
      fmt::format("axis '{}': expected x, y or z with an optional sign (e.g. -y)", text));
}

int parse_axis(const std::string& text) {
  if (text == "x" || text == "y" || text == "z") return text[0] - 'x';
  throw std::invalid_argument(fmt::format("axis '{}': expected x, y or z", text));
}

double least_squares_slope(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size() || x.size() < 2)
    throw std::invalid_argument("least_squares_slope: need at least two (x, y) points");
  const double mx = mean_of(x), my = mean_of(y);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  if (!(sxx > 0)) throw std::invalid_argument("least_squares_slope: all x are equal");
  return sxy / sxx;
}

FrontTracker::FrontTracker(const FrontOptions& opt) : opt_(opt) {
  const FrontOptions& o = opt_;
  if (o.flow.axis < 0 || o.flow.axis > 2 || o.width_axis < 0 || o.width_axis > 2)
    throw std::invalid_argument("front tracking: axes must be x, y or z");
  if (o.flow.sign != 1 && o.flow.sign != -1)
    throw std::invalid_argument("front tracking: the flow direction's sign must be +1 or -1");
  if (dot(o.flow_vector, o.flow_vector) == 0) {
    if (o.flow.axis == o.width_axis)
      throw std::invalid_argument(fmt::format(
          "front tracking: the width axis ({}) must differ from the flow axis (pfsph analyze front: "
          "--width-axis, --flow-axis)",
          "xyz"[o.width_axis]));
    axis_[o.flow.axis] = 1;
  } else {
    const double len = norm(o.flow_vector);
    if (!(std::isfinite(len) && len > 0))
      throw std::invalid_argument("front tracking: the flow direction vector must be finite and non-zero");
    axis_ = (1.0 / len) * o.flow_vector;
    if (!(std::abs(axis_[o.width_axis]) < 1e-9))
      throw std::invalid_argument(fmt::format(
          "front tracking: the flow direction ({:.6g}, {:.6g}, {:.6g}) is not perpendicular to the width axis ({})",
          axis_.x, axis_.y, axis_.z, "xyz"[o.width_axis]));
  }
  for (int a = 0; a < 3; ++a)
    if (!(std::isfinite(o.periodic.L[a]) && o.periodic.L[a] >= 0 && std::isfinite(o.periodic.lo[a])))
      throw std::invalid_argument("front tracking: a period must be a finite number >= 0");
  if (o.sections < 1) throw std::invalid_argument("front tracking: sections must be >= 1");
  if (!(std::isfinite(o.width_lo) && std::isfinite(o.width_hi) && o.width_hi > o.width_lo))
    throw std::invalid_argument(fmt::format(
        "front tracking: the width range [{}, {}] must be finite with hi > lo", o.width_lo, o.width_hi));
  if (!std::isfinite(o.origin))
    throw std::invalid_argument("front tracking: the inlet coordinate (origin) must be finite");
  if (o.t_to < o.t_from)
    throw std::invalid_argument(
        fmt::format("front tracking: time window [{}, {}] is empty", o.t_from, o.t_to));
  for (const double f : {o.front_from, o.front_to})
    if (!std::isnan(f) && !(f >= 0 && f <= 1))
      throw std::invalid_argument(fmt::format(
          "front tracking: a front fraction of the way to the plane must be from 0 to 1, got {}", f));
  if (o.front_from >= o.front_to)
    throw std::invalid_argument(fmt::format(
        "front tracking: the front window [{}, {}] of the way to the plane is empty", o.front_from, o.front_to));
  if ((!std::isnan(o.front_from) || !std::isnan(o.front_to)) && !std::isfinite(o.plane))
    throw std::invalid_argument("front tracking: a fit window by the front needs the arrival plane");
  if (o.min_cluster > 1 && !(o.link > 0))
    throw std::invalid_argument("front tracking: min_cluster > 1 needs a linking distance > 0");
  if (o.link < 0 || o.dx < 0 || o.aperture < 0 || o.Q < 0)
    throw std::invalid_argument("front tracking: link, dx, aperture and Q must be >= 0");
  if (!(o.cos_phi > 0 && o.cos_phi <= 1))
    throw std::invalid_argument("front tracking: cos(phi) must be in (0, 1]");
  for (int a = 0; a < 3; ++a)
    if (o.periodic.L[a] > 0 && axis_[a] != 0 && !(o.link > 0 || o.dx > 0))
      throw std::invalid_argument(fmt::format(
          "front tracking: the flow direction runs along {}, which is periodic (case key domain.periodic): dx or "
          "link > 0 is needed to tell fluid at its periodic face",
          "xyz"[a]));
  if (o.aperture > 0) {
    if (!(o.mu > 0 && o.rho > 0 && o.g > 0))
      throw std::invalid_argument("front tracking: mu, rho and g must be > 0");
    K_s_ = o.aperture * o.aperture / 12.0 * o.rho * o.g / o.mu;  // Eq. 5.23, k = b^2/12
  }
}

void FrontTracker::add(double time, const std::vector<Vec3>& fluid, const std::vector<Vec3>* velocity) {
  const FrontOptions& o = opt_;
  if (!samples_.empty() && !(time > samples_.back().time))
    throw std::invalid_argument(fmt::format(
        "front tracking: frame time {} is not after the previous frame's ({})", time,
        samples_.back().time));
  if (velocity && velocity->size() != fluid.size())
    throw std::invalid_argument("front tracking: velocity and position counts differ");

  // A flow direction with a component along a periodic axis: fluid that leaves through the
  // periodic face comes back in at the other, upstream, so its distance from the inlet is not
  // its position's. Only while the fluid stays clear of that face (no particle within one link,
  // or dx, of it) are the positions the unwrapped ones; else refuse.
  for (int a = 0; a < 3; ++a) {
    const double L = o.periodic.L[a];
    if (!(L > 0) || axis_[a] == 0) continue;
    const double band = std::max(o.link, o.dx);
    for (const Vec3& r : fluid) {
      const double w = (r[a] - o.periodic.lo[a]) - L * std::floor((r[a] - o.periodic.lo[a]) / L);
      if (w < band || w > L - band)
        throw std::invalid_argument(fmt::format(
            "front tracking: the flow direction runs along {0}, which is periodic (case key domain.periodic), and "
            "at t = {1} s fluid lies within {2:.4g} m of its periodic face {0} = {3:.6g} m: fluid leaving through "
            "it comes back in at the other side, so its distance from the inlet is not known; make {0} closed "
            "(domain.periodic) or take a flow direction across the periodic axis",
            "xyz"[a], time, band, o.periodic.lo[a]));
    }
  }

  // (by the front, the window is known only at finish(): the tips of every frame in the time
  // window are found, and finish() keeps the window's)
  const bool in_window = time >= o.t_from && time <= o.t_to;
  const bool want_tips = in_window && o.want_tips && o.link > 0;
  Clusters cl;
  if (o.link > 0 && (o.min_cluster > 1 || want_tips)) cl = find_clusters(fluid, o.link, o.periodic);

  FrontSample fs;
  fs.time = time;
  fs.n_fluid = fluid.size();
  fs.front.assign(std::size_t(o.sections), nan);
  const double width = o.width_hi - o.width_lo;
  const int n = o.sections;
  const double to_plane = std::isfinite(o.plane) ? o.flow.sign * (o.plane - o.origin) : nan;
  std::vector<std::size_t> in_band(std::size_t(n), 0);  // (per section: particles in the middle half)
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const double w = fluid[i][o.width_axis];
    if (!(w >= o.width_lo && w <= o.width_hi)) continue;
    if (o.min_cluster > 1 && cl.size[cl.label[i]] < o.min_cluster) {
      ++n_small_;
      continue;
    }
    const int k = std::min(n - 1, static_cast<int>((w - o.width_lo) / width * n));
    const double s = o.flow.sign * (coordinate(fluid[i]) - o.origin);
    double& z = fs.front[std::size_t(k)];
    if (std::isnan(z) || s > z) z = s;
    if (s >= 0.25 * to_plane && s <= 0.75 * to_plane) ++in_band[std::size_t(k)];
    ++fs.n_counted;
  }
  if (to_plane > 0) {
    std::size_t wet = 0;
    for (std::size_t m : in_band) wet += m >= o.wet_min_particles ? 1 : 0;
    fs.wet_fraction = double(wet) / double(n);
  }
  for (double z : fs.front)
    if (!std::isnan(z) && (std::isnan(fs.front_max) || z > fs.front_max)) fs.front_max = z;
  samples_.push_back(std::move(fs));

  if (!want_tips) return;
  // Fingertips: detached clusters (trail beyond one link of the inlet). Each cluster's points
  // are taken together (grouped by label) and, on a periodic domain, unwrapped so that a
  // cluster straddling a face is contiguous.
  const std::uint32_t nc = cl.count();
  const std::size_t tip_min = std::max<std::size_t>(o.tip_min_particles, o.min_cluster);
  std::vector<std::size_t> first(nc + 1, 0), members(fluid.size());
  for (std::uint32_t c : cl.label) ++first[c + 1];
  for (std::uint32_t c = 0; c < nc; ++c) first[c + 1] += first[c];
  {
    std::vector<std::size_t> next(first.begin(), first.end() - 1);
    for (std::size_t i = 0; i < fluid.size(); ++i) members[next[cl.label[i]]++] = i;
  }
  const double width_period = o.periodic.L[o.width_axis];
  std::vector<Vec3> pts;
  for (std::uint32_t c = 0; c < nc; ++c) {
    if (cl.size[c] < tip_min) continue;
    pts.clear();
    for (std::size_t k = first[c]; k < first[c + 1]; ++k) pts.push_back(fluid[members[k]]);
    std::array<bool, 3> contiguous = {true, true, true};
    if (o.periodic.any()) contiguous = unwrap_at_widest_gap(pts, o.periodic, o.link);
    bool flow_wraps = false;  // all round a periodic axis the flow runs along: no lead or trail
    for (int a = 0; a < 3; ++a) flow_wraps = flow_wraps || (o.periodic.L[a] > 0 && axis_[a] != 0 && !contiguous[a]);
    if (flow_wraps) continue;
    double lead = -INFINITY, trail = INFINITY, wlo = INFINITY, whi = -INFINITY, wsum = 0, vsum = 0;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const double s = o.flow.sign * (coordinate(pts[k]) - o.origin);
      const double w = pts[k][o.width_axis];
      lead = std::max(lead, s);
      trail = std::min(trail, s);
      wlo = std::min(wlo, w);
      whi = std::max(whi, w);
      wsum += w;
      if (velocity) vsum += o.flow.sign * dot(axis_, (*velocity)[members[first[c] + k]]);
    }
    if (!(trail > o.link)) continue;  // joined to the inlet: a finger or film, not a tip
    bool at_source = false;           // joined to a source's water: not detached either
    for (std::size_t k = first[c]; k < first[c + 1] && !at_source; ++k)
      for (const auto& [lo, hi] : o.sources) {
        const Vec3& r = fluid[members[k]];
        bool in = true;
        for (int a = 0; a < 3 && in; ++a) {
          // (on a periodic axis the nearest image: water across the face from the box)
          const double L = o.periodic.L[a];
          bool near = false;
          for (const double shift : {0.0, L, -L})
            if ((shift == 0.0 || L > 0) && r[a] + shift >= lo[a] - o.link && r[a] + shift <= hi[a] + o.link)
              near = true;
          in = near;
        }
        if (in) {
          at_source = true;
          break;
        }
      }
    if (at_source) continue;
    Fingertip t;
    t.time = time;
    t.n = cl.size[c];
    t.lead = lead;
    t.trail = trail;
    t.length = lead - trail + o.dx;
    if (contiguous[o.width_axis]) {
      t.width = whi - wlo + o.dx;
      t.centre_width = wsum / double(t.n);
    } else {  // all the way round the periodic width
      t.width = width_period;
      t.centre_width = nan;
    }
    if (velocity) {
      t.velocity = vsum / double(t.n);
      if (std::isfinite(K_s_)) t.v_hat = t.velocity / (K_s_ * o.cos_phi);  // k_r = 1
    }
    t.length_cos_phi = t.length * o.cos_phi;
    tips_.push_back(t);
  }
}

// The frames of `win` (in time order) between the front's fractions front_from and front_to
// of the way to the plane (`to_plane` m from the inlet): from the first whose front has reached
// front_from of it to the last before the first one past front_to. Throws std::runtime_error,
// naming the fronts, for fewer than two.
std::vector<const FrontSample*> FrontTracker::front_window(const std::vector<const FrontSample*>& win,
                                                           double to_plane) const {
  const FrontOptions& o = opt_;
  auto front_of = [](const FrontSample* s) { return std::isnan(s->front_max) ? 0.0 : s->front_max; };
  std::size_t first = 0, end = win.size();
  if (!std::isnan(o.front_from))
    while (first < win.size() && front_of(win[first]) < o.front_from * to_plane) ++first;
  if (!std::isnan(o.front_to))
    for (std::size_t k = first; k < win.size(); ++k)
      if (front_of(win[k]) > o.front_to * to_plane) {
        end = k;
        break;
      }
  if (end < first + 2) {
    std::string fronts;
    for (const FrontSample* s : win)
      fronts += fmt::format("{}{:.4g} s: {:.3g}", fronts.empty() ? "" : ", ", s->time, front_of(s) / to_plane + 0.0);
    throw std::runtime_error(fmt::format(
        "front tracking: {} snapshot(s) have the front between {} and {} of the way to the plane ({:.6g} m from "
        "the inlet) in the time window; need at least two (the front's share of the way per snapshot: {})",
        end > first ? end - first : 0, std::isnan(o.front_from) ? 0.0 : o.front_from,
        std::isnan(o.front_to) ? 1.0 : o.front_to, to_plane, fronts));
  }
  return {win.begin() + long(first), win.begin() + long(end)};
}

FrontResult FrontTracker::finish() const {
  const FrontOptions& o = opt_;
  FrontResult r;
  r.samples = samples_;
  r.tips = tips_;
  r.width = o.width_hi - o.width_lo;
  r.K_s = K_s_;

  bool any_fluid = false;
  for (const auto& s : samples_) any_fluid = any_fluid || s.n_counted > 0;
  if (!samples_.empty() && !any_fluid && n_small_ > 0)
    throw std::runtime_error(fmt::format(
        "front tracking: every fluid particle inside the width range is in a cluster of fewer than "
        "min_cluster = {} particles, in every snapshot",
        o.min_cluster));
  if (samples_.empty() || !any_fluid)
    throw std::runtime_error(
        "front tracking: no fluid particle inside the width range in any snapshot");

  std::vector<double> t_all;
  for (const auto& s : samples_) t_all.push_back(s.time);
  const bool has_plane = std::isfinite(o.plane);
  if (has_plane) {
    r.plane_distance = o.flow.sign * (o.plane - o.origin);  // (both along the axis)
    // (a plane at the inlet up to rounding, e.g. -1.7e-18 m, is at it: 0, and upstream)
    const double tol = std::max(1e-9 * o.dx, 1e-12 * std::max(std::abs(o.plane), std::abs(o.origin)));
    if (std::abs(r.plane_distance) <= tol) r.plane_distance = 0;
  }
  if (has_plane && !(r.plane_distance > 0))
    throw std::runtime_error(fmt::format(
        "front tracking: the arrival plane lies {:.6g} m from the inlet along the flow, not downstream of it "
        "(the flow runs towards {} coordinates): give a plane (--plane) downstream of the inlet (--origin), "
        "or --no-plane",
        r.plane_distance, o.flow.sign > 0 ? "larger" : "smaller"));

  std::vector<double> tw;
  std::vector<const FrontSample*> win;
  for (const auto& s : samples_)
    if (s.time >= o.t_from && s.time <= o.t_to) win.push_back(&s);
  if (win.size() < 2)
    throw std::runtime_error(fmt::format(
        "front tracking: {} snapshot(s) in the time window [{}, {}] s; need at least two",
        win.size(), o.t_from, o.t_to));
  if (!std::isnan(o.front_from) || !std::isnan(o.front_to)) win = front_window(win, r.plane_distance);
  for (const FrontSample* s : win) tw.push_back(s->time);
  r.n_window = win.size();
  r.t0 = tw.front();
  r.t1 = tw.back();
  r.front_t0 = win.front()->front_max;
  r.front_t1 = win.back()->front_max;
  // (tips of frames outside a window by the front were found too: keep the window's)
  std::erase_if(r.tips, [&](const Fingertip& t) { return t.time < r.t0 || t.time > r.t1; });

  const double width = o.width_hi - o.width_lo;
  std::vector<double> v_sec, v_chord;
  for (int k = 0; k < o.sections; ++k) {
    SectionStats st;
    st.lo = o.width_lo + width * k / o.sections;
    st.hi = o.width_lo + width * (k + 1) / o.sections;
    std::vector<double> z;
    for (const FrontSample* s : win) {
      const double zk = s->front[std::size_t(k)];
      if (!std::isnan(zk)) ++st.n_wet;
      z.push_back(std::isnan(zk) ? 0.0 : zk);  // dry: the front is at the inlet
    }
    st.v_sec = least_squares_slope(tw, z);
    st.v_chord = (z.back() - z.front()) / (tw.back() - tw.front());
    st.front_first = win.front()->front[std::size_t(k)];  // (NaN where dry, as the series)
    st.front_last = win.back()->front[std::size_t(k)];
    if (has_plane) {
      std::vector<double> z_all;
      for (const auto& s : samples_) z_all.push_back(s.front[std::size_t(k)]);
      st.arrival = arrival_time(t_all, z_all, r.plane_distance, &st.arrived_at_first);
    }
    v_sec.push_back(st.v_sec);
    v_chord.push_back(st.v_chord);
    r.sections.push_back(st);
  }
  r.v_mean = mean_of(v_sec);  // Eq. 5.25
  r.s = population_sd(v_sec, r.v_mean);
  r.s_rel = r.v_mean != 0 ? r.s / r.v_mean : nan;
  r.v_chord_mean = mean_of(v_chord);
  r.s_chord = population_sd(v_chord, r.v_chord_mean);

  if (has_plane) {
    std::vector<double> z_max;
    for (const auto& s : samples_) z_max.push_back(s.front_max);
    r.arrival = arrival_time(t_all, z_max, r.plane_distance, &r.arrived_at_first);
  }

  if (o.aperture > 0) {
    r.v_norm = r.v_mean / o.aperture;  // Eq. 5.27
    if (o.Q > 0) {
      r.q = o.Q / (o.aperture * r.width);  // Eq. 5.26
      r.q_over_Ks_cos_phi = r.q / (K_s_ * o.cos_phi);  // Eq. 5.22
    }
  }

  if (!r.tips.empty()) {
    double L = 0, v = 0, vh = 0;
    std::size_t nv = 0;
    for (const auto& t : r.tips) {
      L += t.length;
      if (!std::isnan(t.velocity)) {
        v += t.velocity;
        vh += t.v_hat;
        ++nv;
      }
    }
    r.tip_mean_length = L / double(r.tips.size());
    if (nv > 0) {
      r.tip_mean_velocity = v / double(nv);
      if (std::isfinite(K_s_)) r.tip_mean_v_hat = vh / double(nv);
    }
  }
  return r;
}

}  // namespace pfsph

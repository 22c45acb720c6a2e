#include "analysis/infiltration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace pfsph {

namespace {

// The two axes across `axis`, in increasing order.
void lateral_axes(int axis, int (&a)[2]) {
  a[0] = axis == 0 ? 1 : 0;
  a[1] = axis == 2 ? 1 : 2;
}

}  // namespace

InfiltrationSample measure_infiltration(const InfiltrationFrame& f, const InfiltrationOptions& o) {
  if (!std::isfinite(o.surface)) throw std::invalid_argument("infiltration: the matrix surface is not set");
  if (!(o.dx > 0)) throw std::invalid_argument("infiltration: dx must be positive");
  if (!(o.v0 > 0)) throw std::invalid_argument("infiltration: the particle volume must be positive");
  for (int k = 0; k < 2; ++k)
    if (!(o.lateral_hi[k] > o.lateral_lo[k]))
      throw std::invalid_argument("infiltration: the plan extent is empty or not set");
  if (!f.position || !f.type || !f.porous || !f.theta || !f.saturation)
    throw std::invalid_argument("infiltration: a snapshot array is missing");
  const std::size_t n = f.position->size();
  if (f.type->size() != n || f.porous->size() != n || f.theta->size() != n || f.saturation->size() != n)
    throw std::invalid_argument("infiltration: snapshot arrays of different lengths");

  int lat[2];
  lateral_axes(o.down.axis, lat);
  const double area = (o.lateral_hi[0] - o.lateral_lo[0]) * (o.lateral_hi[1] - o.lateral_lo[1]);
  const std::size_t nc0 = std::max<std::size_t>(1, std::size_t(std::ceil((o.lateral_hi[0] - o.lateral_lo[0]) / o.dx - 1e-9)));
  const std::size_t nc1 = std::max<std::size_t>(1, std::size_t(std::ceil((o.lateral_hi[1] - o.lateral_lo[1]) / o.dx - 1e-9)));
  std::vector<double> column_depth(nc0 * nc1, 0.0);
  std::vector<std::uint8_t> column_porous(nc0 * nc1, 0);
  auto wrapped = [&](const Vec3& r, int k) {
    const double x = r[lat[k]], L = o.lateral_period[k];
    return L > 0 ? x - L * std::floor((x - o.lateral_face[k]) / L) : x;
  };
  auto column = [&](const Vec3& r, std::size_t& c) {
    // (in the plan [lo, hi) itself: its last columns may reach past hi when it is no whole
    // number of dx wide)
    const double p0 = wrapped(r, 0), p1 = wrapped(r, 1);
    if (!(p0 < o.lateral_hi[0] && p1 < o.lateral_hi[1])) return false;
    const double u = (p0 - o.lateral_lo[0]) / o.dx, v = (p1 - o.lateral_lo[1]) / o.dx;
    if (!(u >= 0 && v >= 0)) return false;
    const std::size_t a = std::size_t(u), b = std::size_t(v);
    if (a >= nc0 || b >= nc1) return false;
    c = a * nc1 + b;
    return true;
  };

  InfiltrationSample s;
  s.time = f.time;
  double se_sum = 0, se_max = -INFINITY, top = -INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& r = (*f.position)[i];
    const double depth = o.down.sign * r[o.down.axis] - o.surface;  // > 0 inside the matrix
    const double th = (*f.theta)[i];
    if ((*f.type)[i] == 0) {
      ++s.n_fluid;
      s.water_fluid += th;
      if (depth < 0) {
        // (over the plan only: water beside it, draped over the matrix's edges or poured
        // next to it, is not ponded on the area A)
        std::size_t c = 0;
        if (column(r, c)) {
          s.water_above += th;
          top = std::max(top, -depth);
        } else {
          s.water_above_outside += th;
        }
      }
      continue;
    }
    if (!(*f.porous)[i]) continue;
    ++s.n_porous;
    const double se = (*f.saturation)[i];
    s.water_matrix_theta += th;
    se_sum += se;
    se_max = std::max(se_max, se);
    std::size_t c = 0;
    const bool in_plan = column(r, c);
    if (in_plan) column_porous[c] = 1;
    if (se >= o.wet_saturation) {
      ++s.n_wet;
      const double front = std::max(0.0, depth + 0.5 * o.dx);
      s.depth_max = std::max(s.depth_max, front);
      if (in_plan) column_depth[c] = std::max(column_depth[c], front);
    }
  }
  s.water_fluid *= o.v0;
  s.water_matrix_theta *= o.v0;
  s.water_above *= o.v0;
  s.water_above_outside *= o.v0;
  s.saturation_mean = s.n_porous ? se_sum / double(s.n_porous) : NAN;
  s.saturation_max = s.n_porous ? se_max : NAN;
  s.wet_fraction = s.n_porous ? double(s.n_wet) / double(s.n_porous) : NAN;
  s.level = s.water_above / area;
  s.level_max = std::isfinite(top) ? top + 0.5 * o.dx : 0.0;
  // Mean front over the columns that hold matrix (columns of the plan without any porous
  // particle, e.g. a fracture's void seen from above, are left out).
  double sum = 0;
  std::size_t cols = 0;
  for (std::size_t c = 0; c < column_depth.size(); ++c)
    if (column_porous[c]) {
      sum += column_depth[c];
      ++cols;
    }
  s.depth_mean = cols ? sum / double(cols) : 0.0;
  return s;
}

OutflowResult outflow_series(const std::vector<double>& time, const std::vector<double>& requested,
                             const std::vector<double>& injected, const std::vector<double>& outflow,
                             const std::vector<double>& water_fluid, const std::vector<double>& water_matrix,
                             const std::vector<double>& drift, double Q) {
  const std::size_t n = time.size();
  for (const auto* v : {&requested, &injected, &outflow, &water_fluid, &water_matrix, &drift})
    if (v->size() != n) throw std::invalid_argument("outflow_series: columns of different lengths");
  OutflowResult r;
  r.samples.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    OutflowSample s;
    s.time = time[k];
    s.requested = Q > 0 ? Q * time[k] : requested[k];
    s.injected = injected[k];
    s.outflow = outflow[k];
    s.eta = s.requested > 0 ? 1.0 - s.outflow / s.requested : NAN;
    s.water_fluid = water_fluid[k];
    s.water_matrix = water_matrix[k];
    s.drift = drift[k];
    if (std::isfinite(s.drift)) r.max_abs_drift = std::max(r.max_abs_drift, std::abs(s.drift));
    if (std::isnan(r.arrival) && s.outflow > 0) {
      r.arrival = s.time;
      r.arrival_after = k > 0 ? time[k - 1] : s.time;
    }
    r.samples.push_back(s);
  }
  return r;
}

double eta_at(const OutflowResult& r, double t) {
  const auto& s = r.samples;
  for (std::size_t k = 1; k < s.size(); ++k)
    if (s[k - 1].time <= t && t <= s[k].time) {
      const double w = s[k].time > s[k - 1].time ? (t - s[k - 1].time) / (s[k].time - s[k - 1].time) : 1.0;
      return (1 - w) * s[k - 1].eta + w * s[k].eta;
    }
  if (!s.empty() && s.back().time == t) return s.back().eta;
  return NAN;
}

}  // namespace pfsph

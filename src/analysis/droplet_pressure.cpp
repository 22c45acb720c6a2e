#include "analysis/droplet_pressure.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "analysis/clusters.hpp"
#include "core/cell_grid.hpp"
#include "core/halo.hpp"
#include "core/neighbours.hpp"
#include "physics/eos.hpp"
#include "physics/pairwise_force.hpp"

namespace pfsph {

DropletPressure measure_droplet_pressure(const Particles& input, const CaseConfig& cfg,
                                         const DropletPressureOptions& opt) {
  Particles p = input;
  p.drop_ghosts();
  Domain dom;
  for (int a = 0; a < 3; ++a) { dom.lo[a] = cfg.lo[a]; dom.hi[a] = cfg.hi[a]; dom.periodic[a] = cfg.periodic[a]; }
  CellGrid grid;
  grid.define(dom, cfg.h);
  sort_locals_by_cell(p, grid);
  Halo halo;
  halo.build(p, dom, grid);

  const double m = cfg.rho0 * cfg.dx * cfg.dx * cfg.dx;
  const WendlandC2 W = WendlandC2::make(cfg.h);
  const TaitEOS eos = TaitEOS::make(cfg.rho0, cfg.c, cfg.gamma, cfg.pressure_floor);
  const PairwiseForce pf = PairwiseForce::make(cfg.h);
  const std::size_t n = p.n_local;
  {
    Neighbours nb;
    nb.reserve(max_candidates(grid));
    for (std::size_t i = 0; i < n; ++i) {
      gather_neighbours(p, grid, i, cfg.h, Partners::all, nb);
      double s = W.W0();
      for (std::size_t k = 0; k < nb.n; ++k) s += W.W(nb.r[k]);
      p.rho[i] = m * s;
      p.p[i] = eos.pressure(p.rho[i]);
    }
  }
  Halo::copy_images(p, p.rho);
  Halo::copy_images(p, p.p);

  DropletPressure out;
  // The droplet: the largest cluster of the fluid, linked across the periodic faces (minimum
  // image), then its positions alone unwrapped (so that a droplet straddling a face is one body
  // and its mean is its centre, whatever other fluid covers the period elsewhere).
  std::vector<std::size_t> fluid_idx;
  std::vector<Vec3> fpos;
  for (std::size_t i = 0; i < n; ++i)
    if (p.kind[i] == Kind::fluid) {
      fluid_idx.push_back(i);
      fpos.push_back({p.x[i], p.y[i], p.z[i]});
    }
  PeriodicLengths per;
  for (int a = 0; a < 3; ++a) {
    per.lo[a] = cfg.lo[a];
    if (cfg.periodic[a]) per.L[a] = cfg.hi[a] - cfg.lo[a];
  }
  const double link = 1.5 * cfg.dx;
  std::vector<char> in_drop(n, 0);
  if (!fpos.empty()) {
    const Clusters cl = find_clusters(fpos, link, per);
    std::uint32_t best = 0;
    for (std::uint32_t k = 1; k < cl.count(); ++k)
      if (cl.size[k] > cl.size[best]) best = k;
    std::vector<Vec3> drop;
    for (std::size_t f = 0; f < fpos.size(); ++f)
      if (cl.label[f] == best) {
        in_drop[fluid_idx[f]] = 1;
        drop.push_back(fpos[f]);
      }
    if (per.any()) unwrap_at_widest_gap(drop, per, link);
    for (const Vec3& r : drop)
      for (int a = 0; a < 3; ++a) out.centre[a] += r[a];
    out.n_fluid = drop.size();
  }
  out.n_left_out = fpos.size() - out.n_fluid;
  if (out.n_fluid < 10)
    throw NoDropletError(out.n_left_out == 0
                             ? std::string("droplet-pressure: fewer than 10 fluid particles")
                             : fmt::format("droplet-pressure: the largest droplet has fewer than 10 particles "
                                           "({} fluid particles in all)", fpos.size()));
  for (double& c : out.centre) c /= double(out.n_fluid);
  // (the centre into the domain on the periodic axes)
  for (int a = 0; a < 3; ++a)
    if (per.L[a] > 0) out.centre[a] -= per.L[a] * std::floor((out.centre[a] - per.lo[a]) / per.L[a]);
  // Minimum-image offset of particle i from the centre.
  auto offset = [&](std::size_t i, int a) {
    const double r = (a == 0 ? p.x[i] : a == 1 ? p.y[i] : p.z[i]) - out.centre[a];
    return per.L[a] > 0 ? r - per.L[a] * std::round(r / per.L[a]) : r;
  };
  double r2sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_drop[i]) continue;
    const double dx = offset(i, 0), dy = offset(i, 1), dz = offset(i, 2);
    r2sum += dx * dx + dy * dy + dz * dz;
  }
  out.R_gyration = std::sqrt(5.0 / 3.0 * r2sum / double(out.n_fluid));
  // R_volume from the core's density (within R_g/2 of the centre, as sliding_sample's volume):
  // the summation density falls short in the skin, so the whole droplet's mean overstates the
  // volume (R_volume ~1 % high).
  double rho_core_sum = 0;
  std::size_t n_rho_core = 0;
  const double r_half2 = 0.25 * out.R_gyration * out.R_gyration * (1 + 1e-12);
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_drop[i]) continue;
    const double dx = offset(i, 0), dy = offset(i, 1), dz = offset(i, 2);
    if (dx * dx + dy * dy + dz * dz > r_half2) continue;
    rho_core_sum += p.rho[i];
    ++n_rho_core;
  }
  if (n_rho_core == 0) throw std::runtime_error("droplet-pressure: no particle within R_g/2 of the droplet's centre");
  out.R_volume = std::cbrt(3.0 * double(out.n_fluid) * m / (4.0 * kPi * (rho_core_sum / double(n_rho_core))));
  out.R_eq = out.R_gyration;
  out.r_v = opt.core_radius > 0 ? opt.core_radius : opt.core_fraction * out.R_eq;
  // (a sphere beyond the droplet averages the skin and the vapour in: no core pressure)
  if (!(out.r_v > 0 && out.r_v <= out.R_eq))
    throw std::invalid_argument(fmt::format(
        "droplet-pressure: the virial sphere's radius {:.6g} m is not within the droplet's R_eq = {:.6g} m",
        out.r_v, out.R_eq));

  // Virial sum: each i in the core sphere, all its partners j (fluid and solid).
  double virial = 0, peos = 0, rho_core = 0;
  std::size_t ncore = 0;
  Neighbours nb;
  nb.reserve(max_candidates(grid));
  const double rv2 = out.r_v * out.r_v;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_drop[i]) continue;
    const double dx = offset(i, 0), dy = offset(i, 1), dz = offset(i, 2);
    if (dx * dx + dy * dy + dz * dz > rv2) continue;
    ++ncore;
    peos += p.p[i];
    rho_core += p.rho[i];
    gather_neighbours(p, grid, i, cfg.h, Partners::all, nb);
    const double pri = p.p[i] / (p.rho[i] * p.rho[i]);
    for (std::size_t k = 0; k < nb.n; ++k) {
      const std::uint32_t j = nb.j[k];
      const double r = nb.r[k];
      const double prj = p.p[j] / (p.rho[j] * p.rho[j]);
      // r_ij . f_ij with f_ij = m_i * (pair acceleration) along e_ij.
      double f_radial = -m * m * (pri + prj) * W.dWdr(float(r));
      if (cfg.pairwise_force) {
        const double s = p.kind[j] == Kind::fluid ? cfg.s_ff : cfg.materials.at(p.material[j]).s_sf;
        f_radial += s * pf.shape(float(r));
      }
      virial += r * f_radial;
    }
  }
  out.n_core = ncore;
  if (ncore == 0)
    throw EmptyVirialSphereError(fmt::format(
        "no particle inside the virial sphere: its radius r_v = {:.4g} m is {:.3g} dx, {:.3g} of the droplet's "
        "R_eq = {:.4g} m",
        out.r_v, out.r_v / cfg.dx, out.r_v / out.R_eq, out.R_eq));
  const double Vr = 4.0 / 3.0 * kPi * out.r_v * out.r_v * out.r_v;
  out.P_virial = virial / (2.0 * 3.0 * Vr);
  out.P_eos_mean = peos / double(ncore);
  out.rho_mean_core = rho_core / double(ncore);
  out.sigma_estimate = 0.5 * out.R_eq * out.P_virial;
  return out;
}

double effective_sample_size(const std::vector<double>& x) {
  const std::size_t n = x.size();
  if (n < 3) return double(n);
  double m = 0;
  for (double v : x) m += v / double(n);
  double c0 = 0, c1 = 0;
  for (std::size_t k = 0; k < n; ++k) {
    c0 += (x[k] - m) * (x[k] - m);
    if (k + 1 < n) c1 += (x[k] - m) * (x[k + 1] - m);
  }
  if (!(c0 > 0)) return double(n);
  const double r1 = c1 / c0;  // (in [-1, 1))
  return std::clamp(double(n) * (1 - r1) / (1 + r1), 1.0, double(n));
}

}  // namespace pfsph

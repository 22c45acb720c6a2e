// pfsph analyze roughness: the Hurst exponent of a surface in a particle file.
#include "analyze/commands.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "analysis/roughness.hpp"
#include "analyze/outputs.hpp"
#include "io/atomic_file.hpp"
#include "io/particle_files.hpp"
#include "io/vtk.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

// ---- analyze roughness: the Hurst exponent of a surface in a particle file ------------------

static int roughness_of_points(const RoughnessCli& c, std::vector<double>& x, std::vector<double>& y,
                               std::vector<double>& z, const std::string& types_hint, double header_dx = NAN);

// The lattice spacing `pfsph export` records in its file's description ("pfsph export of ...,
// dx = D": a LAMMPS title, a CSV's '#' line, an XYZ comment); NaN where there is none (another
// program's file). The case's own dx: inferring it from the coordinates' gaps can take a
// smaller gap (two bodies' lattices offset from each other) for the spacing.
static double export_header_dx(const std::string& comment) {
  if (!comment.starts_with("pfsph export of ") && !comment.starts_with("LAMMPS data file: pfsph export of "))
    return NAN;
  const auto k = comment.rfind(", dx = ");
  if (k == std::string::npos) return NAN;
  const char* from = comment.c_str() + k + 7;
  char* end = nullptr;
  const double dx = std::strtod(from, &end);
  return end != from && std::isfinite(dx) && dx > 0 ? dx : NAN;
}

int analyze_roughness_cli(const RoughnessCli& c) {
  std::vector<double> x, y, z;
  std::string ext = fs::path(c.file).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  if (ext == ".vtu" && (c.format.empty() || c.format == "auto")) {
    // A run's snapshot: its solid particles (type 1) are the surface.
    if (!c.type.empty())
      throw std::runtime_error(c.file + ": --type picks a type of a particle file; of a snapshot the solid "
                               "particles are taken (pfsph export --body, or its CSV, picks one body's)");
    const Snapshot snap = read_vtu(c.file);
    for (std::size_t i = 0; i < snap.position.size(); ++i)
      if (snap.type[i] == 1) x.push_back(snap.position[i].x), y.push_back(snap.position[i].y), z.push_back(snap.position[i].z);
    if (x.empty())
      throw std::runtime_error(c.file + ": no solid particles in the snapshot (with output.solids_every_snapshot = "
                               "false only a run's first snapshot, snap_000000.vtu, holds the inert solids)");
    return roughness_of_points(c, x, y, z, "");
  }
  const ParticleFileData d = read_particle_file(c.file, c.format, "give --format lammps, csv or xyz");
  // Without --type, a snapshot's fluid (`pfsph export` names its type "fluid") is left out:
  // its particles are off the lattice and no part of the surface.
  auto is_fluid = [&](std::uint32_t t) { return d.labels[t] == "fluid" || d.names[t] == "fluid"; };
  std::size_t fluid_left_out = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!c.type.empty()) {
      if (!d.has_types()) throw std::runtime_error(c.file + ": --type given, but the file has no types");
      const std::uint32_t t = d.type[i];
      if (d.labels[t] != c.type && d.names[t] != c.type) continue;
    } else if (d.has_types() && is_fluid(d.type[i])) {
      ++fluid_left_out;
      continue;
    }
    x.push_back(d.x[i]), y.push_back(d.y[i]), z.push_back(d.z[i]);
  }
  if (fluid_left_out > 0)
    std::fprintf(stderr, "pfsph: %s: left out its %zu fluid particles (type fluid): the surface is the solids' "
                 "(--type picks one type)\n", c.file.c_str(), fluid_left_out);
  // (the types the file holds, for a hint where the particles make no height field)
  std::string types_hint;
  if (c.type.empty() && d.has_types() && d.labels.size() > 1) {
    std::string list;
    for (std::size_t t = 0; t < d.labels.size(); ++t)
      list += (list.empty() ? "" : ", ") + (d.names[t].empty() ? d.labels[t] : d.names[t]);
    types_hint = fmt::format(" (the file holds the types {}: --type TYPE measures one of them alone)", list);
  }
  return roughness_of_points(c, x, y, z, types_hint, export_header_dx(d.comment));
}

// The refusal of a flat height field (a snapshot of a run with flat walls): the file, what
// was measured, and where a rough surface may be instead.
static std::string flat_surface_text(const RoughnessCli& c, const HeightField& f, double height,
                                     const std::string& types_hint) {
  // (of a snapshot all its solids are taken: one body of them is an export's)
  const bool snapshot = fs::path(c.file).extension() == ".vtu" && (c.format.empty() || c.format == "auto");
  return fmt::format("{}: the surface is flat: its {} x {} column heights (face {}, along {}) are all {} = {:.6g} m "
                     "(range 0 m): a flat wall has no roughness to fit a Hurst exponent to; measure a rough one "
                     "(--face {}: the {}; {}){}",
                     c.file, f.nx, f.nz, c.face, c.normal, c.normal, height, c.face == "first" ? "last" : "first",
                     c.face == "first" ? "underside of the highest solid run" : "top of the lowest solid run",
                     snapshot ? "pfsph export --body BODY: one body's particles as a file" : "--type TYPE: one type of particles",
                     types_hint);
}

// The height field of these points and its Hurst exponent (the command's output).
static int roughness_of_points(const RoughnessCli& c, std::vector<double>& x, std::vector<double>& y,
                               std::vector<double>& z, const std::string& types_hint, double header_dx) {
  if (x.empty()) throw std::runtime_error(c.file + ": no particles" + (c.type.empty() ? "" : " of type " + c.type));
  const int axis = c.normal == "x" ? 0 : c.normal == "y" ? 1 : 2;
  double dx = c.dx;
  std::string dx_from = "--dx";
  if (!(dx > 0) && header_dx > 0) {
    dx = header_dx;
    dx_from = "the file's header (pfsph export)";
  } else if (!(dx > 0)) {  // the lattice spacing: the smallest gap between distinct coordinates
    dx_from = "inferred: the smallest coordinate gap";
    dx = INFINITY;
    for (const auto* v : {&x, &y, &z}) {
      std::vector<double> s(*v);
      std::sort(s.begin(), s.end());
      for (std::size_t i = 1; i < s.size(); ++i)
        if (s[i] - s[i - 1] > 1e-12) dx = std::min(dx, s[i] - s[i - 1]);
    }
    if (!std::isfinite(dx)) throw std::runtime_error(c.file + ": cannot infer dx; give --dx" + types_hint);
  }
  check_outputs({{"--json", c.json}}, {{"particle file", c.file}});
  HeightField f;
  try {
    f = height_field_from_points(x, y, z, axis, dx, c.face);
  } catch (const std::invalid_argument& e) {
    // A column without particles is often the wrong normal: a fracture's walls exported with
    // the default y, their heights along z. Say which other normal covers every column.
    std::string hint;
    if (std::string(e.what()).find("no particle in column") != std::string::npos) {
      for (int a = 0; a < 3; ++a) {
        if (a == axis) continue;
        try {
          height_field_from_points(x, y, z, a, dx, c.face);
          hint += fmt::format("{}--normal {}", hint.empty() ? "" : " or ", "xyz"[a]);
        } catch (const std::invalid_argument&) {
        }
      }
      const std::string along = fmt::format("; the heights are taken along {} (--normal{})", c.normal,
                                            c.normal == "y" ? ", y by default" : "");
      hint = hint.empty() ? along + ": is the surface's normal another axis?"
                          : along + ", but with " + hint + " every column holds a particle: the surface's normal may "
                                                           "be that axis";
    }
    throw std::runtime_error(c.file + ": " + e.what() + hint + types_hint);
  }
  double mean = 0, rms = 0, hmin = INFINITY, hmax = -INFINITY;
  for (double v : f.h) mean += v, hmin = std::min(hmin, v), hmax = std::max(hmax, v);
  mean /= f.h.size();
  for (double v : f.h) rms += (v - mean) * (v - mean);
  rms = std::sqrt(rms / f.h.size());
  if (!(hmax > hmin)) throw std::runtime_error(flat_surface_text(c, f, hmin, types_hint));
  RoughnessOptions o;
  o.periodic = !c.no_periodic;
  const int nmin = std::min(f.nx, f.nz);
  HurstFit spec, hdc;
  try {
    spec = fit_hurst_spectrum(f.h, f.nx, f.nz, f.dx, o);
    hdc = hdc_hurst(f.h, f.nx, f.nz, f.dx, 2, std::max(3, nmin / 16));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(fmt::format("{}: no Hurst exponent from its {} x {} columns (heights {:.6g} .. {:.6g} m "
                                         "along {}): {}",
                                         c.file, f.nx, f.nz, hmin, hmax, c.normal, e.what()));
  }
  say("surface: %s, %zu particles, %d x %d columns, dx = %.6g m (%s), face %s along %s\n", c.file.c_str(),
      x.size(), f.nx, f.nz, dx, dx_from.c_str(), c.face.c_str(), c.normal.c_str());
  say("heights: mean %.6g m, rms %.6g m, range %.6g .. %.6g m\n", mean, rms, hmin, hmax);
  say("zeta (power spectrum, %s, |q| %.4g..%.4g 1/m, %d bins): %.4f\n",
              o.periodic ? "periodic" : "Hann window", spec.lo, spec.hi, spec.points, spec.zeta);
  say("zeta (height-difference correlation, r %.4g..%.4g m): %.4f\n", hdc.lo, hdc.hi, hdc.zeta);
  // A Hurst exponent lies in (0, 1); outside it, or from a small sample, the fit says little
  // (docs/analysis.md: fewer than 64 columns on a side warns; validation/cases/hurst-surface.toml
  // has 128 x 128).
  Warnings warnings;
  if (!(spec.zeta > 0 && spec.zeta < 1) || !(hdc.zeta > 0 && hdc.zeta < 1))
    warnings.add("a Hurst exponent lies between 0 and 1: this fit is not one");
  if (nmin < 64)
    warnings.add(fmt::format("{} x {} columns give few scales to fit (the spectrum's fit {} bins); "
                                   "use 64 x 64 or more (on 128 x 128 a single wall's zeta scatters by about 0.04 from seed to seed, "
                                   "docs/validation.md section 5)", f.nx, f.nz, spec.points));
  // Rounding the heights to the lattice adds white noise of rms dx/sqrt(12), which flattens the
  // spectrum at the short wavelengths: on a wall only a few dx high zeta comes out low
  // (docs/analysis.md, "roughness": the measurement behind the 6 dx).
  if (rms < 6 * f.dx)
    warnings.add(fmt::format("heights of rms {:.3g} dx: the rounding to the lattice (rms dx/sqrt(12)) biases zeta low "
                             "below an rms of 6 dx (zeta = 0.75 on 128 x 128 nodes, seeds 11 and 12, measured 0.19 at an rms "
                             "of 1.1 dx, 0.64 at 3.7 dx, 0.69 at 5.5 dx, and within 0.05 at 6.9 dx and more, besides a "
                             "seed-to-seed scatter of about 0.04); give the surface a larger amplitude",
                             rms / f.dx));
  if (!c.json.empty()) {
    nlohmann::json j = {{"file", c.file}, {"n_particles", x.size()}, {"nx", f.nx}, {"nz", f.nz},
                              {"dx", dx}, {"dx_from", dx_from}, {"normal", c.normal}, {"face", c.face}, {"periodic", o.periodic},
                              {"zeta", spec.zeta}, {"slope", spec.slope}, {"q_lo", spec.lo}, {"q_hi", spec.hi},
                              {"bins", spec.points}, {"zeta_hdc", hdc.zeta}, {"hdc_r_lo", hdc.lo},
                              {"hdc_r_hi", hdc.hi}, {"mean", mean}, {"rms", rms}, {"min", hmin}, {"max", hmax}};
    warnings.into(j);  // (`warnings` and `warning`, as every analyze command writes them)
    write_output(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

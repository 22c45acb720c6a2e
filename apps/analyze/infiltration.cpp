// pfsph analyze infiltration: matrix water, wetting front, water level, outflow and eta over a run (Ch. 6).
#include "analyze/commands.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "analysis/infiltration.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "io/atomic_file.hpp"
#include "io/series_csv.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

// ---- analyze infiltration: matrix water, wetting front, water level, outflow (Ch. 6) -------

int analyze_infiltration_cli(const InfiltrationCli& c) {
  // (an inverted plan: the option's values named, not the library's "empty plan")
  for (int a = 0; a < 2 && c.lat_lo.size() == 2 && c.lat_hi.size() == 2; ++a)
    if (!(c.lat_hi[a] > c.lat_lo[a]))
      throw std::runtime_error(fmt::format("--lateral-lo {:g} {:g} --lateral-hi {:g} {:g}: expected hi > lo on both "
                                           "axes (on the {} axis of the plan hi {:g} <= lo {:g})",
                                           c.lat_lo[0], c.lat_lo[1], c.lat_hi[0], c.lat_hi[1],
                                           a == 0 ? "first" : "second", c.lat_hi[a],
                                           c.lat_lo[a]));
  const RunSeries run = load_run_with_case(c.run);
  check_outputs({{"--csv", c.csv}, {"--series-csv", c.series_csv}, {"--json", c.json}}, run.inputs());
  InfiltrationOptions o;
  o.dx = case_number(run, "particles", "dx", 0, /*positive=*/true);
  o.v0 = o.dx * o.dx * o.dx;  // m0/rho0 (spec: m0 = rho0 dx^3)
  o.wet_saturation = c.wet;
  const double rho0 = case_number(run, "particles", "rho0", 1000, /*positive=*/true);
  o.down = axis_or_gravity(c.axis, run, /*up=*/false);
  Warnings warnings;
  warnings.add(axis_gravity_warning(
          c.axis, run, /*up=*/false, "the depth axis into the matrix, along gravity",
          "the default surface is then the matrix's lower face, depths run upward and the water level counts the "
          "water below the matrix",
          "the default surface is then a side face of the matrix, depths run sideways and the water level counts "
          "the water beside it"));
  int lat[2] = {o.down.axis == 0 ? 1 : 0, o.down.axis == 2 ? 1 : 2};

  std::vector<InfiltrationSample> samples;
  if (!c.no_snapshots) {
    for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
      const std::string& path = run.snapshots[k].second;
      const Snapshot s = read_listed_snapshot(run, k);
      std::vector<std::uint8_t> porous = porous_flags(s, run, path);
      // A held-head (fixed_head) boundary is not the matrix infiltrated: its particles
      // (the snapshot's head_fixed array, written since session 33) are left out of the
      // saturation, the front and the surface. (Older snapshots lack it: there they count.)
      if (const auto held = s.fields.find("head_fixed"); held != s.fields.end() && held->second.values.size() == porous.size())
        for (std::size_t i = 0; i < porous.size(); ++i)
          if (held->second.values[i] != 0) porous[i] = 0;
      std::size_t n_porous = 0;
      std::vector<std::size_t> idx;  // (fluid and porous particles: the arrays are read there)
      for (std::size_t i = 0; i < porous.size(); ++i) {
        n_porous += porous[i];
        if (porous[i] || s.type[i] == 0) idx.push_back(i);
      }
      const SnapshotField *th = finite_field(s, path, "theta", 1, idx), *se = finite_field(s, path, "saturation", 1, idx);
      if (!th || !se)
        throw std::runtime_error(path + ": no 'theta' and 'saturation' arrays (a run without the Richards part?)");
      if (k == 0) {
        if (n_porous == 0)
          throw std::runtime_error(path + ": no porous particles (no body of a porous [[material]], or only held-head "
                                          "ones): no matrix to measure; --no-snapshots gives the outflow, eta and the "
                                          "arrival from series.csv alone");
        // Surface: the upper face of the matrix; plan: the periodic domain's extent across the
        // depth axis, else the matrix's extent plus dx/2 on each side.
        double top = INFINITY, lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (std::size_t i = 0; i < porous.size(); ++i) {
          if (!porous[i]) continue;
          top = std::min(top, o.down.sign * s.position[i][o.down.axis]);
          for (int a = 0; a < 2; ++a) {
            lo[a] = std::min(lo[a], s.position[i][lat[a]]);
            hi[a] = std::max(hi[a], s.position[i][lat[a]]);
          }
        }
        // (top - dx/2 of a lattice at 0 is 1e-19 or so, not 0: within 1e-9 dx of 0 it is 0)
        o.surface = std::isfinite(c.surface) ? o.down.sign * c.surface : lattice_zero(top - 0.5 * o.dx, o.dx);
        const std::array<bool, 3> per = case_periodic(run);
        for (int a = 0; a < 2; ++a) {
          const bool periodic = per[lat[a]];
          const double dlo = periodic ? case_domain(run, "lo")[lat[a]] : 0, dhi = periodic ? case_domain(run, "hi")[lat[a]] : 0;
          o.lateral_lo[a] = c.lat_lo.size() == 2 ? c.lat_lo[a] : periodic ? dlo : lo[a] - 0.5 * o.dx;
          o.lateral_hi[a] = c.lat_hi.size() == 2 ? c.lat_hi[a] : periodic ? dhi : hi[a] + 0.5 * o.dx;
          if (periodic) o.lateral_period[a] = dhi - dlo, o.lateral_face[a] = dlo;
        }
        // The depth's columns (one per dx x dx of the plan) are arrays: a plan of metres at a
        // dx of 1e-4 m would be 1e10 of them (std::bad_alloc).
        for (int a = 0; a < 2; ++a)  // (one of the two options given, the other the default)
          if (!(o.lateral_hi[a] > o.lateral_lo[a]))
            throw std::runtime_error(fmt::format(
                "--lateral-lo/--lateral-hi: the plan's axis {} runs from {:g} to {:g} m: expected hi > lo",
                "xyz"[lat[a]], o.lateral_lo[a], o.lateral_hi[a]));
        double columns = 1;
        for (int a = 0; a < 2; ++a)
          columns *= std::max(1.0, std::ceil((o.lateral_hi[a] - o.lateral_lo[a]) / o.dx - 1e-9));
        const double most = std::max(1e6, 4.0 * double(n_porous));
        if (!(columns <= most))
          throw std::runtime_error(fmt::format(
              "{}the plan [{:g}, {:g}] x [{:g}, {:g}] m spans {:.4g} columns of dx = {:g} m, more than {:.4g} "
              "(the larger of 1e6 and 4 x the {} porous particles): expected a plan about the matrix, in m",
              c.lat_lo.size() == 2 ? "--lateral-lo/--lateral-hi: " : "", o.lateral_lo[0], o.lateral_hi[0],
              o.lateral_lo[1], o.lateral_hi[1], columns, o.dx, most, n_porous));
      }
      if (n_porous == 0)
        throw std::runtime_error(path + ": no porous particles (written with an older pfsph that left solids "
                                        "out of later snapshots? pass --no-snapshots)");
      InfiltrationFrame f{s.time, &s.position, &s.type, &porous, &th->values, &se->values};
      samples.push_back(measure_infiltration(f, o));
    }
  }

  const SeriesTable t = read_series((fs::path(run.dir) / "series.csv").string());
  auto column = [&t](const char* name) {  // (a nan in the series would end up in eta)
    std::vector<double> v = t.values(name);
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]))
        throw std::runtime_error(fmt::format("{}: column '{}', data row {}: {} is not a finite number", t.path, name,
                                             k + 1, v[k]));
    return v;
  };
  const OutflowResult out = outflow_series(column("time"), column("requested_volume"), column("injected_volume"),
                                           column("removed_volume"), column("water_fluid"),
                                           column("water_matrix"), column("water_drift"), c.Q);
  if (out.samples.empty() && samples.empty())
    throw std::runtime_error(t.path + ": no rows (and --no-snapshots): nothing to report");
  // --at: a time of the series' rows (interpolated between two), as head-profile's --at is
  // one of the snapshots': beyond half a row interval outside them it is an error, within
  // that the end row's eta.
  double at = c.at;
  if (std::isfinite(c.at)) {
    if (out.samples.empty())
      throw std::runtime_error(fmt::format("--at {:g}: {} has no rows: no eta to interpolate", c.at, t.path));
    std::vector<double> times;
    for (const OutflowSample& s : out.samples) times.push_back(s.time);
    at = clamp_to_times("--at", c.at, times, "the rows of " + t.path);
  }
  // The water held-head (fixed_head) boundaries supplied: series.csv's water_boundary_in (m^3,
  // cumulative; negative where they drained the matrix), when the run has such a boundary.
  std::vector<double> boundary_in;
  if (t.column("water_boundary_in") >= 0) {
    boundary_in = column("water_boundary_in");
    if (std::all_of(boundary_in.begin(), boundary_in.end(), [](double v) { return v == 0; })) boundary_in.clear();
  }
  // Each boundary body's share (series.csv's water_boundary_in.<body>, a run with them):
  // (body, its last value), in the columns' order.
  std::vector<std::pair<std::string, double>> boundary_by_body;
  if (!boundary_in.empty())
    for (const std::string& name : t.columns)
      if (name.starts_with("water_boundary_in.")) boundary_by_body.emplace_back(name.substr(18), column(name.c_str()).back());
  // The water the [[matrix_source]] terms gave the matrix (negative: took) and asked for,
  // m^3, cumulative (series.csv's water_source_in, water_source_requested, a run with them),
  // and each source's share: (name, its last value), in the columns' order.
  std::vector<double> source_in, source_requested;
  std::vector<std::pair<std::string, double>> source_by_name;
  if (t.column("water_source_in") >= 0 && t.column("water_source_requested") >= 0) {
    source_in = column("water_source_in");
    source_requested = column("water_source_requested");
    if (!source_in.empty())  // (a series of its header alone has no last value)
      for (const std::string& name : t.columns)
        if (name.starts_with("water_source_in.")) source_by_name.emplace_back(name.substr(16), column(name.c_str()).back());
  }
  // The plan's area (from the snapshots), to give the boundary and source water as a depth
  // over it, mm, as a vadose-zone model reports its cumulative fluxes; 0: not known.
  const double plan_area =
      samples.empty() ? 0.0 : (o.lateral_hi[0] - o.lateral_lo[0]) * (o.lateral_hi[1] - o.lateral_lo[1]);
  auto depth_mm = [plan_area](double v) {
    return plan_area > 0 ? fmt::format(" ({:.6g} mm over the plan)", 1e3 * v / plan_area) : std::string();
  };
  const char ax = "xyz"[o.down.axis];
  const double surface = o.down.sign * o.surface + 0.0;  // (the coordinate; + 0.0: 0, not -0)
  say("run: %s (%zu snapshots, %zu series rows)\n", run.dir.c_str(), samples.size(), out.samples.size());
  if (!samples.empty()) {
    const double area = (o.lateral_hi[0] - o.lateral_lo[0]) * (o.lateral_hi[1] - o.lateral_lo[1]);
    say("depth axis: %s%c into the matrix, surface at %c = %.6g m; plan area %.6g m^2; wetted: Se >= %.3g\n",
                o.down.sign > 0 ? "+" : "-", ax, ax, surface, area, o.wet_saturation);
    say("%11s %11s %17s %9s %9s %11s %11s %11s %11s\n", "time [s]", "fluid [m3]", "matrix_theta [m3]", "Se_mean",
                "wet", "depth [m]", "depth_mean", "level [m]", "level_max");
    for (const auto& s : samples)
      say("%11.5g %11.5g %17.5g %9.4f %9.4f %11.5g %11.5g %11.5g %11.5g\n", s.time, s.water_fluid,
                  s.water_matrix_theta, s.saturation_mean, s.wet_fraction, s.depth_max, s.depth_mean, s.level, s.level_max);
  }
  // (the level is the water over the plan: water above the surface beside it, draped over the
  // matrix's edges or poured next to it, is left out, and said so)
  if (const auto most = std::max_element(samples.begin(), samples.end(),
                                         [](const InfiltrationSample& a, const InfiltrationSample& b) {
                                           return a.water_above_outside < b.water_above_outside;
                                         });
      most != samples.end() && most->water_above_outside > 0)
    warnings.add(fmt::format("fluid above the surface lies beside the plan (at most {:.4g} m^3, at t = {:.6g} s, "
                             "against {:.4g} m^3 over it): the level counts the water over the plan only "
                             "(water_above_outside; --lateral-lo/--lateral-hi set the plan)",
                             most->water_above_outside, most->time, most->water_above));
  // (rain on a matrix wetted from the start: the depth at --wet is no front from the surface)
  if (!source_in.empty() && samples.size() > 1 && samples.front().n_wet > 0)
    warnings.add(fmt::format("at the first snapshot (t = {:.6g} s) {} of the {} porous particles are already wetted "
                             "(Se >= {:.3g}; the largest Se {:.4g}), down to {:.4g} m: the depth is no wetting front "
                             "from the matrix sources there; --wet above the initial Se tracks one",
                             samples.front().time, samples.front().n_wet, samples.front().n_porous, o.wet_saturation,
                             samples.front().saturation_max, samples.front().depth_max));
  const OutflowSample& last = out.samples.empty() ? OutflowSample{} : out.samples.back();
  if (out.samples.empty())
    say("%s: no rows: outflow and eta unknown\n", t.path.c_str());
  else if (std::isfinite(out.arrival))
    say("arrival at the outlet (first outflow): t = %.6g s (after %.6g s)\n", out.arrival, out.arrival_after);
  else
    say("arrival at the outlet: no outflow up to t = %.6g s\n", last.time);
  if (!out.samples.empty())
    say("at t = %.6g s: requested %.6g m^3, injected %.6g m^3, outflow %.6g m^3 (%.6g kg), eta (Eq. 6.29) %s\n",
              last.time, last.requested, last.injected, last.outflow, rho0 * last.outflow, num6(last.eta).c_str());
  // What eta counts: the water asked for (Q t), retained unless it left. Water a source never
  // placed (a box short of free sites), and a --Q far from the sources' own rate (m^3/s for
  // mL/s), would count as retained, or make eta negative.
  if (!out.samples.empty()) {
    const double asked = column("requested_volume").back();
    if (asked > 0 && last.injected < 0.9 * asked)
      warnings.add(fmt::format("the sources placed {:.4g} of the {:.4g} m^3 asked for by t = {:.6g} s ({} %, less than 90 "
                       "%): eta counts the water never injected as retained (run.json's warnings say which source fell "
                       "short)",
                       last.injected, asked, last.time, percent_text(100 * last.injected / asked, 90)));
    if (c.Q > 0 && asked > 0 && (last.requested > 2 * asked || last.requested < 0.5 * asked))
      warnings.add(fmt::format("--Q {:g} m^3/s gives Q t = {:.4g} m^3 at t = {:.6g} s, {:.3g} times the {:.4g} m^3 the sources "
                       "were asked for (series.csv requested_volume): --Q is in m^3/s",
                       c.Q, last.requested, last.time, last.requested / asked, asked));
    if (last.eta < 0)
      warnings.add(fmt::format("eta = {:.4g} < 0: more water left ({:.4g} m^3) than was {} ({:.4g} m^3)", last.eta,
                       last.outflow, c.Q > 0 ? "given by --Q t" : "requested", last.requested));
    // Particles removed where they left the domain through a closed side (domain.escape =
    // "remove") left through no sink: eta counts their water as retained.
    if (t.column("escaped") >= 0) {
      const double escaped = column("escaped").back();
      if (escaped > 0)
        warnings.add(fmt::format("{:.0f} fluid particles ({:.4g} m^3{}) left the domain through a closed side by t = "
                                 "{:.6g} s and were removed (domain.escape = \"remove\"; series.csv escaped): eta "
                                 "counts them as retained, not as outflow",
                                 escaped, escaped * o.v0,
                                 last.requested > 0 ? fmt::format(", {:.3g} % of the water asked for",
                                                                  100 * escaped * o.v0 / last.requested)
                                                    : std::string(),
                                 last.time));
    }
  }
  if (!boundary_in.empty()) {
    const auto most = std::max_element(boundary_in.begin(), boundary_in.end());
    double scale = 0;  // (a peak above the end by round-off only, 1e-21 m^3 at t = 0, is none;
    for (double v : boundary_in) scale = std::max(scale, std::abs(v));  // nor is a drain's start at 0)
    const std::string peak =
        *most > boundary_in.back() + 1e-9 * scale && *most > 1e-9 * scale
            ? fmt::format(", after a peak of {:.6g} m^3 at t = {:.6g} s", *most,
                          out.samples[std::size_t(most - boundary_in.begin())].time)
            : "";
    say("held-head (fixed_head) or free-drainage boundary: water in %.6g m^3%s up to t = %.6g s%s (series.csv "
        "water_boundary_in; negative: it drained the matrix)\n",
        boundary_in.back(), depth_mm(boundary_in.back()).c_str(), last.time, peak.c_str());
    for (const auto& [body, v] : boundary_by_body)
        say("  body '%s': %.6g m^3%s (series.csv water_boundary_in.%s)\n", body.c_str(), v, depth_mm(v).c_str(),
            body.c_str());
  }
  if (!source_in.empty() && !out.samples.empty()) {
    say("matrix sources ([[matrix_source]]): gave %.6g m^3%s of the %.6g m^3 requested up to t = %.6g s (series.csv "
        "water_source_in, water_source_requested; negative: taken from the matrix)\n",
        source_in.back(), depth_mm(source_in.back()).c_str(), source_requested.back(), last.time);
    for (const auto& [name, v] : source_by_name)
      say("  source '%s': %.6g m^3%s (series.csv water_source_in.%s)\n", name.c_str(), v, depth_mm(v).c_str(),
          name.c_str());
  }
  // The matrix's storage change against what its boundaries and sources gave (a vadose-zone
  // model's balance: top flux + bottom flux = storage change), for a run with either; the
  // rest is the exchange with fluid particles (none in a Richards-only run) and round-off.
  const double storage_change =
      out.samples.empty() ? 0.0 : out.samples.back().water_matrix - out.samples.front().water_matrix;
  const double given_matrix = (boundary_in.empty() ? 0.0 : boundary_in.back()) + (source_in.empty() ? 0.0 : source_in.back());
  if ((!boundary_in.empty() || !source_in.empty()) && !out.samples.empty())
    say("matrix storage change since t = %.6g s: %.6g m^3%s (series.csv water_matrix); sources and boundaries gave "
        "%.6g m^3, the rest %.3g m^3 (the exchange with fluid particles, and round-off)\n",
        out.samples.front().time, storage_change, depth_mm(storage_change).c_str(), given_matrix,
        storage_change - given_matrix);
  const double eta_t = std::isfinite(c.at) ? eta_at(out, at) : NAN;
  if (std::isfinite(c.at))  // (at: --at, or the end row it lies within half an interval of)
    say("eta at t = %.6g s%s: %s\n", at, at != c.at ? fmt::format(" (--at {:.6g} s: the nearest end row)", c.at).c_str() : "", num6(eta_t).c_str());
  say("water balance: max |drift| %.3g\n", out.max_abs_drift);

  if (!c.csv.empty()) {
    // (water_matrix_theta: V0 sum Theta, named apart from series.csv's water_matrix, V0 sum W;
    // it was called water_matrix here until session 39)
    std::string text = "time,n_fluid,n_porous,n_wet,water_fluid,water_matrix_theta,saturation_mean,saturation_max,"
                       "wet_fraction,depth_max,depth_mean,level,level_max,water_above,water_above_outside\n";
    for (const auto& s : samples)
      text += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", num(s.time), s.n_fluid, s.n_porous,
                          s.n_wet, num(s.water_fluid), num(s.water_matrix_theta), num(s.saturation_mean),
                          num(s.saturation_max), num(s.wet_fraction), num(s.depth_max), num(s.depth_mean),
                          num(s.level), num(s.level_max), num(s.water_above), num(s.water_above_outside));
    write_output(c.csv, text);
  }
  if (!c.series_csv.empty()) {
    // water_carried: series.csv's carried remainder (nan for a run whose series.csv predates it)
    const std::vector<double> carried =
        t.column("water_carried") >= 0 ? column("water_carried") : std::vector<double>(out.samples.size(), NAN);
    std::string text =
        "time,requested_volume,injected_volume,outflow_volume,outflow_mass,eta,water_fluid,water_matrix,water_drift,"
        "water_carried";
    text += boundary_in.empty() ? "" : ",water_boundary_in";
    text += source_in.empty() ? "\n" : ",water_source_in\n";
    for (std::size_t k = 0; k < out.samples.size(); ++k) {
      const auto& s = out.samples[k];
      text += fmt::format("{},{},{},{},{},{},{},{},{},{}", num(s.time), num(s.requested), num(s.injected),
                          num(s.outflow), num(rho0 * s.outflow), num(s.eta), num(s.water_fluid),
                          num(s.water_matrix), num(s.drift), num(carried[k]));
      text += boundary_in.empty() ? "" : fmt::format(",{}", num(boundary_in[k]));
      text += source_in.empty() ? "\n" : fmt::format(",{}\n", num(source_in[k]));
    }
    write_output(c.series_csv, text);
  }
  if (!c.json.empty()) {
    auto jnum = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    nlohmann::json j;
    j["run"] = run.dir;  // (as every run-mode JSON has it)
    j["depth_axis"] = fmt::format("{}{}", o.down.sign > 0 ? "+" : "-", ax);
    j["surface"] = samples.empty() ? nlohmann::json() : jnum(surface);
    j["wet_saturation"] = o.wet_saturation;
    j["arrival"] = jnum(out.arrival);
    j["arrival_after"] = jnum(out.arrival_after);
    j["eta_final"] = jnum(last.eta);
    j["eta_at"] = jnum(eta_t);
    j["at"] = jnum(c.at);
    j["outflow_volume"] = last.outflow;
    j["outflow_mass"] = rho0 * last.outflow;
    j["requested_volume"] = last.requested;
    j["max_abs_drift"] = out.max_abs_drift;
    if (!boundary_in.empty()) j["water_boundary_in"] = boundary_in.back();
    if (!boundary_by_body.empty()) {
      j["water_boundary_in_by_body"] = nlohmann::json::object();
      for (const auto& [body, v] : boundary_by_body) j["water_boundary_in_by_body"][body] = v;
    }
    j["plan_area"] = plan_area > 0 ? nlohmann::json(plan_area) : nlohmann::json();
    if (!out.samples.empty() && (!boundary_in.empty() || !source_in.empty())) j["water_matrix_change"] = storage_change;
    if (!source_in.empty()) {
      j["water_source_in"] = source_in.back();
      j["water_source_requested"] = source_requested.back();
      j["water_source_in_by_source"] = nlohmann::json::object();
      for (const auto& [name, v] : source_by_name) j["water_source_in_by_source"][name] = v;
    }
    warnings.into(j);
    j["snapshots"] = nlohmann::json::array();
    for (const auto& s : samples)
      j["snapshots"].push_back({{"time", s.time}, {"n_fluid", s.n_fluid}, {"n_porous", s.n_porous}, {"n_wet", s.n_wet},
                                {"water_fluid", s.water_fluid}, {"water_matrix_theta", s.water_matrix_theta},
                                {"saturation_mean", jnum(s.saturation_mean)}, {"saturation_max", jnum(s.saturation_max)},
                                {"wet_fraction", jnum(s.wet_fraction)}, {"depth_max", s.depth_max},
                                {"depth_mean", s.depth_mean}, {"level", s.level}, {"level_max", s.level_max},
                                {"water_above", s.water_above}, {"water_above_outside", s.water_above_outside}});
    // Per series.csv row, as --series-csv has them: the outflow and eta (Eq. 6.29; null while
    // nothing was requested, as eta_final), so that eta(t) needs no second output.
    j["series"] = nlohmann::json::array();
    for (const OutflowSample& s : out.samples)
      j["series"].push_back({{"time", s.time}, {"requested_volume", s.requested}, {"injected_volume", s.injected},
                             {"outflow_volume", s.outflow}, {"outflow_mass", rho0 * s.outflow}, {"eta", jnum(s.eta)}});
    write_output(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

// pfsph analyze sliding: velocity, Ca and Bo of a sliding droplet over a run's snapshots (Eq. 4.28-4.30).
#include "analyze/commands.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "analysis/clusters.hpp"
#include "analysis/sliding.hpp"
#include "analyze/outputs.hpp"
#include "analyze/run_inputs.hpp"
#include "cli_checks.hpp"
#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

// "x", "-y", ... or "a,b,c".
Vec3 parse_direction(const std::string& text) {
  if (text.find(',') == std::string::npos) {
    const AxisDirection a = axis_direction_option("--direction", text);
    Vec3 e;
    e[a.axis] = a.sign;
    return e;
  }
  Vec3 e;
  std::size_t pos = 0;
  double big = 0;
  for (int d = 0; d < 3; ++d) {
    const std::size_t end = text.find(',', pos);
    if ((d < 2) == (end == std::string::npos))
      throw std::invalid_argument("--direction '" + text + "': expected an axis (e.g. -y) or three numbers a,b,c");
    const std::optional<double> v = whole_number_text(text.substr(pos, end - pos));
    if (!v)
      throw std::invalid_argument("--direction '" + text + "': component " + std::to_string(d + 1) +
                                  " is not a finite number");
    e[d] = *v;
    big = std::max(big, std::abs(*v));
    pos = end + 1;
  }
  if (!(big > 0)) throw std::invalid_argument("--direction '" + text + "': zero vector");
  e = (1.0 / big) * e;  // (first to the largest component: |e| of 1e308s would overflow)
  return (1.0 / norm(e)) * e;
}

}  // namespace

int analyze_sliding_cli(const SlidingCli& c) {
  check_window(c.t_from, c.t_to);
  const RunSeries run = load_run_series(c.run);
  check_outputs({{"--csv", c.csv}, {"--json", c.json}}, run.inputs());
  SlidingOptions o;
  o.sigma = c.sigma;
  // (A time-dependent mu, like g below: the value at the window's start, or the schedule's end;
  // so too the values a restart's --set changed.)
  const double t_case = std::isfinite(c.t_from) ? c.t_from : INFINITY;
  const RunSeries then = case_at(run, t_case);
  o.mu = std::isfinite(c.mu) ? c.mu : case_number_at(then, "fluid", "mu", t_case, 1.296e-3);
  const double rho0 = case_number(run, "particles", "rho0", 1000, /*positive=*/true);
  o.rho = std::isfinite(c.rho) ? c.rho : rho0;
  // With a time-dependent g (e.g. tilted after start-up), the gravity in effect at the start
  // of the analysis window, or at the end of the schedule when no window is given.
  const Vec3 gvec = case_gravity_at(then, t_case);
  const double gn = norm(gvec);
  o.g = std::isfinite(c.g) ? c.g : gn;
  const double dx = std::isfinite(c.dx) ? c.dx : case_number(run, "particles", "dx", NAN, /*positive=*/true);
  if (!(dx > 0)) throw std::runtime_error(run.dir + ": no run.json with particles.dx; pass --dx");
  o.particle_volume = dx * dx * dx;  // m0 / rho0
  // The droplet touches the surface when a fluid particle lies within the pairwise force's
  // reach h of a solid particle (run.json's particles.h; the dissertation's 3.42 dx without it).
  const double h_case = case_number(run, "particles", "h", NAN, /*positive=*/true);
  const double reach = std::isfinite(h_case) ? h_case : 3.42 * dx;
  o.t_from = c.t_from;
  o.t_to = c.t_to;
  // Where the gravity came from, for the messages: run.json's, at the window's start with a
  // schedule (its end without --from), or the default without run.json.
  const bool g_schedule = !case_key(then, "gravity", "g_schedule").is_null();
  const std::string g_where =
      then.cas.is_null()
          ? fmt::format("(the default: {} has no run.json)", run.dir)
          : fmt::format("in {}{}", then.json_path,
                        !g_schedule              ? std::string()
                        : std::isfinite(c.t_from) ? fmt::format(" at t = {:.6g} s (the window's start, on its "
                                                                "gravity.g_schedule)", c.t_from)
                                                  : std::string(" at the end of its gravity.g_schedule"));
  const std::string g_text = fmt::format("gravity ({:.6g}, {:.6g}, {:.6g}) m/s^2 {}", gvec.x, gvec.y, gvec.z, g_where);

  // On periodic axes the droplet is followed across the faces: each snapshot's fluid is
  // unwrapped next to the last centroid (the first next to its circular mean).
  PeriodicLengths periodic;
  const std::array<bool, 3> per = case_periodic(run);
  for (int a = 0; a < 3; ++a)
    if (per[a]) {
      const Vec3 lo = case_domain(run, "lo"), hi = case_domain(run, "hi");
      if (!(hi[a] > lo[a])) bad_key(run, "domain.hi", "a corner above domain.lo on a periodic axis");
      periodic.L[a] = hi[a] - lo[a];
      periodic.lo[a] = lo[a];
    }
  bool have_reference = false;
  Vec3 reference;
  std::vector<SlidingSample> samples;
  // The solids do not move: those of the first snapshot that has any (with
  // output.solids_every_snapshot = false the later ones keep only the porous solids), or of a
  // later one with more.
  SolidProximity solids;
  std::size_t n_solids = 0;
  for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
    const std::string& path = run.snapshots[k].second;
    const Snapshot s = read_listed_snapshot(run, k);
    auto [idx, pos] = fluid_of(s);
    if (s.position.size() - idx.size() > n_solids) {
      std::vector<Vec3> sp;
      for (std::size_t i = 0; i < s.position.size(); ++i)
        if (s.type[i] != 0) sp.push_back(s.position[i]);
      solids = SolidProximity(sp, reach, periodic);
      n_solids = sp.size();
    }
    if (pos.empty()) {
      // (a run that ended out of fluid, or whose droplet had not come in yet: as contact-angle's
      // snapshots without a fit, left out with a note; the window needs two with fluid)
      std::fprintf(stderr, "pfsph: note: %s (t = %.6g s): no fluid particles; left out%s\n", path.c_str(), s.time,
                   s.time >= o.t_from && s.time <= o.t_to ? "" : " (outside the window)");
      continue;
    }
    if (periodic.any()) {
      if (!have_reference) reference = periodic_centre(pos, periodic);
      unwrap_near(pos, reference, periodic);
    }
    if (c.largest) {
      const Clusters cl = find_clusters(pos, 1.5 * dx);
      const std::uint32_t best =
          std::uint32_t(std::max_element(cl.size.begin(), cl.size.end()) - cl.size.begin());
      std::vector<std::size_t> keep_idx;
      std::vector<Vec3> keep;
      for (std::size_t i = 0; i < pos.size(); ++i)
        if (cl.label[i] == best) {
          keep_idx.push_back(idx[i]);
          keep.push_back(pos[i]);
        }
      idx.swap(keep_idx);
      pos.swap(keep);
    }
    const std::vector<Vec3> vel = field_vec3(s, path, "velocity", idx);
    std::vector<double> rho;
    if (const SnapshotField* f = finite_field(s, path, "density", 1, idx))
      for (std::size_t i : idx) rho.push_back(f->values[i]);
    samples.push_back(sliding_sample(s.time, pos, vel.empty() ? nullptr : &vel, rho.empty() ? nullptr : &rho,
                                     rho0 * o.particle_volume));
    if (!solids.empty()) samples.back().gap = solids.nearest(pos);
    reference = samples.back().centroid;
    have_reference = true;
  }
  const std::string run_times = fmt::format("the run's {} snapshots span t = {:.6g} .. {:.6g} s",
                                            run.snapshots.size(), run.snapshots.front().first,
                                            run.snapshots.back().first);
  if (samples.empty())
    throw std::runtime_error(fmt::format("{}: no fluid particles in any snapshot ({}): no droplet to follow",
                                         run.dir, run_times));

  // The surface: the first surface body's normal (rotated by inclination_deg about z), else +y.
  Vec3 normal{0, 1, 0};
  std::string surface_name;  // (empty: no surface body, the default +y)
  double inclination = 0;
  {
    const nlohmann::json bodies = run.cas.is_object() ? run.cas.value("body", nlohmann::json()) : nullptr;
    if (!bodies.is_null() && !bodies.is_array()) bad_key(run, "body", "an array of bodies");
    for (const auto& b : bodies.is_array() ? bodies : nlohmann::json::array()) {
      if (!b.is_object() || !b.contains("shape") || b["shape"] != "surface" || !b.contains("surface")) continue;
      const nlohmann::json inc = b["surface"].is_object() ? b["surface"].value("inclination_deg", nlohmann::json(0.0))
                                                          : nlohmann::json();
      if (!inc.is_number()) bad_key(run, "body.surface.inclination_deg", "a number");
      inclination = inc.get<double>();
      const double a = inclination * M_PI / 180;
      normal = {std::sin(a), std::cos(a), 0};
      surface_name = b.contains("name") && b["name"].is_string() ? b["name"].get<std::string>() : "";
      if (surface_name.empty()) surface_name = "(unnamed)";
      break;
    }
  }
  const std::string surface_text =
      surface_name.empty() ? std::string("the default horizontal surface (no surface body in the run's case: normal +y)")
                           : fmt::format("the surface of body '{}' (inclination_deg = {:g}, normal ({:.4g}, {:.4g}, "
                                         "{:.4g}))",
                                         surface_name, inclination, normal.x, normal.y, normal.z);
  Warnings warnings;
  Vec3 downhill;
  double alpha_down = 0;
  const bool has_downhill = downhill_from_gravity(gvec, normal, downhill, alpha_down);
  if (!c.direction.empty()) {
    o.direction = parse_direction(c.direction);
    const double eg = dot(o.direction, gvec);
    const std::string e_text =
        fmt::format("--direction {}: the direction ({:.4g}, {:.4g}, {:.4g})", c.direction, o.direction.x,
                    o.direction.y, o.direction.z);
    const std::string down_text =
        has_downhill ? fmt::format("; downhill along {} is ({:.4g}, {:.4g}, {:.4g})", surface_name.empty()
                                       ? std::string("the default horizontal surface") : "body '" + surface_name + "'",
                                   downhill.x, downhill.y, downhill.z)
                     : std::string();
    // (as --alpha's range, 0 to 90 deg: an uphill direction, alpha < 0, is refused)
    if (gn > 0 && eg < -1e-9 * gn)
      throw std::runtime_error(fmt::format(
          "{} points uphill under {} (e . g = {:.4g} m/s^2 < 0: alpha would be {:.3g} deg, and --alpha takes 0 to 90): "
          "expected a direction with a component along gravity{}",
          e_text, g_text, eg, std::asin(std::clamp(eg / gn, -1.0, 1.0)) * 180 / M_PI, down_text));
    if (gn > 0 && std::abs(eg) <= 1e-9 * gn && !std::isfinite(c.alpha))
      warnings.add(fmt::format("{} lies across {} (e . g = 0): alpha = 0 and Bo sin(alpha) = 0; pass --alpha, "
                                     "or a direction with a component along gravity{}",
                                     e_text, g_text, down_text));
    // (a sliding droplet moves along its surface: a direction out of it, e.g. along the normal,
    // measures something else and takes its alpha from that)
    const double out = std::asin(std::min(1.0, std::abs(dot(o.direction, normal)))) * 180 / M_PI;
    if (!surface_name.empty() && out > 1)
      warnings.add(fmt::format("{} leaves {} at {:.3g} deg: a sliding droplet moves along its surface, so v "
                                     "and alpha are not its slide's{}",
                                     e_text, surface_text, out, down_text));
  } else if (!has_downhill) {
    if (!(gn > 0))
      throw std::runtime_error(fmt::format("{}: cannot infer the downhill direction: gravity is zero {}; pass "
                                           "--direction (and --g and --alpha for Bo and alpha)",
                                           run.dir, g_where));
    throw std::runtime_error(fmt::format(
        "{}: cannot infer the downhill direction: {} is normal to {}, so it has no downhill part; pass --direction{}",
        run.dir, g_text, surface_text, g_schedule ? ", or a --from after the schedule tilts gravity" : ""));
  } else {
    o.direction = downhill;
  }
  const double alpha_run = gn > 0 ? std::asin(std::clamp(dot(o.direction, gvec) / gn, -1.0, 1.0)) * 180 / M_PI : 0;
  o.alpha_deg = std::isfinite(c.alpha) ? c.alpha : alpha_run;
  // The drive of the slide, for the steadiness test: the run's gravity along e.
  o.g_along = gn > 0 ? std::max(0.0, dot(o.direction, gvec)) : 0;
  // Unit slips: sigma in mN/m, mu in mPa s, alpha in radians or from another run; each is used as
  // given, with a warning.
  if (!(o.sigma >= 1e-3 && o.sigma <= 1))
    warnings.add(fmt::format("--sigma {:g} N/m lies outside 0.001 .. 1 N/m, the range of liquids' surface tensions "
                             "(water 0.0728 N/m): sigma is in N/m{}; Ca and Bo are computed with it as given",
                             o.sigma,
                             o.sigma > 1 ? fmt::format(" ({:g} mN/m would be {:g} N/m)", o.sigma, o.sigma * 1e-3)
                                         : std::string()));
  if (!(o.mu >= 1e-5 && o.mu <= 10))
    warnings.add(fmt::format("mu = {:g} Pa s ({}) lies outside 1e-5 .. 10 Pa s (water 1.0e-3 Pa s): mu is in Pa s{}; "
                             "Ca is computed with it as given",
                             o.mu, std::isfinite(c.mu) ? std::string("--mu") : "fluid.mu in " + then.json_path,
                             o.mu > 10 ? fmt::format(" ({:g} mPa s would be {:g} Pa s)", o.mu, o.mu * 1e-3)
                                       : std::string()));
  // (a --mu other than the run's: Ca = mu v/sigma of another fluid than the one simulated)
  if (const double mu_run = case_number_at(then, "fluid", "mu", t_case, NAN);
      std::isfinite(c.mu) && std::isfinite(mu_run) && std::abs(c.mu / mu_run - 1) > 0.1) {
    const double ratio = c.mu / mu_run;
    warnings.add(fmt::format("--mu {:g} Pa s is {:.4g} times the run's fluid.mu = {:g} Pa s ({}){}: Ca = mu v/sigma "
                             "uses --mu's",
                             c.mu, ratio, mu_run, then.json_path,
                             ratio > 300 && ratio < 3000 ? " (--mu is in Pa s: a value in mPa s?)" : ""));
  }
  if (std::isfinite(c.alpha) && gn > 0 && std::abs(c.alpha - alpha_run) > 1)
    warnings.add(fmt::format("--alpha {:g} deg disagrees with the run's gravity: {} gives alpha = {:.4g} deg along the "
                             "downhill direction ({:.4g}, {:.4g}, {:.4g}){}; sin(alpha) and Bo sin(alpha) use --alpha's "
                             "{:g} deg",
                             c.alpha, g_text, alpha_run, o.direction.x, o.direction.y, o.direction.z,
                             c.alpha <= M_PI / 2 + 1e-9
                                 ? fmt::format(" (--alpha is in degrees: {:g} rad would be {:.4g} deg)", c.alpha,
                                               c.alpha * 180 / M_PI)
                                 : std::string(),
                             c.alpha));
  // Without gravity Bo is 0 (and alpha, unless given): a droplet that slides, driven otherwise,
  // or a run whose gravity was meant to be set.
  if (!(o.g > 0))
    warnings.add(fmt::format("g = 0 ({}): Bo = rho g V^(2/3)/sigma and Bo sin(alpha) are 0; pass --g (and "
                                   "--alpha) for the gravity the slide stands for",
                                   std::isfinite(c.g) ? std::string("--g 0") : "gravity is zero " + g_where));
  else if (!(gn > 0) && !std::isfinite(c.alpha))
    warnings.add(fmt::format("alpha = 0: gravity is zero {}, so --direction gives no inclination and Bo "
                                   "sin(alpha) = 0; pass --alpha",
                                   g_where));

  o.contact_reach = n_solids > 0 ? reach : 0;
  SlidingResult r;
  try {
    r = analyze_sliding(samples, o);
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format(
        "{}: {} ({}{})", run.dir, e.what(), run_times,
        samples.size() == run.snapshots.size()
            ? std::string()
            : fmt::format("; {} with fluid, t = {:.6g} .. {:.6g} s", samples.size(), samples.front().time,
                          samples.back().time)));
  }
  // (each input is a finite number; large ones can still overflow V, Ca or Bo)
  if (!(std::isfinite(r.volume) && std::isfinite(r.Ca) && std::isfinite(r.Bo) && std::isfinite(r.Bo_sin_alpha)))
    throw std::runtime_error(fmt::format("V = {}, Ca = {}, Bo = {}: not finite numbers; check --dx, --sigma, "
                                         "--mu, --rho and --g", r.volume, r.Ca, r.Bo));
  // The landing: snapshots in the window with the droplet in the air were left out of it.
  if (!r.airborne_times.empty()) {
    const std::size_t k = r.airborne_times.size();
    std::string at;
    for (std::size_t i = 0; i < k && i < 4; ++i) at += fmt::format("{}{:.6g}", i ? ", " : "", r.airborne_times[i]);
    if (k > 4) at += fmt::format(", ... {:.6g}", r.airborne_times.back());
    warnings.add(fmt::format("{} snapshot{} in the window show{} the droplet in the air (no fluid particle within "
                             "h = {:.4g} m of a solid: falling before it lands, or off the surface), at t = {} s: left "
                             "out of the window, which spans t = {:.6g} .. {:.6g} s with the droplet on the surface",
                             k, k == 1 ? "" : "s", k == 1 ? "s" : "", reach, at, r.t0, r.t1));
  }
  // Steadiness (src/analysis/sliding.hpp): the acceleration against the drive g sin(alpha) (the
  // run's gravity along e), and the change of v across the window; a droplet that moves less than
  // half a particle spacing, or has come to rest by the window's end, is pinned.
  const std::string window_text = fmt::format("the window t = {:.6g} .. {:.6g} s", r.t0, r.t1);
  const std::string last_text =
      r.n_end == 1 ? std::string("its last snapshot") : fmt::format("its last {} snapshots", r.n_end);
  const std::string accel_text =
      o.g_along > 0 ? fmt::format("dv/dt = {:.3g} m/s^2 = {:.2f} g sin(alpha) (g sin(alpha) = {:.4g} m/s^2, the run's "
                                  "gravity along the downhill direction)",
                                  r.accel, r.accel_rel, o.g_along)
                    : fmt::format("dv/dt = {:.3g} m/s^2 (no gravity along the downhill direction)", r.accel);
  const std::string criterion_text =
      fmt::format("a steady slide needs {}a change of v across the window of at most 30 % at that rate (here {:.0f} "
                  "%; drift_rel = {:.3g})",
                  o.g_along > 0 ? fmt::format("|dv/dt| <= 0.1 g sin(alpha) = {:.3g} m/s^2 and ", 0.1 * o.g_along)
                                : std::string(),
                  100 * r.drift_rel_max, r.drift_rel);
  if (r.state == SlidingState::pinned && r.moves_little)
    warnings.add(fmt::format("the droplet moves {:.3g} m over {}, less than half a particle spacing (dx = {:g} m): it "
                             "does not slide (pinned, or too short a window), so v, Ca and Bo sin(alpha) describe no "
                             "slide",
                             std::abs(r.v) * (r.t1 - r.t0), window_text, dx));
  else if (r.state == SlidingState::pinned)
    warnings.add(fmt::format("the droplet has come to rest by the end of {}: its velocity over {} is {:.3g} m/s, {:.0f} "
                             "% of its mean {:.3g} m/s over the window: it moved (fell or slid), then pinned; reported "
                             "as pinned, not as sliding at the mean, so v, Ca and Bo sin(alpha) describe no slide",
                             window_text, last_text, r.v_end, 100 * std::abs(r.v_end / r.v), r.v));
  else if (r.state == SlidingState::accelerating) {
    // (a later --from only shortens the window: the droplet accelerates on through the run's end)
    std::string longer = "run longer (a later time.end, or pfsph run --restart with --set time.end=...)";
    if (std::isfinite(r.tau) && r.accel_rel > kSteadyAccelFraction) {
      const double more = r.tau * std::log(r.accel_rel / kSteadyAccelFraction);
      longer += fmt::format(": with a drag linear in v (dv/dt = g sin(alpha) - v/tau) the window gives tau ~ {:.3g} "
                            "ms, so |dv/dt| falls to 0.1 g sin(alpha) about {:.3g} ms after the window's middle, at t "
                            "~ {:.3g} s, and the terminal velocity would be ~ {:.3g} m/s",
                            r.tau * 1e3, more * 1e3, 0.5 * (r.t0 + r.t1) + more, o.g_along * r.tau);
    } else if (o.g_along > 0 && r.accel_rel >= 1) {
      longer += ": no drag shows yet (it accelerates at g sin(alpha) or more)";
    }
    warnings.add(fmt::format("the slide is not steady over {}: the droplet is still accelerating, {}; {}: v is its "
                             "mean velocity over the window, no steady velocity. A later --from does not help; {}",
                             window_text, accel_text, criterion_text, longer));
  } else if (r.state == SlidingState::decelerating) {
    warnings.add(fmt::format("the slide is not steady over {}: the droplet is slowing down, {}; {}; its velocity over "
                             "{} is {:.3g} m/s against the mean {:.3g} m/s: it may come to rest (pin); run longer to "
                             "see whether it stops or slides on steadily",
                             window_text, accel_text, criterion_text, last_text, r.v_end, r.v));
  }

  const bool steady = r.state == SlidingState::steady;
  say("run: %s (%zu snapshots; window %.6g .. %.6g s, %zu snapshots)\n", run.dir.c_str(),
              r.series.size(), r.t0, r.t1, r.n_window);
  say("downhill direction (%.4f, %.4f, %.4f), alpha = %.3g deg from the horizontal\n",
              o.direction.x, o.direction.y, o.direction.z, o.alpha_deg);
  if (o.contact_reach > 0) {
    std::size_t air = 0;
    for (const SlidingPoint& p : r.series) air += p.airborne;
    say("surface contact (a fluid particle within h = %.4g m of one of %zu solid particles): %zu of %zu "
                "snapshots, %zu in the air\n",
                reach, n_solids, r.series.size() - air, r.series.size(), air);
  } else {
    say("surface contact: not checked (no solid particles in the snapshots)\n");
  }
  say("%12s %8s %12s %12s %12s %12s %12s\n", "time [s]", "n", "x [m]", "v_centroid", "v_particles", "v_cross",
              "gap [m]");
  for (const SlidingPoint& p : r.series)
    say("%12.6g %8zu %12.6g %12.5g %12.5g %12.5g %12s\n", p.time, p.n, p.position, p.v_centroid,
                p.v_particles, p.v_cross,
                std::isnan(p.gap) ? "-" : p.airborne ? "in the air" : fmt::format("{:.4g}", p.gap).c_str());
  say("%s v: %.6g m/s (centroid fit %.6g m/s); drift dv/dt %.4g m/s^2 (%.3g of v over the window)\n",
              steady ? "steady velocity" : "mean velocity over the window (not steady)", r.v, r.v_centroid_fit,
              r.drift, r.drift_rel);
  say("state: %s; dv/dt over the window's later half %.4g m/s^2%s; velocity at the window's end %.6g m/s "
              "(%s)\n",
              to_string(r.state), r.drift_late,
              o.g_along > 0 ? fmt::format(" (the larger of the two, {:.3g} g sin(alpha))", r.accel_rel).c_str() : "",
              r.v_end, last_text.c_str());
  say("V = N dx^3 (N = %zu): %.6g m^3; from the core density, N m0/rho_core: %.6g m^3\n", r.n_particles,
              r.volume, r.volume_measured);
  say("Ca = mu v/sigma (Eq. 4.29)%s: %.6g; Bo = rho g V^(2/3)/sigma (Eq. 4.30): %.6g; Bo sin(alpha): %.6g\n",
              steady ? "" : ", of the mean velocity (not steady)", r.Ca, r.Bo, r.Bo_sin_alpha);
  say("(sigma %.6g N/m, mu %.6g Pa s, rho %.6g kg/m^3, g %.6g m/s^2)\n", o.sigma, o.mu, o.rho, o.g);

  if (!c.csv.empty()) {
    std::string t = "time,n,cx,cy,cz,position,v_centroid,v_particles,v_cross,gap,airborne\n";
    for (const SlidingPoint& p : r.series)
      t += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", num(p.time), p.n, num(p.centroid.x), num(p.centroid.y),
                       num(p.centroid.z), num(p.position), num(p.v_centroid), num(p.v_particles), num(p.v_cross),
                       std::isfinite(p.gap) ? num(p.gap) : std::string(), std::isnan(p.gap) ? "" : p.airborne ? "1" : "0");
    write_output(c.csv, t);
  }
  if (!c.json.empty()) {
    using nlohmann::json;
    auto jn = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    json j = {{"run", run.dir}, {"direction", {o.direction.x, o.direction.y, o.direction.z}},
              {"alpha_deg", o.alpha_deg}, {"sigma", o.sigma}, {"mu", o.mu}, {"rho", o.rho}, {"g", o.g},
              {"t0", r.t0}, {"t1", r.t1}, {"n_window", r.n_window}, {"v", r.v},
              {"t_from", r.t0}, {"t_to", r.t1},  // (t0, t1 under the other run-mode JSONs' names)
              {"v_centroid_fit", r.v_centroid_fit}, {"drift", r.drift}, {"drift_rel", r.drift_rel},
              {"n_particles", r.n_particles}, {"volume", r.volume}, {"volume_measured", jn(r.volume_measured)},
              {"Ca", r.Ca}, {"Bo", r.Bo}, {"Bo_measured", jn(r.Bo_measured)}, {"sin_alpha", r.sin_alpha},
              {"Bo_sin_alpha", r.Bo_sin_alpha}, {"state", to_string(r.state)}, {"steady", steady},
              {"v_end", r.v_end}, {"n_end", r.n_end}, {"drift_late", r.drift_late}, {"accel", r.accel},
              {"g_along", o.g_along}, {"accel_rel", jn(r.accel_rel)}, {"drift_rel_max", jn(r.drift_rel_max)},
              {"tau", jn(r.tau)}, {"contact_reach", o.contact_reach > 0 ? json(o.contact_reach) : json(nullptr)},
              {"n_airborne", r.airborne_times.size()}};
    warnings.into(j);
    j["series"] = json::array();
    for (const SlidingPoint& p : r.series)
      j["series"].push_back({{"time", p.time}, {"n", p.n}, {"centroid", {p.centroid.x, p.centroid.y, p.centroid.z}},
                             {"position", p.position}, {"v_centroid", p.v_centroid},
                             {"v_particles", jn(p.v_particles)}, {"v_cross", jn(p.v_cross)}, {"gap", jn(p.gap)},
                             {"airborne", std::isnan(p.gap) ? json(nullptr) : json(p.airborne)}});
    write_output(c.json, json_text(j));
  }
  return 0;
}

}  // namespace pfsph::cli

// pfsph export of a run's snapshot (export_snapshot.hpp).
#include "export_snapshot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <fmt/format.h>

#include "analyze/run_inputs.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/vtk.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

namespace {

// The snapshot's particles checked against another case given with --case, whose box,
// spacing and materials the export writes (a snapshot of another run was written with atoms
// outside the box it declared, its walls as that case's porous rock): the particles within
// the box (dx/2 of it; fluid within the cut/2 a run lets it go past a closed side before it
// stops), the spacing of the snapshot's lattice (the median distance to the nearest neighbour
// of up to 2000 particles) within a factor 1.5 of the case's dx, and each solid's material
// porous where the snapshot's water says it was (an impermeable solid carries theta = psi =
// saturation = 0, which no porous one does).
// A run keeps fluid that has gone less than h (1 + run.skin) / 2 past a closed side; such
// particles would be written outside the box the file declares (the domain), where LAMMPS
// read_data (boundary f) assigns them to no processor and a file body refuses them. Said
// before the file is written: how many, along which closed axes and how far.
void warn_outside_domain(const ExportOptions& o, const std::string& format, const Snapshot& s, const CaseConfig& cfg) {
  std::vector<bool> outside(s.position.size(), false);
  std::string along;
  for (int a = 0; a < 3; ++a) {
    if (cfg.periodic[a]) continue;
    std::size_t below = 0, above = 0;
    double far_below = 0, far_above = 0;
    for (std::size_t i = 0; i < s.position.size(); ++i) {
      const double r = s.position[i][a];
      if (r < cfg.lo[a]) ++below, far_below = std::max(far_below, cfg.lo[a] - r), outside[i] = true;
      if (r >= cfg.hi[a]) ++above, far_above = std::max(far_above, r - cfg.hi[a]), outside[i] = true;
    }
    if (below > 0)
      along += fmt::format("{}{} below {}lo {:g} (by up to {:.3g} m)", along.empty() ? "" : ", ", below, "xyz"[a],
                           cfg.lo[a], far_below);
    if (above > 0)
      along += fmt::format("{}{} above {}hi {:g} (by up to {:.3g} m)", along.empty() ? "" : ", ", above, "xyz"[a],
                           cfg.hi[a], far_above);
  }
  const auto count = std::size_t(std::count(outside.begin(), outside.end(), true));
  if (count == 0) return;
  std::fprintf(export_warning_stream(o),
               "pfsph: warning: --out %s: %zu of the snapshot's particles lie outside the domain along its closed axes "
               "(%s), where the run lets fluid go before it stops or removes it: %s; import the file into a case whose "
               "domain holds them\n",
               o.out.c_str(), count, along.c_str(),
               format == "lammps"
                   ? "the file gives the domain as its box, and LAMMPS read_data (boundary f) does not assign atoms "
                     "outside the box (give it a larger box or boundary s), nor does a file body of this case take them"
                   : "a file body of this case refuses them");
}

void check_against_case(const Snapshot& s, const std::string& snap, const CaseConfig& cfg, const std::string& named) {
  const std::size_t n = s.position.size();
  const double dx = cfg.dx;
  for (std::size_t i = 0; i < n; ++i) {
    const double slack = s.type[i] == 0 ? std::max(0.5 * dx, 0.5 * cfg.h * (1.0 + cfg.skin)) : 0.5 * dx;
    for (int a = 0; a < 3; ++a)
      if (!(s.position[i][a] >= cfg.lo[a] - slack && s.position[i][a] <= cfg.hi[a] + slack))
        throw CaseError(fmt::format(
            "{}: the {} particle {} of {} at ({:.9g}, {:.9g}, {:.9g}) lies outside its domain along {} [{}, {}] (by "
            "more than {:.3g} m): expected the snapshot's own case, or one whose box holds its particles (the file "
            "written would hold atoms outside the box it declares)",
            named, s.type[i] == 0 ? "fluid" : "solid", i, snap, s.position[i].x, s.position[i].y, s.position[i].z,
            "xyz"[a], cfg.lo[a], cfg.hi[a], slack));
  }
  // The spacing: nearest neighbours found in the 27 cells of side 2 dx around each sample.
  if (n >= 2) {
    const double cell = 2.0 * dx;
    using Key = std::array<std::int64_t, 3>;
    auto key_of = [&](const Vec3& r) {
      Key k;
      for (int a = 0; a < 3; ++a) k[a] = std::int64_t(std::floor((r[a] - cfg.lo[a]) / cell));
      return k;
    };
    std::vector<std::pair<Key, std::uint32_t>> cells(n);
    for (std::size_t i = 0; i < n; ++i) cells[i] = {key_of(s.position[i]), std::uint32_t(i)};
    std::sort(cells.begin(), cells.end());
    const std::size_t stride = std::max<std::size_t>(1, n / 2000);
    std::vector<double> nearest;
    for (std::size_t i = 0; i < n; i += stride) {
      const Key k = key_of(s.position[i]);
      double best = std::numeric_limits<double>::infinity();
      for (int ox = -1; ox <= 1; ++ox)
        for (int oy = -1; oy <= 1; ++oy)
          for (int oz = -1; oz <= 1; ++oz) {
            const Key c{k[0] + ox, k[1] + oy, k[2] + oz};
            auto it = std::lower_bound(cells.begin(), cells.end(), std::pair<Key, std::uint32_t>{c, 0});
            for (; it != cells.end() && it->first == c; ++it) {
              const double d = norm(s.position[it->second] - s.position[i]);
              if (d > 0) best = std::min(best, d);  // (not itself, nor a particle at its very place)
            }
          }
      nearest.push_back(best);
    }
    std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
    const double spacing = nearest[nearest.size() / 2];
    if (!(spacing >= dx / 1.5 && spacing <= 1.5 * dx))
      throw CaseError(fmt::format(
          "{}: its particles.dx = {} m, but the particles of {} lie {} apart (the median distance to the nearest "
          "neighbour of {} of them): expected the snapshot's own case, or one of its spacing (the file's masses "
          "are rho0 dx^3)",
          named, dx, snap,
          std::isfinite(spacing) ? fmt::format("{:.4g} m", spacing) : fmt::format("more than {:.4g} m", cell),
          nearest.size()));
  }
  // The materials: porous where the snapshot's water says so.
  auto field = [&](const char* name) -> const float* {
    const auto it = s.fields.find(name);
    return it != s.fields.end() && it->second.components == 1 && it->second.values.size() == n
               ? it->second.values.data()
               : nullptr;
  };
  const float *theta = field("theta"), *psi = field("psi"), *sat = field("saturation");
  if (!theta || !psi || !sat || s.material.size() != n) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.type[i] == 0 || s.material[i] >= cfg.materials.size()) continue;
    const SolidMaterial& m = cfg.materials[s.material[i]];
    const bool dry_wall = theta[i] == 0 && psi[i] == 0 && sat[i] == 0;
    if (m.porous == !dry_wall) continue;
    throw CaseError(fmt::format(
        "{}: its material index {} is \"{}\", {}, but the snapshot's solid particle {} of that index {} (theta = "
        "{:g}, psi = {:g} m, saturation = {:g}): expected the snapshot's own case, or one whose materials are its "
        "run's, in the same order",
        named, s.material[i], m.name, m.porous ? "porous" : "impermeable", i,
        dry_wall ? "carries no water, as an impermeable solid of its run" : "carries water, as a porous solid of its run",
        theta[i], psi[i], sat[i]));
  }
}

}  // namespace

bool is_snapshot_path(const std::string& path) { return fs::path(path).extension() == ".vtu"; }

int export_snapshot(const ExportOptions& o) {
  try {
    const std::string& snap = o.case_path;
    // (the run's files named as the snapshot was given: relative to this folder when it was)
    auto shown = [&](const fs::path& f) {
      return fs::path(snap).is_relative() ? f.lexically_proximate(fs::current_path()).string() : f.string();
    };
    const fs::path run = run_dir_of_snapshot(snap);
    const std::string case_file = !o.snapshot_case.empty() ? o.snapshot_case
                                  : run.empty()            ? std::string()
                                                           : shown(run / "case.toml");
    const std::string its_case = case_file.empty() ? "the case of its run" : case_file;
    if (!o.body.empty())
      throw CaseError(fmt::format("--body {}: {} is a snapshot, which is exported whole; --body picks one body "
                                  "of the particles a case builds at t = 0 (pfsph export CASE.toml --body NAME)",
                                  o.body, snap));
    if (!o.overrides.empty())
      throw CaseError(fmt::format("--set {}: {} is a snapshot, whose case is {}{}; --set changes a case before "
                                  "its bodies are built and does not apply to a snapshot (give --case FILE to "
                                  "take the box, materials, rho0 and dx from another case file)",
                                  o.overrides.front(), snap, its_case,
                                  o.snapshot_case.empty() && !run.empty() ? " with its overrides.txt" : ""));
    const std::string format = export_format(o);
    const auto t0 = std::chrono::steady_clock::now();
    Snapshot s = read_snapshot(snap);
    RunCases cases(snap, o.snapshot_case);  // (no case.toml and no --case: an error saying to pass --case)
    const CaseConfig& cfg = cases.at(s.time);
    std::string first = first_snapshot_of(snap);
    if (!first.empty()) first = shown(first);
    std::vector<std::pair<std::string, std::string>> inputs = {{"snapshot", snap}, {"case file", case_file}};
    if (o.snapshot_case.empty()) inputs.emplace_back("run's overrides file", shown(run / "overrides.txt"));
    if (!first.empty()) inputs.emplace_back("run's first snapshot", first);
    check_export_out(o, cfg, inputs);

    // The solids a snapshot of a run with output.solids_every_snapshot = false lacks: from the
    // run's first snapshot; refused when the case has such solids, the snapshot none, and no
    // first snapshot can be found.
    auto solids = [&] {
      std::size_t n = 0;
      for (std::uint8_t t : s.type) n += t != 0;
      return n;
    };
    std::FILE* notes = export_summary_stream(o);
    const std::size_t own_solids = solids();
    FirstSnapshotCache cache;
    cache.said = true;  // (the note below, on the summary's stream: not into an --out /dev/stdout)
    add_first_snapshot_solids(s, snap, cfg, &cache);
    const bool merged = solids() > own_solids;
    if (merged)
      std::fprintf(notes, "solids: %zu from the run's first snapshot %s (output.solids_every_snapshot = false)\n",
                   solids(), first.c_str());
    bool has_impermeable = false;
    for (std::size_t i = 0; i < s.type.size() && !has_impermeable; ++i)
      has_impermeable = s.type[i] != 0 && impermeable(cfg, s.material.empty() ? 0 : s.material[i]);
    // (whatever the case's output.solids_every_snapshot says: --case need not be the run's
    // own, and a snapshot of a run that wrote them holds them)
    if (!merged && first.empty() && !has_impermeable && may_hold_impermeable(cfg))
      throw CaseError(fmt::format(
          "{}: holds no impermeable solid particles, but its case {} has solid bodies: with "
          "output.solids_every_snapshot = false a run writes them only in its first snapshot, and {}: the file "
          "would lack the walls; export the snapshot where its run holds it (RUN/snapshots/, with "
          "RUN/snapshots.pvd naming the run's first snapshot, which has them)",
          snap, its_case, run.empty() ? "no run directory holds the snapshot" : "no RUN/snapshots.pvd names one"));

    const std::size_t n = s.position.size();
    std::vector<std::size_t> all(n);
    std::iota(all.begin(), all.end(), std::size_t(0));
    if (!finite_field(s, snap, "velocity", 3, all))
      std::fprintf(export_warning_stream(o), "pfsph: warning: %s: no 'velocity' array (3 components): the particles are written at rest\n",
                   snap.c_str());
    if (!o.snapshot_case.empty()) check_against_case(s, snap, cfg, "--case " + o.snapshot_case);
    std::size_t porous = 0, fluid = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (s.type[i] == 0) {
        ++fluid;
        continue;
      }
      const std::uint16_t m = s.material.empty() ? 0 : s.material[i];
      if (m >= cfg.materials.size())
        throw CaseError(fmt::format("{}: particle {} is a solid of material index {}, but its case {} has {} "
                                    "[[material]]: expected the snapshot's own case{}",
                                    snap, i, m, o.snapshot_case.empty() ? its_case : "--case " + o.snapshot_case,
                                    cfg.materials.size(), o.snapshot_case.empty() ? " (give --case FILE)" : ""));
      porous += cfg.materials[m].porous;
    }
    // In the order of the ids (the build order of the run's bodies, then the particles added
    // later), whatever order the run's sorting and ranks left them in: a body importing the
    // file gives them the ids again (those of a run that added and removed none).
    Particles p = particles_of(s);
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    if (s.id.size() == n) std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return s.id[a] < s.id[b]; });
    p.permute(order);
    if (porous > 0)
      std::fprintf(export_warning_stream(o),
                   "pfsph: warning: --out %s: the water of the %zu porous particles (theta, psi) is in no particle "
                   "file format: a body importing the file gives them psi or theta\n",
                   o.out.c_str(), porous);
    warn_outside_domain(o, format, s, cfg);
    const std::string what = fmt::format("snapshot t = {:.6g} s, step {}: {} fluid, {} solid", s.time, s.step, fluid,
                                         n - fluid);
    write_export(o, format, p, 0, n, cfg, what,
                 fmt::format("pfsph export of snapshot {} (t = {:.9g} s, step {}) of case '{}' ({}), dx = {}", snap,
                             s.time, s.step, cfg.name, its_case, cfg.dx),
                 t0);
    return 0;
  } catch (const OutputWriteError& e) {  // (--out not written: exit 5, as analyze's and run's outputs)
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 5;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace pfsph::cli

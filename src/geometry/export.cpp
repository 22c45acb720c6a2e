#include "geometry/export.hpp"

#include <chrono>
#include <cstdio>

#include <fmt/format.h>

#include "geometry/bodies.hpp"
#include "io/case_file.hpp"
#include "io/particle_files.hpp"

namespace pfsph {

int export_case(const ExportOptions& o) {
  try {
    const CaseConfig cfg = load_case(o.case_path, o.overrides);
    const std::string format = o.format.empty() ? particle_format_of(o.out, "give --format lammps, csv or xyz") : o.format;
    std::size_t chosen = cfg.bodies.size();
    if (!o.body.empty()) {
      std::string names;
      for (std::size_t i = 0; i < cfg.bodies.size(); ++i) {
        if (cfg.bodies[i].name == o.body) chosen = i;
        names += (names.empty() ? "'" : ", '") + cfg.bodies[i].name + "'";
      }
      if (chosen == cfg.bodies.size())
        throw CaseError(fmt::format("{}: --body: there is no [[body]] named '{}' (bodies: {})",
                                    o.case_path, o.body, names));
    }
    const auto t0 = std::chrono::steady_clock::now();
    Particles p;
    std::vector<std::size_t> end;
    build_bodies(cfg, p, &end);
    const std::size_t first = chosen == cfg.bodies.size() || chosen == 0 ? 0 : end[chosen - 1];
    const std::size_t last = chosen == cfg.bodies.size() ? p.n_local : end[chosen];
    const std::string what = o.body.empty() ? "all bodies" : "body '" + o.body + "'";
    write_particle_file(o.out, format, p, first, last, cfg,
                        fmt::format("pfsph export of case '{}' ({}), {}, dx = {}", cfg.name,
                                    o.case_path, what, cfg.dx));
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("wrote %zu particles (%s) to %s as %s in %.2f s\n", last - first, what.c_str(),
                o.out.c_str(), format.c_str(), s);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace pfsph

#include "geometry/export.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "geometry/bodies.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/particle_files.hpp"
#include "io/run_files.hpp"

namespace pfsph {
namespace {

// Refuses an --out that would replace an input (the case file, a snapshot) or a particle file
// the case reads (with or without --force), or any other existing regular file without
// --force (as `run` refuses a directory holding an earlier run). A FIFO, device or stream
// (/dev/stdout) is written in place and needs no --force.
void check_out(const ExportOptions& o, const CaseConfig& cfg,
               const std::vector<std::pair<std::string, std::string>>& inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool exists = fs::exists(o.out, ec);
  auto same = [&](const std::string& in) {
    std::error_code e;
    return !in.empty() && fs::equivalent(o.out, in, e) && !e;
  };
  // (a stream is checked too: /dev/stdout redirected into the case file, `>> case.toml`, or
  // /dev/fd/3 opened on it, would write into it)
  for (const auto& [what, path] : inputs)
    if (exists && same(path))
      throw CaseError(fmt::format("--out {}: the same file as the {} {}: it would be overwritten", o.out, what, path));
  for (const BodySpec& b : cfg.bodies)
    if (exists && b.shape == "file" && same(b.file.resolved))
      throw CaseError(fmt::format("--out {}: the same file as the particle file {} that body '{}' "
                                  "reads ({}:{}): it would be overwritten",
                                  o.out, b.file.resolved, b.name, cfg.file, b.source_line));
  // A run's own files (beside its run.json, its snapshots and those set aside), whether there
  // yet or not: not even with --force, as the analyze commands refuse them; a restart would
  // fall back, stop or append on what export wrote.
  {
    // (through a symbolic link: the file it leads to, which the write would replace)
    const bool link = fs::is_symlink(o.out, ec);
    const fs::path file = link ? fs::weakly_canonical(o.out, ec) : fs::absolute(o.out, ec).lexically_normal();
    fs::path dir = file.parent_path(), shown = link ? dir : fs::path(o.out).parent_path();  // (as the user wrote it)
    bool run_file = is_run_directory_file(file.filename().string());
    int up = 0;  // (folders from the file's up to the run directory: snapshots/, snapshots/superseded/)
    if (!run_file && file.extension() == ".vtu") {
      if (dir.filename() == "snapshots") up = 1;
      else if (dir.filename() == "superseded" && dir.parent_path().filename() == "snapshots") up = 2;
      run_file = up > 0;
    }
    for (int k = 0; k < up; ++k) {
      dir = dir.parent_path();
      shown = shown.parent_path();
    }
    if (run_file && fs::exists(dir / "run.json", ec))
      throw CaseError(fmt::format("--out {}: {}a file of the run in {} (its run.json is there): export does not "
                                  "write over a run's own files, even with --force; choose another --out",
                                  o.out, link ? "a link to " + file.string() + ", " : std::string(),
                                  shown.empty() ? std::string(".") : shown.string()));
  }
  if (!exists || is_stream_path(o.out) || !fs::is_regular_file(o.out, ec)) return;  // (in place, no --force)
  if (!o.force)
    throw CaseError(fmt::format("--out {}: the file exists; choose another --out, or pass --force "
                                "to overwrite it",
                                o.out));
}

// Whether `path` is (or leads to) the file or pipe this process's descriptor `fd` (1: stdout,
// 2: stderr) writes to.
bool is_descriptor(const std::string& path, int fd) {
  struct stat a {}, b {};
  return ::stat(path.c_str(), &a) == 0 && ::fstat(fd, &b) == 0 && a.st_dev == b.st_dev &&
         a.st_ino == b.st_ino;
}

}  // namespace

std::string export_format(const ExportOptions& o) {
  const std::string format =
      o.format.empty() ? particle_format_of(o.out, "give --format lammps, csv or xyz") : o.format;
  if (!o.atom_style.empty() && format != "lammps")
    throw CaseError(fmt::format("--atom-style {}: only a LAMMPS data file has an atom style, but --out {} "
                                "is written as {} (give --format lammps, or an --out ending in .data)",
                                o.atom_style, o.out, format));
  return format;
}

void check_export_out(const ExportOptions& o, const CaseConfig& cfg,
                      const std::vector<std::pair<std::string, std::string>>& inputs) {
  check_out(o, cfg, inputs);
}

std::FILE* export_summary_stream(const ExportOptions& o) { return is_descriptor(o.out, 1) ? stderr : stdout; }
std::FILE* export_warning_stream(const ExportOptions& o) { return is_descriptor(o.out, 2) ? stdout : stderr; }

void write_export(const ExportOptions& o, const std::string& format, const Particles& p, std::size_t first,
                  std::size_t last, const CaseConfig& cfg, const std::string& what, const std::string& comment,
                  std::chrono::steady_clock::time_point t0) {
  if (format == "xyz") {
    std::size_t moving = 0;
    for (std::size_t i = first; i < last; ++i) moving += p.vx[i] != 0 || p.vy[i] != 0 || p.vz[i] != 0;
    if (moving > 0)
      std::fprintf(export_warning_stream(o),  // (not into the data on stderr)
                   "pfsph: warning: --out %s: %zu of %zu particles have a non-zero velocity, "
                   "which XYZ cannot hold: a file body reading it starts them at rest (give the "
                   "body a velocity, or export as csv or lammps, which keep velocities)\n",
                   o.out.c_str(), moving, last - first);
  }
  // (the summary goes to stderr when stdout is the output, e.g. --out /dev/stdout)
  std::FILE* summary = export_summary_stream(o);
  // (a file that cannot be written is exit 5, as analyze's and run's outputs; the format and
  // atom style, bad input, were checked before)
  try {
    write_particle_file(o.out, format, p, first, last, cfg, comment, o.atom_style.empty() ? "atomic" : o.atom_style);
  } catch (const CaseError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw OutputWriteError(e.what());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(summary, "wrote %zu particles (%s) to %s as %s%s in %.2f s\n", last - first, what.c_str(),
               o.out.c_str(), format.c_str(),
               o.atom_style.empty() ? "" : (" (atom style " + o.atom_style + ")").c_str(), s);
  // (export numbers the types its own way, whatever an imported file's were: a LAMMPS input's
  // `group ... type N` lines have to follow these)
  if (format == "lammps") {
    std::vector<std::size_t> count(1 + cfg.materials.size(), 0);
    for (std::size_t i = first; i < last; ++i) ++count[p.kind[i] == Kind::fluid ? 0 : 1 + std::size_t(p.material[i])];
    std::string types;
    for (std::size_t t = 0; t < count.size(); ++t)
      types += fmt::format("{}{} {} ({})", t == 0 ? "" : ", ", t + 1, t == 0 ? "fluid" : cfg.materials[t - 1].name,
                           count[t]);
    std::fprintf(summary, "LAMMPS types: %s; a LAMMPS input groups the atoms by these numbers\n", types.c_str());
  }
}

int export_case(const ExportOptions& o) {
  try {
    if (!o.snapshot_case.empty())
      throw CaseError(fmt::format("--case {}: only for a snapshot (.vtu), whose case it names; {} is a case file "
                                  "(export builds its bodies)",
                                  o.snapshot_case, o.case_path));
    const CaseConfig cfg = load_case(o.case_path, o.overrides);
    throw_initial_state_error(cfg);  // (the velocities it writes start a run as they are)
    const std::string format = export_format(o);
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
    check_out(o, cfg, {{"case file", o.case_path}});
    const auto t0 = std::chrono::steady_clock::now();
    Particles p;
    std::vector<std::size_t> end;
    build_bodies(cfg, p, &end);
    const std::size_t first = chosen == cfg.bodies.size() || chosen == 0 ? 0 : end[chosen - 1];
    const std::size_t last = chosen == cfg.bodies.size() ? p.n_local : end[chosen];
    const std::string what = o.body.empty() ? "all bodies" : "body '" + o.body + "'";
    write_export(o, format, p, first, last, cfg, what,
                 fmt::format("pfsph export of case '{}' ({}), {}, dx = {}", cfg.name, o.case_path, what, cfg.dx), t0);
    return 0;
  } catch (const OutputWriteError& e) {  // (--out not written: exit 5, as analyze's and run's outputs)
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 5;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pfsph: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace pfsph

#pragma once
// `pfsph export`: the particles a case's bodies generate, written to a particle file
// (io/particle_files.hpp) without running anything; and the parts a snapshot's export
// (apps/export_snapshot.hpp) shares: the --format and --out checks and the writing.
#include <chrono>
#include <cstdio>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "core/particles.hpp"
#include "io/case_config.hpp"

namespace pfsph {

struct ExportOptions {
  std::string case_path;               // the case file, or a snapshot (.vtu: apps/export_snapshot.hpp)
  std::string snapshot_case;           // --case: a snapshot's case (default: its run's case.toml)
  std::vector<std::string> overrides;  // --set key=value
  std::string format;                  // lammps | csv | xyz; empty: from the --out extension
  std::string out;                     // output file
  std::string body;                    // one body by name; empty: all
  std::string atom_style;              // --atom-style atomic | sph (LAMMPS only); empty: atomic
  bool force = false;                  // --force: replace an existing file (not the case's own)
};

// Loads the case, builds its bodies, writes the selected particles and prints a one-line
// summary (on stdout, or on stderr when stdout is the output). An existing regular file is
// replaced only with force, and never the case file or a particle file the case reads. Returns the exit code (0, 2 on bad input, 5 for an --out
// that could not be written; the message on stderr).
int export_case(const ExportOptions& o);

// The format o.out is written in (--format, else by the --out extension), checked against
// --atom-style (LAMMPS only). Throws CaseError.
std::string export_format(const ExportOptions& o);

// Refuses an --out that would replace one of `inputs` ((what, path): {"case file", path} gives
// "the same file as the case file PATH"), a particle file a body of cfg reads, or a run's own
// files, even with --force; any other existing regular file without --force. Throws CaseError.
void check_export_out(const ExportOptions& o, const CaseConfig& cfg,
                      const std::vector<std::pair<std::string, std::string>>& inputs);

// Writes particles [first, last) of p to o.out (write_particle_file: crash-safe) as `format`,
// warns when XYZ drops non-zero velocities, and prints the summary "wrote N particles (what)
// to OUT as FORMAT in S s" (timed from t0) on stdout, or stderr when stdout is the output.
void write_export(const ExportOptions& o, const std::string& format, const Particles& p, std::size_t first,
                  std::size_t last, const CaseConfig& cfg, const std::string& what, const std::string& comment,
                  std::chrono::steady_clock::time_point t0);

// The stream for export's notes and summary: stderr when stdout is the output, else stdout.
std::FILE* export_summary_stream(const ExportOptions& o);
// The stream for its warnings: stdout when stderr is the output, else stderr.
std::FILE* export_warning_stream(const ExportOptions& o);

}  // namespace pfsph

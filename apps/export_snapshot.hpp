#pragma once
// `pfsph export RUN/snapshots/snap_N.vtu --out FILE`: a run's state (a settled droplet, a
// wetted fracture) written to a particle file, for a new case's `shape = "file"` body or for
// LAMMPS `read_data`. The case's part of the file (box, material names and types, rho0, dx)
// is the run's case at the snapshot's time (RUN/case.toml with overrides.txt's --set values),
// or --case.
#include "geometry/export.hpp"

namespace pfsph::cli {

// Whether an export's positional argument is a snapshot (it ends in .vtu) rather than a case.
bool is_snapshot_path(const std::string& path);

// Writes every particle of the snapshot o.case_path (fluid and solids; with
// output.solids_every_snapshot = false the solids of the run's first snapshot), in the order
// of their ids, with their positions, velocities, kinds and materials; refuses --body and
// --set, and a snapshot whose solids are missing and cannot be found. Returns the exit code
// (0, 2 on bad input, 5 for an --out that could not be written; the message on stderr).
int export_snapshot(const ExportOptions& o);

}  // namespace pfsph::cli

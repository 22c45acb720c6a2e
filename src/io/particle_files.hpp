#pragma once
// Particle files: import of particles into a case (`[[body]] shape = "file"`) and export of a
// case's generated particles (`pfsph export`). Three formats (docs/case-format.md, "Particle
// files"):
//   lammps  a LAMMPS data file (`read_data`): header counts and box, Masses, Atoms (styles
//           atomic, charge, bond, angle, molecular, full, sph, and meso, sph's former name;
//           optional image flags), Velocities, Atom Type Labels; other sections are skipped
//   csv     a header naming the columns x, y, z and optionally type, vx, vy, vz (any order,
//           others ignored), then one particle per line
//   xyz     the particle count, a comment line, then one "label x y z" line per particle
// Every problem is a CaseError "<file>:<line>: <what was expected, what was found>".
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/vec3.hpp"
#include "io/case_config.hpp"

namespace pfsph {

struct ParticleFileData {
  std::string path;
  std::string format;                 // lammps | csv | xyz
  std::vector<double> x, y, z;        // positions as in the file (LAMMPS: unwrapped by the image
                                      // flags along the periodic axes)
  std::vector<std::uint32_t> line;    // 1-based line of each particle
  // Type of each particle: an index into `labels` (empty when the file has no types).
  std::vector<std::uint32_t> type;
  std::vector<std::string> labels;    // as written: LAMMPS type numbers "1", "2"; CSV/XYZ words
  // A name per label: LAMMPS Atom Type Labels, or the first word of a Masses line's comment
  // (`pfsph export` writes "2 8e-09 # rock"); "" when there is none. CSV/XYZ: the label.
  std::vector<std::string> names;
  // LAMMPS: the first word of each type's Masses comment ("" when none), kept apart from
  // `names` since an Atom Type Label takes that place: a case's types table may use either.
  std::vector<std::string> mass_names;
  std::vector<double> vx, vy, vz;     // empty unless the file has velocities
  // The file's own description: LAMMPS its title line, CSV its first '#' line before the
  // header (without the '#'), XYZ its comment line; "" when there is none. `pfsph export`
  // writes "pfsph export of ..., dx = D" there (export_header_dx).
  std::string comment;
  // LAMMPS only
  bool has_box = false;
  Vec3 box_lo, box_hi;
  std::vector<double> masses;         // per type (NaN when the Masses section lacks it)
  std::vector<std::uint32_t> mass_line;
  // The particles an image flag moved (ascending indices) and their flags: an error about
  // such a position names the flags, which put it there.
  // (flags along an axis the reader was told is not periodic are not applied: see
  // `ignored_images`; these are the flags that were)
  std::vector<std::uint32_t> imaged;
  std::vector<std::array<std::int64_t, 3>> image_flags;
  // Atoms whose non-zero image flags along a non-periodic axis were ignored (LAMMPS read_data
  // resets those to 0 and keeps the atom where its line puts it): how many, the line of the
  // first, and along which axes.
  std::size_t ignored_images = 0;
  std::uint32_t ignored_image_line = 0;
  std::array<bool, 3> ignored_image_axes{false, false, false};
  // The flags particle n was unwrapped by; none when the file gave it none or all 0.
  std::optional<std::array<std::int64_t, 3>> image_of(std::size_t n) const {
    const auto it = std::lower_bound(imaged.begin(), imaged.end(), std::uint32_t(n));
    if (it == imaged.end() || *it != n) return std::nullopt;
    return image_flags[std::size_t(it - imaged.begin())];
  }

  std::size_t size() const { return x.size(); }
  bool has_types() const { return !type.empty(); }
  bool has_velocities() const { return !vx.empty(); }
};

// How a case's file body takes the format (the end of a message on an unknown extension).
inline const std::string kFormatKeyHint = "give format = \"lammps\", \"csv\" or \"xyz\"";

// The format by file name: .data, .lmp, .lammps, .dat -> lammps; .csv; .xyz. Throws CaseError
// naming the path when the extension says nothing, ending with `how_to_give` (how the caller
// takes the format: a case key or a command-line option).
std::string particle_format_of(const std::string& path, const std::string& how_to_give = kFormatKeyHint);

// Reads a particle file. format: "auto" (by extension) or one of the three. periodic: the
// axes along which LAMMPS image flags unwrap a position by the header's box length; flags
// along the others are ignored and counted (ParticleFileData::ignored_images). Throws
// CaseError.
ParticleFileData read_particle_file(const std::string& path, const std::string& format = "auto",
                                    const std::string& how_to_give = kFormatKeyHint,
                                    std::array<bool, 3> periodic = {true, true, true});

// Writes local particles [first, last) of p. Types: LAMMPS type 1 is fluid and type 2 + m is
// material m (all of them declared, named in the Masses comments); CSV and XYZ write the
// name ("fluid" or the material's). Positions are written exactly (shortest round-trip
// decimal), so reading the file back gives the same doubles. Atomic (crash-safe) write.
// atom_style (LAMMPS only): "atomic" (`id type x y z`) or "sph" (`id type rho esph cv x y z`
// with rho = rho0, esph = 0, cv = 1: pfsph has no energy equation, and 1 is the cv LAMMPS's
// create_atoms gives an SPH atom).
void write_particle_file(const std::string& path, const std::string& format, const Particles& p,
                         std::size_t first, std::size_t last, const CaseConfig& cfg,
                         const std::string& comment, const std::string& atom_style = "atomic");

}  // namespace pfsph

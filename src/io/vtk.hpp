#pragma once
// Snapshot output for ParaView: one VTK XML UnstructuredGrid (.vtu) per snapshot, indexed by a
// ParaView collection (.pvd). Binary data is "appended raw" with UInt64 block headers,
// little-endian; read_vtu reads back exactly this layout (analysis tools, tests).
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/communicator.hpp"
#include "core/particles.hpp"
#include "core/vec3.hpp"

namespace pfsph {

// A per-particle Float32 point array; values.size() == particles written * components.
struct SnapshotField {
  std::string name;
  int components = 1;
  std::vector<float> values;
};

// Which solids a snapshot carries: all of them, or (all = false) those whose material index
// is flagged in `materials` (e.g. the porous ones, whose water content changes), none when
// it is empty. Fluid particles are always written.
struct SolidSelection {
  bool all = true;
  std::vector<std::uint8_t> materials;  // by material index: 1 = write
  bool keeps(std::uint16_t material) const {
    return all || (material < materials.size() && materials[material]);
  }
};

// A text a snapshot carries in its FieldData, where it came from (the run writes
// PFSPH_VERSION, CASE_NAME, CASE_FINGERPRINT): a VTK String array of one value, which ParaView
// lists with the file's field data and draws nothing of. `name`: letters, digits and '_';
// `text`: no NUL byte.
struct SnapshotLabel {
  std::string name, text;
};

// Writes the local particles [0, n_local) of `p`: the fluid and the solids `solids` selects.
// Point arrays: type (UInt8, 0 fluid / 1 solid), id (UInt64), material (UInt16), velocity
// (Float32 x3), density, pressure, proximity_ratio (Float32) and each `extra` field, whose
// values are indexed by local particle (size n_local * components) and filtered like the
// particles. FieldData: TIME (Float64), STEP (UInt64), then each of `labels` (String).
// Written atomically.
// With a parallel `comm` (collective): one file of every rank's particles in rank order,
// the same as the gathered set would give; the root writes it as each rank's part of each
// array arrives, so no rank holds the whole set.
void write_vtu(const std::string& path, const Particles& p, double time, std::uint64_t step,
               const std::vector<SnapshotField>& extra = {}, const SolidSelection& solids = {},
               const Communicator& comm = Communicator::serial(), const std::vector<SnapshotLabel>& labels = {});

// The size of a snapshot file write_vtu writes with `points` points and these extra fields
// (their values unused): the arrays' bytes exactly, the XML header and the labels as an
// allowance of 4 KB.
std::uint64_t snapshot_file_bytes(std::uint64_t points, const std::vector<SnapshotField>& extra);

// A .pvd listing (timestep, file) pairs; `file` is relative to the .pvd's directory.
class PvdCollection {
 public:
  explicit PvdCollection(std::string pvd_path);
  // Appends (replacing an entry with the same file name) and rewrites the .pvd atomically.
  void add(double time, const std::string& relative_vtu_file);
  // Drops entries with timestep > time (restarts). In memory only: call write() to persist.
  void truncate_after(double time);
  void write() const;
  // Parses an existing .pvd written by write(); throws naming the file if missing/invalid.
  static PvdCollection load(const std::string& pvd_path);

  const std::vector<std::pair<double, std::string>>& entries() const { return entries_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::pair<double, std::string>> entries_;
};

struct Snapshot {
  double time = 0;    // TIME field data (0 without it: has_time says which)
  std::uint64_t step = 0;
  bool has_time = false;  // whether the file holds a TIME field
  std::vector<Vec3> position;
  std::vector<std::uint8_t> type;
  std::map<std::string, SnapshotField> fields;  // every Float32 point array, by name
  // Integer arrays kept exact (a float field would round ids above 2^24).
  std::vector<std::uint64_t> id;
  std::vector<std::uint16_t> material;
  // FieldData String arrays (write_vtu's labels), by name: each one's first value.
  std::map<std::string, std::string> labels;
};

// Reads a file written by write_vtu; throws std::runtime_error naming the file otherwise.
Snapshot read_vtu(const std::string& path);

// The particles of a snapshot, in its order: kind from `type` (0 fluid, 1 solid: read_vtu
// refuses any other value), position,
// material (0 without the array), velocity from the 'velocity' array when it has one (the
// Float32 values as doubles; else at rest) and id from the `id` array when it has one (else
// the index). Density, pressure and the rest are left as Particles::add makes them. Needs a
// type per particle (read_snapshot's check).
Particles particles_of(const Snapshot& s);

}  // namespace pfsph

#pragma once
// Restart files: the exact bytes of the particle state plus run metadata, so that a restarted
// run is bit-identical to an uninterrupted one.
//
// dir/checkpoint.bin (little-endian):
//   header  : magic "PFSPHCKP" (8 bytes), u32 version (4), u32 0, u64 payload bytes,
//             u64 FNV-1a 64 of the payload
//   payload : u64 n (local particles); f64[n] x y z vx vy vz ax ay az rho; u8[n] kind;
//             u16[n] material; u64[n] id; f64 time, f64 dt, u64 step, u64 next_id,
//             u64 k, u64[k] rng_state, u64 len, char[len] extra_json,
//             u64 len, char[len] engine_state (version 2)
//   version 3 adds f64[n] theta, f64[n] psi, u8[n] head_fixed after id, and
//             u64 len, char[len] richards_state at the end. Version 2 files still load
//             (fluid theta = 1, everything else 0).
//   version 4 adds f32[n] proximity_ratio after head_fixed (the step's, for a snapshot the
//             restart writes at its step). Version 3 files load with it 0.
// The previous checkpoint is kept as dir/checkpoint.prev.bin.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/communicator.hpp"
#include "core/particles.hpp"

namespace pfsph {

struct CheckpointMeta {
  double time = 0;
  double dt = 0;
  std::uint64_t step = 0;
  std::uint64_t next_id = 0;
  std::vector<std::uint64_t> rng_state;
  std::string extra_json;  // e.g. the resolved case, for checks on restart
  // Opaque bytes of the engine's derived state that a bit-identical continuation needs
  // (the neighbour structure as built, see Simulation::engine_state()).
  std::string engine_state;
  // Opaque bytes of the Richards stage's accumulators (water-balance reference, boundary
  // and removal counters, pooled remainder; Simulation::richards_state()). Version 3.
  std::string richards_state;
};

// Writes the local particles [0, n_local) and `m`. Creates `dir` if needed. A kill at any
// point leaves a loadable checkpoint.bin or checkpoint.prev.bin. With a parallel `comm`
// (collective): one file of every rank's particles in rank order, and the root's `m`; the
// root writes each rank's part of each array as it arrives (no rank holds the whole set).
void save_checkpoint(const std::string& dir, const Particles& p, const CheckpointMeta& m,
                     const Communicator& comm = Communicator::serial());

// The size of a checkpoint of `particles` particles (every rank's) whose metadata (time,
// random-number state, the case record, the engine and Richards state) take metadata_bytes.
std::uint64_t checkpoint_file_bytes(std::uint64_t particles, std::uint64_t metadata_bytes);

// A checkpoint file opened for reading: its header checked, the payload's checksum verified
// (streamed, the file is never held whole) and its metadata read. The particles are read on
// demand, all of them or some: a rank of several reads only its own share.
class CheckpointFile {
 public:
  // dir/checkpoint.bin, or checkpoint.prev.bin (a warning on stderr when `warn`) when the
  // main file is missing or damaged. Throws naming the file(s) when neither loads.
  static CheckpointFile open(const std::string& dir, bool warn = true);
  // One file; verify = false skips the checksum (another rank has just verified this file).
  explicit CheckpointFile(const std::string& path, bool verify = true);

  const std::string& path() const { return path_; }
  std::uint64_t size() const { return n_; }  // particles in the file
  const CheckpointMeta& meta() const { return meta_; }
  // Of every particle in the file, in its order (to place the slabs of several ranks).
  std::vector<Kind> kinds() const;
  std::vector<std::uint16_t> materials() const;
  std::vector<double> coordinate(int axis) const;
  // Replaces `p` by the file's particles at `which` (increasing file indices; all when
  // null) as locals, no ghosts; derived arrays (p, vb*, proximity_ratio) are zeroed. Reads
  // only the parts of the file that hold them.
  void read(Particles& p, const std::vector<std::uint64_t>* which = nullptr) const;

 private:
  std::pair<std::uint64_t, std::size_t> array_at(int a) const;
  void read_array(int a, void* dst, const std::vector<std::uint64_t>* which) const;
  void check_kinds(const std::vector<Kind>& k) const;  // throws naming the file on a bad kind
  std::string path_;
  std::uint32_t version_ = 0;
  std::uint64_t n_ = 0;
  CheckpointMeta meta_;
};

// Loads dir/checkpoint.bin, falling back to checkpoint.prev.bin (with a warning on stderr)
// when the main file is missing or damaged: CheckpointFile::open(dir) and read(p) of all.
CheckpointMeta load_checkpoint(const std::string& dir, Particles& p);

}  // namespace pfsph

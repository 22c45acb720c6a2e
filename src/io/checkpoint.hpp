#pragma once
// Restart files: the exact bytes of the particle state plus run metadata, so that a restarted
// run is bit-identical to an uninterrupted one.
//
// dir/checkpoint.bin (little-endian):
//   header  : magic "PFSPHCKP" (8 bytes), u32 version (3), u32 0, u64 payload bytes,
//             u64 FNV-1a 64 of the payload
//   payload : u64 n (local particles); f64[n] x y z vx vy vz ax ay az rho; u8[n] kind;
//             u16[n] material; u64[n] id; f64 time, f64 dt, u64 step, u64 next_id,
//             u64 k, u64[k] rng_state, u64 len, char[len] extra_json,
//             u64 len, char[len] engine_state (version 2)
//   version 3 adds f64[n] theta, f64[n] psi, u8[n] head_fixed after id, and
//             u64 len, char[len] richards_state at the end. Version 2 files still load
//             (fluid theta = 1, everything else 0).
// The previous checkpoint is kept as dir/checkpoint.prev.bin.
#include <cstdint>
#include <string>
#include <vector>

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
// point leaves a loadable checkpoint.bin or checkpoint.prev.bin.
void save_checkpoint(const std::string& dir, const Particles& p, const CheckpointMeta& m);

// Loads dir/checkpoint.bin, falling back to checkpoint.prev.bin (with a warning on stderr)
// when the main file is missing or damaged. Resizes `p` to n local particles, no ghosts;
// derived arrays (p, vb*, proximity_ratio) are zeroed. Throws naming the file(s) on failure.
CheckpointMeta load_checkpoint(const std::string& dir, Particles& p);

}  // namespace pfsph

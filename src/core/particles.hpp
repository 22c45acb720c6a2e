#pragma once
// Structure-of-arrays particle storage (spec §1).
//
// Layout: indices [0, n_local) are the particles this process owns; [n_local, size()) are
// ghost copies (periodic images now, MPI halo particles later) rebuilt by the Halo. Ghosts
// carry `ghost_source`, the local index they copy, so per-step fields are refreshed by a copy.
// Positions and velocities are double: accumulations stay exact over long runs; pair
// arithmetic works on relative positions (small numbers) in float.
#include <cstdint>
#include <string>
#include <vector>

namespace pfsph {

enum class Kind : std::uint8_t { fluid = 0, solid = 1 };

struct Particles {
  // --- state (checkpointed) ---
  std::vector<double> x, y, z;      // position, m
  std::vector<double> vx, vy, vz;   // velocity v(t), m/s
  std::vector<double> ax, ay, az;   // acceleration a(t), m/s^2
  std::vector<double> rho;          // density, kg/m^3
  std::vector<Kind> kind;           // fluid or solid
  std::vector<std::uint16_t> material;  // solid material index (0 for fluid)
  std::vector<std::uint64_t> id;    // stable particle id (survives sorting, restarts)
  // Richards part (spec §4, physics/richards.hpp): fluid: Theta_f (fraction of the initial
  // volume, starts 1) and psi_f = 0; porous solid: the storage W (the conserved water per
  // unit volume) and the head psi derived from it; impermeable solid: 0, 0.
  std::vector<double> theta;        // water content / storage, m^3/m^3
  std::vector<double> psi;          // pressure head, m
  std::vector<std::uint8_t> head_fixed;  // 0 free; 1 psi held; 2 + g: psi(t) of held group g (BodyWater)
  // --- derived each step (not checkpointed) ---
  std::vector<double> p;            // pressure (EOS), Pa
  std::vector<float> vbx, vby, vbz; // extrapolated velocity vbar used in viscosity, m/s
  std::vector<float> proximity_ratio;  // phi_i = n_i^s / n_i (fluid), 1 for solid
  // --- ghosts ---
  std::vector<std::uint32_t> ghost_source;  // for index n_local+k: local index copied
  std::size_t n_local = 0;

  std::size_t size() const { return x.size(); }
  // The positions along axis a (0 x, 1 y, 2 z).
  const double* coordinate(int a) const { return a == 0 ? x.data() : (a == 1 ? y.data() : z.data()); }
  std::size_t n_ghost() const { return x.size() - n_local; }

  void resize(std::size_t n);
  // Append one local particle (only valid while there are no ghosts).
  std::size_t add(Kind k, double px, double py, double pz, std::uint16_t mat = 0,
                  double v0x = 0, double v0y = 0, double v0z = 0);
  void drop_ghosts();
  // Delete the local particles at `sorted_indices` (strictly increasing, each < n_local).
  // Drops the ghosts first; the survivors keep their relative order (deterministic), so
  // particle i's new index is i minus the number of removed indices below it. Every
  // per-particle array shrinks; a neighbour structure built before is invalid afterwards
  // (Simulation rebuilds it). Used by outflow sinks, escape = "remove", and desaturated-particle
  // removal.
  void remove_locals(const std::vector<std::uint32_t>& sorted_indices);
  // Reorder local particles by `order` (order[new] = old). Ghosts must be dropped first.
  void permute(const std::vector<std::uint32_t>& order);
  // Every array of the local particles `which` as bytes (migration between ranks, gathering
  // for output), and the reverse: append the particles of such bytes as locals (no ghosts).
  std::string pack(const std::vector<std::uint32_t>& which) const;
  void append_packed(const std::string& bytes);
  std::size_t count(Kind k) const;
  // Bytes held per local particle by all arrays (capacity-based), for the memory report.
  std::size_t bytes_allocated() const;
};

}  // namespace pfsph

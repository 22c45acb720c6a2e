#pragma once
// Ghost particles: periodic images of local particles near a periodic face. The same
// mechanism will carry MPI halo particles (ghost_source then names a remote rank's
// particle). Ghosts live at indices [n_local, size()) and are sorted by cell.
#include <cstdint>
#include <vector>

#include "core/cell_grid.hpp"
#include "core/domain.hpp"
#include "core/particles.hpp"

namespace pfsph {

class PeriodicHalo {
 public:
  // Create ghosts for every local particle within grid.cut of a periodic face (corners and
  // edges give several images) and fill grid.ghost_start. Locals must already be sorted.
  void build(Particles& p, const Domain& d, CellGrid& grid);
  // Re-create ghosts exactly as an earlier build made them (restart from a checkpoint):
  // sources and image offsets as returned by sources()/shift().
  void restore(Particles& p, const std::vector<std::uint32_t>& sources,
               const std::vector<double> (&shifts)[3]);
  const std::vector<double>& shift(int axis) const {
    return axis == 0 ? shift_x_ : (axis == 1 ? shift_y_ : shift_z_);
  }
  // Refresh ghost positions from their sources (every step between rebuilds).
  void update_positions(Particles& p) const;
  // Copy one per-particle field from sources to ghosts.
  template <class T>
  static void update(const Particles& p, std::vector<T>& field) {
    const std::size_t n = p.n_local;
    for (std::size_t k = 0; k < p.ghost_source.size(); ++k) field[n + k] = field[p.ghost_source[k]];
  }

 private:
  std::vector<double> shift_x_, shift_y_, shift_z_;  // image offset of each ghost, m
};

}  // namespace pfsph

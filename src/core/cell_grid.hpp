#pragma once
// Cell list over local and ghost particles. Particles are kept sorted by kind, then by cell
// (x fastest): locals are [solid sorted by cell | fluid sorted by cell], ghosts [fluid |
// solid]. Solids first, because they never move and are never added or removed: a rebuild
// leaves the solid segment where it is (sorting and inserting or removing fluid touch only
// the fluid tail, which matters when millions of wall particles face a small stream). So
// the fluid (or solid) particles of a row of cells along x are contiguous in memory: a
// neighbour search reads a few contiguous ranges instead of chasing indices, and a pass
// that needs only fluid partners (a wall particle's density, the wall normals) never
// visits a solid. Solids never move, so the order of the solid segment never changes.
// Cells are `cut/reach[a]` wide on axis a; the search covers `reach[a]` cells each way.
// Cells are narrow along x (reach 8), because a row is clipped to the search sphere's chord
// in x cell by cell: narrow cells waste few candidates (8 rather than 4: -5 % instructions
// per step on the bench block, for 4 more bytes of cell starts per particle).
// The grid is rebuilt only when particles have moved more than half the skin (see
// NeighbourSearch), so `cut` = h (1 + skin).
#include <cstdint>
#include <vector>

#include "core/domain.hpp"
#include "core/particles.hpp"

namespace pfsph {

struct CellGrid {
  double origin[3] = {0, 0, 0};  // lower corner of cell (0,0,0)
  double cell_size[3] = {0, 0, 0};  // m, per axis
  double cut = 0;                   // search radius h (1 + skin), m
  int reach[3] = {8, 2, 2};         // cells searched each way, per axis
  int nc[3] = {0, 0, 0};
  // Particles of cell c, absolute indices, each segment of size n_cells() + 1:
  //   solid locals [solid_start[c], solid_start[c+1])  (solid_start[0] = 0)
  //   fluid locals [fluid_start[c], fluid_start[c+1])  (fluid_start[0] = number of local solids)
  //   ghosts       [ghost_fluid_start[c], ...) and [ghost_solid_start[c], ...) (>= n_local),
  //                empty vectors when there are no periodic axes.
  std::vector<std::uint32_t> fluid_start, solid_start, ghost_fluid_start, ghost_solid_start;
  // The counting sort's bins (2 per cell), kept between rebuilds: allocated afresh, a grid of
  // tens of millions of cells got a new mapping from the allocator at every rebuild and
  // faulted its pages in again (5-7x the cost per cell).
  std::vector<std::uint32_t> sort_bins;
  // Set by sort_locals_by_cell, cleared by define(): the locals [0, solid_end()) are the
  // solids sorted into these cells. Solids never move, so while the caller adds or removes
  // only fluid (the run between rebuilds, a migration of fluid between ranks), the next
  // sort keeps them and sorts the fluid alone.
  bool solids_sorted = false;
  // Counts the sorts that placed the solids anew (not the fluid-only ones): a structure built
  // from the solids (Halo's periodic images of them) stays valid while this is unchanged.
  std::uint64_t solid_generation = 0;
  // The kinds' index ranges among the locals: solids [0, solid_end()), fluid
  // [fluid_begin(), fluid_end()) with fluid_begin() == solid_end().
  std::size_t solid_end() const { return solid_start.empty() ? 0 : solid_start.back(); }
  std::size_t fluid_begin() const { return solid_end(); }
  std::size_t fluid_end() const { return fluid_start.empty() ? 0 : fluid_start.back(); }

  std::size_t n_cells() const { return std::size_t(nc[0]) * nc[1] * nc[2]; }
  int coord(int a, double v) const {
    // (clamped before the cast: a NaN or a coordinate beyond int's range, which a rebuild
    // reports as a lost particle, has no int value)
    const double c = std::floor((v - origin[a]) / cell_size[a]);
    return !(c >= 0) ? 0 : (c >= double(nc[a]) ? nc[a] - 1 : int(c));
  }
  std::uint32_t index(int cx, int cy, int cz) const {
    return std::uint32_t((std::size_t(cz) * nc[1] + cy) * nc[0] + cx);
  }
  std::uint32_t cell_of(double x, double y, double z) const {
    return index(coord(0, x), coord(1, y), coord(2, z));
  }
  // Set up the geometry covering the domain grown by `cut` on every side (room for ghosts
  // and for particles slightly outside a closed wall).
  void define(const Domain& d, double cut);
  // The cells define() makes for (d, cut), counted in double (a case's check before the
  // grid exists: a domain far larger than its bodies would need more cells than memory).
  static double cells_for(const Domain& d, double cut);
  // Bytes a grid takes per cell at a run's peak: the 4 start arrays of 4 bytes kept between
  // steps (the ghost ones keep their capacity without periodic images too), the counting
  // sorts' bins, kept between rebuilds (sort_bins, 2 x 4 bytes; Halo's starts and slots,
  // 2 x 2 x 4 bytes), and, when a
  // checkpoint is written, the engine state's copies of the starts (Simulation::engine_state,
  // then the checkpoint's buffer as it grows). Measured: peak RSS of a run of droplet-flat in
  // a 0.008^3 and a 0.012^3 m domain (4.6e6 and 1.3e7 cells), 64 bytes per added cell.
  static constexpr double kBytesPerCell = 64;
};

// Stable counting sort of local particles by (kind, cell); fills grid.fluid_start and
// grid.solid_start. With grid.solids_sorted (and the locals still [those solids | fluid])
// only the fluid is sorted, which gives the same order.
// Returns the permutation applied (order[new] = old).
std::vector<std::uint32_t> sort_locals_by_cell(Particles& p, CellGrid& grid);

}  // namespace pfsph

#pragma once
// Ghost particles at indices [n_local, size()), sorted by (kind, cell) like the locals:
//  - periodic images of local particles near a periodic face (corners and edges give
//    several images): ghost_source names the local copied, shift() the image offset;
//  - with a split decomposition (several ranks), copies of the neighbouring ranks'
//    particles within grid.cut of this rank's slab, and their periodic images on the other
//    axes. A remote ghost names itself as its source (a copy of itself is a no-op, so every
//    loop over ghost_source stays valid); its fields arrive by message.
// update() refreshes a field of every ghost: remote ones first (messages), then the images
// (whose source may be a remote ghost).
#include <cstdint>
#include <string>
#include <vector>

#include "core/cell_grid.hpp"
#include "core/communicator.hpp"
#include "core/decomposition.hpp"
#include "core/domain.hpp"
#include "core/particles.hpp"

namespace pfsph {

class Halo {
 public:
  // Create the ghosts and fill grid.ghost_*_start. Locals must already be sorted. `d` is
  // this rank's part of the domain (SlabDecomposition::local_domain); with `slabs` split,
  // `comm` carries the remote ghosts (a collective call: every rank builds together).
  void build(Particles& p, const Domain& d, CellGrid& grid, const SlabDecomposition* slabs = nullptr,
             const Communicator* comm = nullptr);
  // Re-create image ghosts exactly as an earlier build made them (restart from a checkpoint,
  // removal between rebuilds): sources and image offsets as returned by sources()/shift().
  // One rank only.
  void restore(Particles& p, const std::vector<std::uint32_t>& sources,
               const std::vector<double> (&shifts)[3]);
  // Several ranks: the links to the neighbour ranks as built (which locals go to each, where
  // its particles land here), for a checkpoint; restore_remote() takes them back.
  std::string links_state() const;
  // Re-create the ghosts of a build on several ranks exactly (restart on as many ranks from
  // a checkpoint that holds this rank's structure): sources, image offsets and links as
  // sources()/shift()/links_state() gave them. The remote ghosts' kind, material, id and
  // position come by message. Collective (every rank restores together).
  void restore_remote(Particles& p, const std::vector<std::uint32_t>& sources,
                      const std::vector<double> (&shifts)[3], const std::string& links,
                      const Communicator* comm);
  // Throws as restore_remote() would for `links` that do not fit n_local locals and these
  // ghost sources (no message: a rank checks its part before the collective restore).
  static void check_links(const std::string& links, std::size_t n_local, const std::vector<std::uint32_t>& sources);
  const std::vector<double>& shift(int axis) const {
    return axis == 0 ? shift_x_ : (axis == 1 ? shift_y_ : shift_z_);
  }
  // Forget the ghosts' links (the particles changed: a rebuild follows; every rank together).
  void clear() {
    remote_ = false;
    link_[0] = Link{};
    link_[1] = Link{};
  }
  // Refresh ghost positions from their sources (every step between rebuilds). Collective.
  void update_positions(Particles& p) const;
  // Copy one per-particle field from sources to ghosts. Collective.
  // Several fields at once go in one message per neighbour.
  template <class... T>
  void update(const Particles& p, std::vector<T>&... fields) const {
    if (remote_) {
      const Field f[] = {{reinterpret_cast<char*>(fields.data()), sizeof(T)}...};
      fill_remote(p, f, sizeof...(T));
    }
    (copy_images(p, fields), ...);
  }
  // The image part alone (one rank, or ghosts without remote ones).
  template <class T>
  static void copy_images(const Particles& p, std::vector<T>& field) {
    const std::size_t n = p.n_local;
    for (std::size_t k = 0; k < p.ghost_source.size(); ++k) field[n + k] = field[p.ghost_source[k]];
  }
  // Remote ghosts' flags ORed into the particles they copy, on their owning ranks (a solid
  // with fluid near one of its copies is active). Collective.
  void reverse_or(const Particles& p, std::vector<std::uint8_t>& flags) const;

 private:
  // A ghost to be: its source (a local, or a remote record), the image offset and its
  // (kind, cell) sort key.
  struct Entry { std::uint32_t src; std::uint8_t type; double sx, sy, sz; std::uint32_t key; };
  // The periodic images of the local solids, made at the last build whose solids had just
  // been sorted anew (grid.solid_generation): solids never move, so later builds reuse them.
  std::vector<Entry> solid_images_;
  std::uint64_t solid_images_generation_ = ~std::uint64_t(0);
  std::size_t solid_images_count_ = 0;  // (the local solids they were made for)
  double solid_images_cut_ = 0;         // (and the band's width)
  // The particles sent to one neighbour rank and where its particles land here.
  struct Link {
    int rank = -1;                     // neighbour rank, -1: none
    std::vector<std::uint32_t> send;   // local indices sent to it
    double send_shift = 0;             // added along the split axis (crossing a periodic face)
    std::vector<std::uint32_t> recv;   // ghost indices receiving its particles, in its order
  };
  // links_state()'s bytes into `out` and the axis, each index checked (throws naming the fault)
  static void read_links(const std::string& links, std::size_t n, const std::vector<std::uint32_t>& sources,
                         int& axis, Link (&out)[2]);
  struct Field { char* data; std::size_t bytes; };  // one per-particle array, its element size
  void fill_remote(const Particles& p, const Field* fields, std::size_t n_fields) const;
  // The ghost slots, sources and offsets of restore()/restore_remote(), without links.
  void restore_images_only(Particles& p, const std::vector<std::uint32_t>& sources,
                           const std::vector<double> (&shifts)[3]);

  std::vector<double> shift_x_, shift_y_, shift_z_;  // image offset of each ghost, m
  std::vector<std::uint32_t> bin_start_, bin_slot_;   // counting-sort bins of build(), kept
  Link link_[2];       // 0: the lower neighbour, 1: the upper
  int axis_ = 0;       // split axis
  bool remote_ = false;
  const Communicator* comm_ = nullptr;
};

}  // namespace pfsph

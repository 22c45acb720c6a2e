#include "core/halo.hpp"

#include <cstring>
#include <stdexcept>

namespace pfsph {

namespace {
// A remote particle as the build receives it: position (shifted across a periodic face
// already), kind, material, id, and whether a boundary holds its head (head_fixed: the
// free-drainage boundaries and the held-head check tell boundary from matrix by it).
struct RemoteRecord {
  double r[3];
  std::uint64_t id;
  std::uint16_t material;
  std::uint8_t kind;
  std::uint8_t head_fixed;
};
template <class T> void put(std::string& b, const T& v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); }
template <class T> T get(const char*& q) { T v; std::memcpy(&v, q, sizeof v); q += sizeof v; return v; }
constexpr std::size_t kRecordBytes = 3 * 8 + 8 + 2 + 1 + 1;
}  // namespace

void Halo::build(Particles& p, const Domain& d, CellGrid& grid, const SlabDecomposition* slabs,
                 const Communicator* comm) {
  p.drop_ghosts();
  const std::size_t n = p.n_local;
  const double cut = grid.cut;
  remote_ = slabs && slabs->split();
  comm_ = comm;
  link_[0] = Link{};
  link_[1] = Link{};
  // Remote particles: each rank sends its locals within cut of a face to the rank beyond it.
  std::vector<RemoteRecord> remote;
  std::vector<std::pair<int, std::uint32_t>> remote_from;  // (link, position in its message)
  if (remote_) {
    if (!comm) throw std::logic_error("Halo::build: a split decomposition needs a communicator");
    axis_ = slabs->axis;
    link_[0].rank = slabs->lower();
    link_[1].rank = slabs->upper();
    if (slabs->periodic) {
      if (slabs->rank == 0) link_[0].send_shift = slabs->length;
      if (slabs->rank == slabs->ranks - 1) link_[1].send_shift = -slabs->length;
    }
    const double* c = p.coordinate(axis_);
    for (std::size_t i = 0; i < n; ++i) {
      if (link_[0].rank >= 0 && c[i] < slabs->lo() + cut) link_[0].send.push_back(std::uint32_t(i));
      if (link_[1].rank >= 0 && c[i] >= slabs->hi() - cut) link_[1].send.push_back(std::uint32_t(i));
    }
    for (int dir = 0; dir < 2; ++dir) {
      const Link& out = link_[dir];
      std::string msg, in;
      msg.reserve(out.send.size() * kRecordBytes);
      for (const std::uint32_t i : out.send) {
        double r[3] = {p.x[i], p.y[i], p.z[i]};
        r[axis_] += out.send_shift;
        put(msg, r[0]); put(msg, r[1]); put(msg, r[2]);
        put(msg, p.id[i]); put(msg, p.material[i]); put(msg, std::uint8_t(p.kind[i]));
        put(msg, p.head_fixed[i]);
      }
      // Mine go along dir; the neighbour on the other side sends me its own along dir.
      comm->sendrecv(out.rank, msg, link_[1 - dir].rank, in, 10 + dir);
      if (in.size() % kRecordBytes) throw std::runtime_error("halo: malformed message");
      const char* q = in.data();
      for (std::uint32_t m = 0; m < in.size() / kRecordBytes; ++m) {
        RemoteRecord rec;
        for (double& v : rec.r) v = get<double>(q);
        rec.id = get<std::uint64_t>(q);
        rec.material = get<std::uint16_t>(q);
        rec.kind = get<std::uint8_t>(q);
        rec.head_fixed = get<std::uint8_t>(q);
        remote.push_back(rec);
        remote_from.push_back({1 - dir, m});
      }
    }
  }
  // Ghost entries: periodic images of locals (as on one rank), then each remote particle
  // and its periodic images on the other axes.
  enum : std::uint8_t { kLocalImage = 0, kRemote = 1, kRemoteImage = 2 };
  std::vector<Entry> entries;
  const std::uint32_t ncells = std::uint32_t(grid.n_cells());
  auto add_images = [&](std::uint32_t src, std::uint8_t type, const double (&r)[3], Kind kind) {
    // Candidate shifts per axis: 0 plus +L near lo, -L near hi.
    double s[3][2];
    int ns[3];
    for (int a = 0; a < 3; ++a) {
      ns[a] = 0;
      if (!d.periodic[a]) continue;
      const double L = d.length(a);
      if (r[a] < d.lo[a] + cut) s[a][ns[a]++] = L;
      if (r[a] >= d.hi[a] - cut) s[a][ns[a]++] = -L;
    }
    if (ns[0] + ns[1] + ns[2] == 0) return;
    for (int ix = -1; ix < ns[0]; ++ix)
      for (int iy = -1; iy < ns[1]; ++iy)
        for (int iz = -1; iz < ns[2]; ++iz) {
          if (ix < 0 && iy < 0 && iz < 0) continue;  // the particle itself
          const double sx = ix < 0 ? 0 : s[0][ix], sy = iy < 0 ? 0 : s[1][iy],
                       sz = iz < 0 ? 0 : s[2][iz];
          entries.push_back({src, type, sx, sy, sz,
                             std::uint32_t(kind) * ncells + grid.cell_of(r[0] + sx, r[1] + sy, r[2] + sz)});
        }
  };
  // The locals' images in index order: the solids [0, solid_end) first (those of the last
  // build while the solids have not been sorted anew: they are the same entries), then the
  // fluid.
  const std::size_t n_solid = grid.solids_sorted ? grid.solid_end() : 0;
  if (n_solid > 0 && solid_images_generation_ == grid.solid_generation && solid_images_count_ == n_solid &&
      solid_images_cut_ == cut) {
    entries = solid_images_;
  } else {
    for (std::size_t i = 0; i < n_solid; ++i) add_images(std::uint32_t(i), kLocalImage, {p.x[i], p.y[i], p.z[i]}, p.kind[i]);
    solid_images_ = entries;
    solid_images_generation_ = grid.solid_generation;
    solid_images_count_ = n_solid;
    solid_images_cut_ = cut;
  }
  for (std::size_t i = n_solid; i < n; ++i) add_images(std::uint32_t(i), kLocalImage, {p.x[i], p.y[i], p.z[i]}, p.kind[i]);
  for (std::size_t k = 0; k < remote.size(); ++k) {
    const RemoteRecord& rec = remote[k];
    const Kind kind = Kind(rec.kind);
    entries.push_back({std::uint32_t(k), kRemote, 0, 0, 0,
                       std::uint32_t(kind) * ncells + grid.cell_of(rec.r[0], rec.r[1], rec.r[2])});
    add_images(std::uint32_t(k), kRemoteImage, rec.r, kind);
  }
  // Counting sort of the entries by (kind, cell) (stable: deterministic order).
  const std::size_t nc = grid.n_cells();
  // (the bins kept between rebuilds, as the cell grid's: see CellGrid::sort_bins)
  std::vector<std::uint32_t>& start = bin_start_;
  start.assign(2 * nc + 1, 0);
  for (const auto& e : entries) ++start[e.key + 1];
  for (std::size_t c = 0; c < 2 * nc; ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t>& slot = bin_slot_;
  slot.assign(start.begin(), start.end() - 1);
  std::vector<std::uint32_t> sorted(entries.size());
  for (std::size_t k = 0; k < entries.size(); ++k) sorted[slot[entries[k].key]++] = std::uint32_t(k);

  const std::size_t ng = entries.size();
  {
    const std::size_t keep = p.n_local;
    p.resize(n + ng);
    p.n_local = keep;
  }
  p.ghost_source.resize(ng);
  shift_x_.resize(ng); shift_y_.resize(ng); shift_z_.resize(ng);
  std::vector<std::uint32_t> remote_slot(remote.size());
  for (std::size_t k = 0; k < ng; ++k)
    if (entries[sorted[k]].type == kRemote) remote_slot[entries[sorted[k]].src] = std::uint32_t(n + k);
  for (std::size_t k = 0; k < ng; ++k) {
    const Entry& e = entries[sorted[k]];
    const std::size_t g = n + k;
    shift_x_[k] = e.sx; shift_y_[k] = e.sy; shift_z_[k] = e.sz;
    if (e.type == kLocalImage) {
      p.ghost_source[k] = e.src;
      p.kind[g] = p.kind[e.src];
      p.material[g] = p.material[e.src];
      p.id[g] = p.id[e.src];
      p.head_fixed[g] = p.head_fixed[e.src];
      continue;
    }
    const RemoteRecord& rec = remote[e.src];
    p.ghost_source[k] = e.type == kRemote ? std::uint32_t(g) : remote_slot[e.src];
    p.kind[g] = Kind(rec.kind);
    p.material[g] = rec.material;
    p.id[g] = rec.id;
    p.head_fixed[g] = rec.head_fixed;
    if (e.type == kRemote) { p.x[g] = rec.r[0]; p.y[g] = rec.r[1]; p.z[g] = rec.r[2]; }
  }
  for (std::size_t k = 0; k < remote.size(); ++k)
    link_[remote_from[k].first].recv.push_back(remote_slot[k]);
  // (the messages keep each sender's order, so recv[m] is the m-th particle it sends)
  // Positions: each image is its source's (remote ones are set above) plus its offset.
  copy_images(p, p.x); copy_images(p, p.y); copy_images(p, p.z);
  for (std::size_t k = 0; k < ng; ++k) {
    if (p.ghost_source[k] == n + k) continue;
    p.x[n + k] += shift_x_[k]; p.y[n + k] += shift_y_[k]; p.z[n + k] += shift_z_[k];
  }
  grid.ghost_fluid_start.resize(nc + 1);
  grid.ghost_solid_start.resize(nc + 1);
  for (std::size_t c = 0; c <= nc; ++c) {
    grid.ghost_fluid_start[c] = std::uint32_t(n + start[c]);
    grid.ghost_solid_start[c] = std::uint32_t(n + start[nc + c]);
  }
  if (ng == 0) { grid.ghost_fluid_start.clear(); grid.ghost_solid_start.clear(); }
}

void Halo::restore(Particles& p, const std::vector<std::uint32_t>& sources,
                   const std::vector<double> (&shifts)[3]) {
  restore_images_only(p, sources, shifts);
  const std::size_t n = p.n_local;
  for (std::size_t k = 0; k < sources.size(); ++k) {
    p.kind[n + k] = p.kind[sources[k]];
    p.material[n + k] = p.material[sources[k]];
    p.id[n + k] = p.id[sources[k]];
    p.head_fixed[n + k] = p.head_fixed[sources[k]];
  }
  update_positions(p);
}

void Halo::restore_images_only(Particles& p, const std::vector<std::uint32_t>& sources,
                               const std::vector<double> (&shifts)[3]) {
  p.drop_ghosts();
  remote_ = false;
  link_[0] = Link{};
  link_[1] = Link{};
  const std::size_t n = p.n_local, ng = sources.size();
  p.resize(n + ng);
  p.n_local = n;
  p.ghost_source = sources;
  shift_x_ = shifts[0]; shift_y_ = shifts[1]; shift_z_ = shifts[2];
}

std::string Halo::links_state() const {
  std::string b;
  put(b, std::int32_t(axis_));
  for (const Link& l : link_) {
    put(b, std::int32_t(l.rank));
    put(b, l.send_shift);
    for (const auto* v : {&l.send, &l.recv}) {
      put(b, std::uint64_t(v->size()));
      b.append(reinterpret_cast<const char*>(v->data()), v->size() * sizeof(std::uint32_t));
    }
  }
  return b;
}

void Halo::read_links(const std::string& links, std::size_t n, const std::vector<std::uint32_t>& sources, int& axis,
                      Link (&out)[2]) {
  const std::size_t ng = sources.size();
  const char* q = links.data();
  const char* end = links.data() + links.size();
  auto need = [&](std::size_t bytes) {
    if (std::size_t(end - q) < bytes) throw std::runtime_error("checkpoint engine state: the halo links end early");
  };
  need(4);
  axis = get<std::int32_t>(q);
  for (Link& l : out) {
    need(12);
    l.rank = get<std::int32_t>(q);
    l.send_shift = get<double>(q);
    for (auto* v : {&l.send, &l.recv}) {
      need(8);
      const auto k = get<std::uint64_t>(q);
      need(k * sizeof(std::uint32_t));
      v->resize(k);
      std::memcpy(v->data(), q, k * sizeof(std::uint32_t));
      q += k * sizeof(std::uint32_t);
    }
    // (every index within the particles: a damaged file must not send the copies astray)
    for (const std::uint32_t i : l.send)
      if (i >= n) throw std::runtime_error("checkpoint engine state: a halo link sends a particle this rank lacks");
    for (const std::uint32_t g : l.recv)
      if (g < n || g >= n + ng || sources[g - n] != g)
        throw std::runtime_error("checkpoint engine state: a halo link fills a slot that is not a remote ghost");
  }
  if (axis < 0 || axis > 2) throw std::runtime_error("checkpoint engine state: the halo's axis is not x, y or z");
}

void Halo::check_links(const std::string& links, std::size_t n_local, const std::vector<std::uint32_t>& sources) {
  int axis = 0;
  Link links_read[2];
  read_links(links, n_local, sources, axis, links_read);
}

void Halo::restore_remote(Particles& p, const std::vector<std::uint32_t>& sources,
                          const std::vector<double> (&shifts)[3], const std::string& links,
                          const Communicator* comm) {
  restore_images_only(p, sources, shifts);
  read_links(links, p.n_local, sources, axis_, link_);
  remote_ = true;
  comm_ = comm;
  // The remote ghosts' constants, then every image's from its (local or remote) source.
  update(p, p.kind, p.material, p.id, p.head_fixed);
  update_positions(p);
}

void Halo::fill_remote(const Particles& p, const Field* fields, std::size_t n_fields) const {
  std::size_t record = 0;  // bytes per particle, all fields
  for (std::size_t f = 0; f < n_fields; ++f) record += fields[f].bytes;
  for (int dir = 0; dir < 2; ++dir) {
    const Link& out = link_[dir];
    const Link& from = link_[1 - dir];
    std::string msg(out.send.size() * record, '\0'), in;
    char* q = msg.data();
    for (std::size_t f = 0; f < n_fields; ++f)  // (field by field: each a contiguous block)
      for (const std::uint32_t i : out.send) {
        std::memcpy(q, fields[f].data + std::size_t(i) * fields[f].bytes, fields[f].bytes);
        q += fields[f].bytes;
      }
    comm_->sendrecv_sized(out.rank, msg, from.rank, in, from.recv.size() * record, 20 + dir);
    const char* r = in.data();
    for (std::size_t f = 0; f < n_fields; ++f)
      for (const std::uint32_t g : from.recv) {
        std::memcpy(fields[f].data + std::size_t(g) * fields[f].bytes, r, fields[f].bytes);
        r += fields[f].bytes;
      }
  }
}

void Halo::update_positions(Particles& p) const {
  const std::size_t n = p.n_local;
  if (remote_) {
    for (int dir = 0; dir < 2; ++dir) {
      const Link& out = link_[dir];
      const Link& from = link_[1 - dir];
      std::string msg, in;
      msg.reserve(out.send.size() * 24);
      for (const std::uint32_t i : out.send) {
        double r[3] = {p.x[i], p.y[i], p.z[i]};
        r[axis_] += out.send_shift;
        put(msg, r[0]); put(msg, r[1]); put(msg, r[2]);
      }
      comm_->sendrecv_sized(out.rank, msg, from.rank, in, from.recv.size() * 24, 30 + dir);
      const char* q = in.data();
      for (const std::uint32_t g : from.recv) {
        p.x[g] = get<double>(q); p.y[g] = get<double>(q); p.z[g] = get<double>(q);
      }
    }
  }
  for (std::size_t k = 0; k < p.ghost_source.size(); ++k) {
    const std::uint32_t s = p.ghost_source[k];
    if (s == n + k) continue;  // a remote ghost (filled above)
    p.x[n + k] = p.x[s] + shift_x_[k];
    p.y[n + k] = p.y[s] + shift_y_[k];
    p.z[n + k] = p.z[s] + shift_z_[k];
  }
}

void Halo::reverse_or(const Particles& p, std::vector<std::uint8_t>& flags) const {
  if (!remote_) return;
  for (int dir = 0; dir < 2; ++dir) {
    // The flags of the ghosts that came from the neighbour along dir go back to it; the
    // neighbour on the other side returns those of the particles I sent it.
    const Link& back = link_[dir];
    const Link& mine = link_[1 - dir];
    std::string msg(back.recv.size(), '\0'), in;
    for (std::size_t m = 0; m < back.recv.size(); ++m) msg[m] = char(flags[back.recv[m]]);
    comm_->sendrecv(back.rank, msg, mine.rank, in, 40 + dir);
    if (in.size() != mine.send.size()) throw std::runtime_error("halo: malformed flags from a neighbour");
    for (std::size_t m = 0; m < mine.send.size(); ++m) flags[mine.send[m]] |= std::uint8_t(in[m]);
  }
}

}  // namespace pfsph

#include "geometry/bodies.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "core/cell_grid.hpp"
#include "core/warning_log.hpp"
#include "geometry/fracture.hpp"
#include "geometry/lattice.hpp"
#include "geometry/surfaces.hpp"
#include "io/case_file.hpp"
#include "io/particle_files.hpp"

namespace pfsph {

namespace {
// `label` as a TOML key in a suggested types table: bare when it can be, else quoted.
std::string toml_key(const std::string& label) {
  const bool bare = !label.empty() && std::all_of(label.begin(), label.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
  });
  if (bare) return label;
  std::string q = "\"";
  for (char ch : label) q += ch == '"' || ch == '\\' ? std::string("\\") + ch : std::string(1, ch);
  return q + "\"";
}

// Initial water of the particle just added (spec §4): a porous solid gets its body's head
// profile psi(r), or its water content with psi = NaN; sim/richards_coupling.cpp turns both
// into the storage W. Fluid keeps Theta_f = 1, psi_f = 0 (Particles::add).
void set_initial_water(const CaseConfig& cfg, const BodySpec& b, Particles& p) {
  const std::size_t i = p.size() - 1;
  if (p.kind[i] != Kind::solid || p.material[i] >= cfg.materials.size() ||
      !cfg.materials[p.material[i]].porous)
    return;
  const BodyWater& w = b.water;
  if (w.theta_given) {
    p.theta[i] = w.theta;
    p.psi[i] = std::nan("");
  } else {
    const Vec3 d = Vec3{p.x[i], p.y[i], p.z[i]} - w.psi_origin;
    p.psi[i] = w.psi + dot(w.psi_gradient, d);
  }
  // 2 + g: held by body group g (at its initial head, or at its psi(t)); 1, held in no
  // group, comes only from a checkpoint written before every held body had its group.
  p.head_fixed[i] = !w.held() ? 0 : w.held_group < 0 ? 1 : std::uint8_t(2 + w.held_group);
}

// Shape test with the per-body set-up (surface frame, height fields) done once, not per site.
class BodyShape {
 public:
  BodyShape(const BodySpec& b, double dx) : b_(b) {
    if (b.shape == "surface") surface_.emplace(b);
    if (b.shape == "fracture") fracture_.emplace(b.fracture, dx);
  }
  bool contains(Vec3 r) const {
    if (surface_) return surface_->contains(r);
    if (fracture_) return fracture_->contains(r);
    // (|r - center| <= radius with a relative 1e-9 on the square: a site exactly on the
    // sphere, a whole number of dx from a centre on a site, must not fall out by the
    // coordinates' round-off, on some sides only; lattice sites off the sphere lie at
    // least (dx/R)^2 of R^2 away)
    if (b_.shape == "sphere") {
      const Vec3 d = r - b_.center;
      return dot(d, d) <= b_.radius * b_.radius * (1 + 1e-9);
    }
    if (b_.shape == "cylinder") {
      // Half-open along the axis, like a box: a length of n dx holds n lattice layers.
      const Vec3 d = r - b_.center;
      const double along = d[b_.axis], half = 0.5 * b_.length;
      return along >= -half && along < half && dot(d, d) - along * along <= b_.radius * b_.radius * (1 + 1e-9);
    }
    return r.x >= b_.lo.x && r.x < b_.hi.x && r.y >= b_.lo.y && r.y < b_.hi.y &&
           r.z >= b_.lo.z && r.z < b_.hi.z;
  }

 private:
  const BodySpec& b_;
  std::optional<SurfaceShape> surface_;
  std::optional<FractureShape> fracture_;
};

// Which body took each lattice site (0 = free, else body index + 1), in pages of 4096
// consecutive sites allocated when first touched: exact overlap detection whatever the
// shapes, at 2 bytes per site of the pages the bodies touch (a 10 x 30 cm fracture at
// dx = 2e-4: about 40 MB) and O(1) per site.
// The cells are the lattice's dx cubes, and on a closed axis whose length is no whole number
// of dx also the partial cell at hi beyond the last site's (whose centre lies outside): a file
// particle there is in a cell of its own, not in the last site's.
class SiteOwners {
 public:
  explicit SiteOwners(const Lattice& lat, const CaseConfig& cfg) {
    for (int a = 0; a < 3; ++a) {
      cells_[a] = lat.n[a];
      const double cover = std::ceil((cfg.hi[a] - cfg.lo[a]) / lat.dx - 1e-9);
      if (!lat.periodic[a] && cover > double(cells_[a]) && cover < 4.6e18)
        cells_[a] = std::int64_t(cover);
    }
    const double sites = double(cells_[0]) * double(cells_[1]) * double(cells_[2]);
    if (sites > double(1ull << 40))
      throw CaseError(fmt::format("{}: the domain holds {:.3g} lattice sites at dx = {}, more "
                                  "than this builder handles (2^40)",
                                  cfg.file, sites, cfg.dx));
    pages_.resize(static_cast<std::size_t>((std::uint64_t(sites) >> kPageBits) + 1));
  }
  // Cells along axis a: the lattice's sites, and a partial cell at hi (above).
  std::int64_t cells(int a) const { return cells_[a]; }
  // The owner slot of the (wrapped) cell idx.
  std::uint16_t& at(const std::int64_t idx[3]) {
    const std::uint64_t key =
        std::uint64_t(idx[0]) + std::uint64_t(cells_[0]) * (std::uint64_t(idx[1]) + std::uint64_t(cells_[1]) * std::uint64_t(idx[2]));
    auto& page = pages_[key >> kPageBits];
    if (!page) page.reset(new std::uint16_t[kPageSize]());
    return page[key & (kPageSize - 1)];
  }

 private:
  static constexpr int kPageBits = 12;
  static constexpr std::uint64_t kPageSize = 1ull << kPageBits;
  std::vector<std::unique_ptr<std::uint16_t[]>> pages_;
  std::int64_t cells_[3];
};

class Builder {
 public:
  Builder(const CaseConfig& cfg, Particles& p, const BodyFilter* keep = nullptr)
      : cfg_(cfg), p_(p), keep_(keep), next_id_(p.n_local), lat_(cfg), owners_(lat_, cfg) {
    if (cfg.bodies.size() >= 65535)
      throw CaseError(fmt::format("{}: at most 65534 bodies", cfg.file));
  }

  // One line per file body added so far: what its file's types became (describe_file_bodies).
  const std::vector<std::string>& file_notes() const { return file_notes_; }

  // Sets up every body's shape and reads the particle files, counts the sites (an upper
  // bound: overlaps are not yet known) and reserves the particle arrays once, so that
  // millions of particles are appended without reallocation.
  void prepare() {
    check_size();
    std::size_t total = p_.n_local;
    for (const BodySpec& b : cfg_.bodies) {
      auto& s = shapes_.emplace_back();
      std::size_t count = 0;
      auto counter = [&count](const std::int64_t*) { ++count; };
      if (b.shape == "file") {
        s.file = std::make_unique<ParticleFileData>();
        try {
          // (image flags unwrap only along the domain's periodic axes, as in LAMMPS read_data)
          *s.file = read_particle_file(b.file.resolved, b.file.format, kFormatKeyHint,
                                       {cfg_.periodic[0], cfg_.periodic[1], cfg_.periodic[2]});
        } catch (const CaseError& e) {
          throw CaseError(
              fmt::format("{}:{}: body '{}': {}", cfg_.file, b.source_line, b.name, e.what()));
        }
        count = s.file->size();
        if (count == 0)
          throw CaseError(fmt::format("{}:{}: body '{}': {}: the file holds no particles", cfg_.file,
                                      b.source_line, b.name, b.file.resolved));
      } else if (b.shape == "fracture") {
        s.fracture = std::make_unique<FractureShape>(b.fracture, cfg_.dx);
        for_each_site(b, *s.fracture, counter);
      } else {
        s.lattice = std::make_unique<BodyShape>(b, cfg_.dx);
        for_each_site(b, *s.lattice, counter);
      }
      total += count;
    }
    // (with a filter: the share it expects to keep, or nothing; the arrays then grow)
    reserve(keep_ ? p_.n_local + keep_->expected : total);
  }

  // Before any site is visited: the lattice sites in the bodies' bounding boxes (an upper
  // bound of their particles, at most about twice the count for a sphere) must stay below
  // what the particle indices hold (2^32; every rank visits every site), and a build that
  // stores every particle (one process) must fit this machine's memory at 64 bytes a site
  // (a particle takes at least 130). Else counting alone would take minutes and the
  // allocation fail.
  void check_size() const {
    double bound = 0, largest = 0;
    const BodySpec* largest_body = nullptr;
    for (const BodySpec& b : cfg_.bodies) {
      if (b.shape == "file") continue;  // (its reader reserves no more than the file holds)
      const Box3 bb = visit_bounds(b);
      double sites = 1;
      const double lo[3] = {bb.lo.x, bb.lo.y, bb.lo.z}, hi[3] = {bb.hi.x, bb.hi.y, bb.hi.z};
      for (int a = 0; a < 3; ++a) {
        const auto [i0, i1] = lat_.range(a, lo[a], hi[a]);
        sites *= double(std::max<std::int64_t>(0, i1 - i0 + 1));
      }
      bound += sites;
      if (sites > largest) { largest = sites; largest_body = &b; }
    }
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
    const double memory = pages > 0 && page > 0 ? double(pages) * double(page) : 0;
    const bool too_many = bound > 4294967295.0;
    const bool too_big = !keep_ && memory > 0 && 64.0 * bound > memory;
    if (!too_many && !too_big) return check_grid_size(memory);
    throw CaseError(fmt::format(
        "{}:{}: the bodies span up to {:.3g} lattice sites of particles.dx = {} m (body '{}' up "
        "to {:.3g}), {}: a larger particles.dx or smaller bodies",
        cfg_.file, largest_body->source_line, bound, cfg_.dx, largest_body->name, largest,
        too_many ? "more than the 4.29e9 particles a run can index"
                 : fmt::format("which would need about {:.3g} GiB or more, and this machine has {:.3g} GiB",
                               130.0 * bound / 2 / double(1 << 30), memory / double(1 << 30))));
  }

  // The neighbour grid covers the whole domain, bodies or not: its cells must fit the sorts'
  // 32-bit keys, which hold a kind and a cell (kind x cells + cell: fewer than 2^31 cells),
  // and on one process their memory. (On several ranks each holds a slab's.)
  void check_grid_size(double memory) const {
    Domain d;
    for (int a = 0; a < 3; ++a) {
      d.lo[a] = cfg_.lo[a];
      d.hi[a] = cfg_.hi[a];
    }
    const double cut = cfg_.h * (1.0 + cfg_.skin);
    const double cells = CellGrid::cells_for(d, cut), bytes = cells * CellGrid::kBytesPerCell;
    const bool too_many = cells > 2147483647.0;
    if (!too_many && !(!keep_ && memory > 0 && bytes > 0.5 * memory)) return;
    throw CaseError(fmt::format(
        "{}: [domain] of {:.3g} x {:.3g} x {:.3g} m needs {:.3g} cells of the neighbour search "
        "(cut/8 x cut/2 x cut/2, cut = h (1 + run.skin) = {:.3g} m) wherever bodies are or not, {}: "
        "expected a domain closer to the bodies (or a larger particles.h)",
        cfg_.file, d.length(0), d.length(1), d.length(2), cells, cut,
        too_many ? std::string("more than the 2.15e9 a grid can index")
                 : fmt::format("about {:.3g} GiB, more than half of this machine's {:.3g} GiB",
                               bytes / double(1 << 30), memory / double(1 << 30))));
  }

  // Adds the particles of body bi (after prepare()); returns how many.
  std::size_t add_body(std::uint32_t bi) {
    Shapes& s = shapes_[bi];
    std::size_t n = 0;
    if (s.file) n = add_file(bi, *s.file);
    else if (s.fracture) n = add_sites(bi, *s.fracture);
    else n = add_sites(bi, *s.lattice);
    s = Shapes();  // height fields and file data are not needed any more
    return n;
  }

 private:
  // Claims the (wrapped) site for body bi. False when it is the body's own periodic image or
  // a taken site the body skips; throws on a forbidden overlap (a file body with overlap =
  // "keep" shares cells among its own particles, but not with other bodies). `where` names
  // the particle in messages about file bodies.
  bool claim(const std::int64_t idx[3], std::uint32_t bi, const std::string& where = "") {
    std::uint16_t& o = owners_.at(idx);
    if (o == 0) {
      o = static_cast<std::uint16_t>(bi + 1);
      return true;
    }
    const BodySpec& b = cfg_.bodies[bi];
    const bool own = o == bi + 1;
    if (own && b.shape != "file") return false;  // own periodic image
    // An off-lattice file (overlap = "keep") may put several of its particles in one cell.
    if (own && b.overlap == "keep") return true;
    if (b.overlap == "skip") return false;
    const BodySpec& other = cfg_.bodies[o - 1];
    const Vec3 r = lat_.site(idx[0], idx[1], idx[2]);
    if (own)
      throw CaseError(fmt::format(
          "{}: two particles of body '{}' ({}:{}) fall into the lattice cell of site ({:.6g}, "
          "{:.6g}, {:.6g}) (spacing dx = {}): duplicate or too close. A file on a lattice shifted from the "
          "case's (one that starts at 0, not at dx/2) goes onto its sites with the body's offset{}; a file on "
          "no cubic lattice takes overlap = \"keep\"; overlap = \"skip\" keeps the first and drops the other",
          where, b.name, cfg_.file, b.source_line, r.x, r.y, r.z, cfg_.dx, file_shift_hint_));
    // (a droplet placed into a wall: "skip" would cut it, which is seldom what was meant)
    const bool shaped = b.kind == "fluid" && (b.shape == "sphere" || b.shape == "cylinder");
    throw CaseError(fmt::format(
        "{}{}:{}: body '{}' overlaps body '{}' (line {}) at lattice site ({:.6g}, {:.6g}, "
        "{:.6g}); {}set overlap = \"skip\" in body '{}' to leave taken sites to '{}'{}",
        where.empty() ? "" : where + ": ", cfg_.file, b.source_line, b.name, other.name,
        other.source_line, r.x, r.y, r.z, shaped ? "move its center (or shrink its radius) clear of it, or " : "",
        b.name, other.name, shaped ? " (which cuts those sites out of the " + b.shape + ")" : ""));
  }

  static Kind kind_of(const BodySpec& b) { return b.kind == "solid" ? Kind::solid : Kind::fluid; }

  void add_site(const BodySpec& b, const std::int64_t idx[3]) {
    const Kind kind = kind_of(b);
    const std::uint16_t mat = kind == Kind::solid ? b.material_index : 0;
    const Vec3 r = lat_.site(idx[0], idx[1], idx[2]);
    if (!kept(kind, mat, r)) return;
    p_.add(kind, r.x, r.y, r.z, mat, b.velocity.x, b.velocity.y, b.velocity.z);
    p_.id.back() = next_id_ - 1;
    set_initial_water(cfg_, b, p_);
  }

  // The box whose lattice sites a body's build visits: its bounds, but on a periodic axis a
  // box (or a cylinder along it) longer than the period only over one period (a dx beyond):
  // every site it holds is there, and the images further out are those sites again (a box
  // 400 m long on a 1 mm period took seconds, at 2e3 m it was refused for its size).
  Box3 visit_bounds(const BodySpec& b) const {
    Box3 bb = body_bounds(b);
    for (int a = 0; a < 3; ++a) {
      const double period = cfg_.hi[a] - cfg_.lo[a];
      if (!cfg_.periodic[a]) continue;
      if (b.shape == "box" && bb.hi[a] - bb.lo[a] > period + cfg_.dx) bb.hi[a] = bb.lo[a] + period + cfg_.dx;
      // (a cylinder along a periodic axis, longer than the period, likewise about its centre)
      if (b.shape == "cylinder" && b.axis == a && b.length > period + 2 * cfg_.dx) {
        bb.lo[a] = b.center[a] - 0.5 * period - cfg_.dx;
        bb.hi[a] = b.center[a] + 0.5 * period + cfg_.dx;
      }
    }
    return bb;
  }

  // Numbers the particle being made (ids count every particle of the case, kept or not) and
  // asks the filter whether to store it.
  bool kept(Kind kind, std::uint16_t material, const Vec3& r) {
    ++next_id_;
    return !keep_ || keep_->keep(kind, material, r);
  }

  // Calls f(idx) with the wrapped index of every lattice site inside shape `shape` of body b
  // (a periodic image may come twice).
  template <class F>
  void for_each_site(const BodySpec& b, const BodyShape& shape, F&& f) const {
    const Box3 bb = visit_bounds(b);
    const auto [i0, i1] = lat_.range(0, bb.lo.x, bb.hi.x);
    const auto [j0, j1] = lat_.range(1, bb.lo.y, bb.hi.y);
    const auto [k0, k1] = lat_.range(2, bb.lo.z, bb.hi.z);
    // Faces (box, surface) on a periodic axis are tested a hair (1e-9 dx) above the site: a
    // site that lies on a face is then in the body at lo and out at hi however its images
    // round, so a body one period long holds every site once (a site at hi whose image at lo
    // rounded below lo was in neither, and the body had a hole one layer wide at the seam).
    // So are a cylinder's ends (along its axis only: across it the round surface is judged
    // with its own tolerance, and spheres have no faces).
    Vec3 hair;
    if (b.shape == "box" || b.shape == "surface")
      for (int a = 0; a < 3; ++a) hair[a] = lat_.periodic[a] ? 1e-9 * cfg_.dx : 0.0;
    if (b.shape == "cylinder" && lat_.periodic[b.axis]) hair[b.axis] = 1e-9 * cfg_.dx;
    for (auto k = k0; k <= k1; ++k)
      for (auto j = j0; j <= j1; ++j)
        for (auto i = i0; i <= i1; ++i) {
          // The shape is tested at the unwrapped position, so it wraps on periodic axes.
          if (!shape.contains(lat_.site(i, j, k) + hair)) continue;
          std::int64_t idx[3] = {i, j, k};
          if (lat_.wrap(idx)) f(idx);
        }
  }

  // A fracture's sites row by row: the rotation is about x, so (v, w) are fixed along a
  // lattice row and most rows are wholly outside, wholly solid or wholly open; the cost is
  // the particles plus the rows of the bounding box's y-z rectangle.
  template <class F>
  void for_each_site(const BodySpec& b, const FractureShape& shape, F&& f) const {
    const FractureSpec& fs = b.fracture;
    const Box3 bb = visit_bounds(b);
    const auto [i0, i1] = lat_.range(0, bb.lo.x, bb.hi.x);
    const auto [j0, j1] = lat_.range(1, bb.lo.y, bb.hi.y);
    const auto [k0, k1] = lat_.range(2, bb.lo.z, bb.hi.z);
    for (auto k = k0; k <= k1; ++k)
      for (auto j = j0; j <= j1; ++j) {
        const Vec3 row = shape.frame().to_local(lat_.site(0, j, k));
        const FractureShape::Row kind = shape.classify(row.y, row.z);
        if (kind == FractureShape::Row::empty) continue;
        for (auto i = i0; i <= i1; ++i) {
          // (the width's faces a hair above the site on a periodic x, as for a box above)
          const double u = lat_.site(i, j, k).x + (lat_.periodic[0] ? 1e-9 * cfg_.dx : 0.0) - fs.origin.x;
          if (u < 0 || u >= fs.width) continue;
          if (kind == FractureShape::Row::depends && shape.wall_at_local({u, row.y, row.z}) == 0)
            continue;
          std::int64_t idx[3] = {i, j, k};
          if (lat_.wrap(idx)) f(idx);
        }
      }
  }

  template <class Shape>
  std::size_t add_sites(std::uint32_t bi, const Shape& shape) {
    const BodySpec& b = cfg_.bodies[bi];
    std::size_t added = 0;
    for_each_site(b, shape, [&](const std::int64_t idx[3]) {
      if (!claim(idx, bi)) return;
      add_site(b, idx);
      ++added;
    });
    return added;
  }

  // A file body's `kind` gives every particle one role, whatever its type: a LAMMPS file of
  // walls and water (types 1 and 2) read with kind = "fluid" would let its walls flow away
  // without a word. Said when the file's particles are of more than one type, with how
  // many of each and the table that maps them (which, mapping them alike, is not warned of).
  void warn_kind_over_types(const BodySpec& b, const ParticleFileData& d) const {
    std::vector<std::size_t> count(d.labels.size(), 0);
    for (const std::uint32_t t : d.type) ++count[t];
    std::string counts, table;
    std::size_t used = 0;
    for (std::size_t t = 0; t < count.size(); ++t) {
      if (count[t] == 0) continue;
      ++used;
      const std::string& name = !d.names[t].empty() && d.names[t] != d.labels[t] ? d.names[t]
                                : t < d.mass_names.size() ? d.mass_names[t] : std::string();
      counts += fmt::format("{}type {}{}: {}", counts.empty() ? "" : ", ", shown_text(d.labels[t]),
                            name.empty() || name == d.labels[t] ? std::string() : " (" + shown_text(name) + ")",
                            count[t]);
      table += fmt::format("{}{} = \"{}\"", table.empty() ? "" : ", ", shown_text(toml_key(d.labels[t])),
                           b.kind == "solid" ? b.material : std::string("fluid"));
    }
    if (used < 2) return;
    pfsph::warn(fmt::format(
        "{}: body '{}' ({}:{}) gives kind = \"{}\", so all {} particles of the file become {}, whatever their type "
        "({}); to give each type its own role, replace kind by a types table of each type's role, \"fluid\" or a "
        "[[material]] name (types = {{ {} }} keeps this import without the warning)",
        d.path, b.name, cfg_.file, b.source_line, b.kind, d.size(),
        b.kind == "solid" ? "'" + b.material + "' solid" : std::string("fluid"), counts, table));
  }

  std::size_t add_file(std::uint32_t bi, const ParticleFileData& d) {
    const BodySpec& b = cfg_.bodies[bi];
    const ParticleFileSpec& fs = b.file;
    const std::string body_at = fmt::format("{}:{}: body '{}'", cfg_.file, b.source_line, b.name);
    const double m0 = cfg_.rho0 * cfg_.dx * cfg_.dx * cfg_.dx;
    const bool warn = !keep_ || keep_->warn;
    for (std::size_t t = 0; t < d.masses.size() && warn; ++t)
      if (std::isfinite(d.masses[t]) && std::abs(d.masses[t] - m0) > 1e-3 * m0)
        pfsph::warn(fmt::format("{}:{}: Masses: type {} has mass {:g}, but the case's particle mass rho0 dx^3 is "
                                "{:g} (another spacing or unit system?); pfsph gives every particle rho0 dx^3",
                                d.path, d.mass_line[t], t + 1, d.masses[t], m0));
    if (d.has_box && warn)
      for (int a = 0; a < 3; ++a)
        if (cfg_.periodic[a] &&
            std::abs((d.box_hi[a] - d.box_lo[a]) - (cfg_.hi[a] - cfg_.lo[a])) > 1e-6 * cfg_.dx)
          pfsph::warn(fmt::format("{}: the file's box is {:g} long along {}, the periodic domain {:g}: its "
                                  "particles may not continue across the boundary",
                                  d.path, d.box_hi[a] - d.box_lo[a], "xyz"[a], cfg_.hi[a] - cfg_.lo[a]));

    if (d.ignored_images > 0 && warn) {
      std::string axes;
      for (int a = 0; a < 3; ++a)
        if (d.ignored_image_axes[std::size_t(a)]) axes += std::string(axes.empty() ? "" : ", ") + "xyz"[a];
      pfsph::warn(fmt::format(
          "{}:{}: {} atom{} non-zero image flags along {} ({} this line), which the case does not make periodic "
          "(key 'domain.periodic' of {}): those flags are ignored, as LAMMPS read_data resets them to 0, and the "
          "atoms stay where their Atoms lines put them (body '{}', {}:{})",
          d.path, d.ignored_image_line, d.ignored_images, d.ignored_images == 1 ? " has" : "s have", axes,
          d.ignored_images == 1 ? "on" : "the first on", cfg_.file, b.name, cfg_.file, b.source_line));
    }

    if (!fs.types.empty() && !d.has_types())
      throw CaseError(fmt::format(
          "{}: types is given, but {} has no types (no 'type' column): expected a file with a type "
          "per particle, or kind (and material) instead of types for all its particles",
          body_at, d.path));
    // Kind and material of each of the file's type labels.
    struct Role { Kind kind; std::uint16_t material; };
    std::vector<std::optional<Role>> role(d.labels.size());
    const Role body_role{kind_of(b), kind_of(b) == Kind::solid ? b.material_index : std::uint16_t(0)};
    auto role_named = [&](const std::string& what) -> std::optional<Role> {
      if (what == "fluid") return Role{Kind::fluid, 0};
      for (std::size_t m = 0; m < cfg_.materials.size(); ++m)
        if (cfg_.materials[m].name == what) return Role{Kind::solid, std::uint16_t(m)};
      return std::nullopt;
    };
    std::vector<bool> key_used(fs.types.size(), false);  // (a key that matches no type: a slip)
    for (std::size_t t = 0; t < d.labels.size(); ++t) {
      if (fs.kind_given) {
        role[t] = body_role;
      } else if (!fs.types.empty()) {
        // (a type that two keys name, its number and its name, mapped two ways: no silent winner)
        const std::pair<std::string, std::string>* matched = nullptr;
        for (const auto& entry : fs.types) {
          const auto& [label, what] = entry;
          // (a key that is some type's number means that type: a file pfsph exported with
          // materials named "1" and "2" has names that are other types' numbers)
          const bool a_number = std::find(d.labels.begin(), d.labels.end(), label) != d.labels.end();
          const bool by_mass_name = t < d.mass_names.size() && !d.mass_names[t].empty() && label == d.mass_names[t];
          if (label == d.labels[t] || (!a_number && ((!d.names[t].empty() && label == d.names[t]) || by_mass_name))) {
            if (matched && matched->second != what)
              throw CaseError(fmt::format(
                  "{}:{}: body '{}': types maps the file's type {} twice, as '{}' by the key '{}' and as '{}' "
                  "by the key '{}' (its number and its name): keep one of them",
                  cfg_.file, b.source_line, b.name, d.labels[t], matched->second, matched->first, what, label));
            matched = &entry;
            key_used[std::size_t(&entry - fs.types.data())] = true;
            role[t] = role_named(what);
          }
        }
      } else {
        role[t] = role_named(d.names[t].empty() ? d.labels[t] : d.names[t]);
        // (an Atom Type Label that names no role: the Masses comment may)
        if (!role[t] && t < d.mass_names.size() && !d.mass_names[t].empty()) role[t] = role_named(d.mass_names[t]);
      }
    }

    for (std::size_t k = 0; k < fs.types.size(); ++k)
      if (!fs.kind_given && !key_used[k]) {
        std::string known;
        for (std::size_t t = 0; t < d.labels.size(); ++t) {
          known += (known.empty() ? "" : ", ") + shown_text(d.labels[t]);
          const std::string& name = !d.names[t].empty() && d.names[t] != d.labels[t] ? d.names[t]
                                    : t < d.mass_names.size() ? d.mass_names[t] : d.names[t];
          if (!name.empty() && name != d.labels[t]) known += " (" + shown_text(name) + ")";
        }
        throw CaseError(fmt::format("{}:{}: body '{}': types key '{}' matches no type of {} (its types: {}): "
                                    "expected a type number, label or Masses name of the file",
                                    cfg_.file, b.source_line, b.name, fs.types[k].first, d.path, known));
      }
    if (fs.kind_given && d.has_types() && warn) warn_kind_over_types(b, d);
    file_shift_hint_ = uniform_shift_hint(d, fs.offset);
    std::vector<std::size_t> made(std::max<std::size_t>(1, d.labels.size()), 0);  // (per type)
    std::size_t added = 0, off_site = 0, porous_made = 0;
    for (std::size_t n = 0; n < d.size(); ++n) {
      const std::string where = fmt::format("{}:{}", d.path, d.line[n]);
      Role r = body_role;
      if (d.has_types() && !fs.kind_given) {
        const std::uint32_t t = d.type[n];
        if (!role[t]) {
          // (a label of a binary file, or with a NUL in it: shown_text's ?, not the bytes)
          const std::string shown =
              d.names[t].empty() || d.names[t] == d.labels[t]
                  ? "'" + shown_text(d.labels[t]) + "'"
                  : fmt::format("'{}' ({})", shown_text(d.labels[t]), shown_text(d.names[t]));
          throw CaseError(fmt::format(
              "{}: type {} is {}; map it in body '{}' ({}:{}), e.g. types = {{ {} = \"fluid\" }} "
              "(values: \"fluid\" or a [[material]] name), or give the body a kind",
              where, shown,
              fs.types.empty() ? "neither \"fluid\" nor a [[material]] name"
                               : "not in the body's types table",
              b.name, cfg_.file, b.source_line, shown_text(toml_key(d.labels[t]))));
        }
        r = *role[t];
      } else if (r.kind == Kind::solid && b.material.empty()) {
        throw CaseError(fmt::format("{}: solid particles need a material", body_at));
      }
      const bool porous = r.kind == Kind::solid && cfg_.materials.at(r.material).porous;
      if (porous && !b.water.given)
        throw CaseError(fmt::format(
            "{}: a particle of porous material '{}' needs its initial water: give body '{}' "
            "({}:{}) psi (the initial pressure head, m) or theta, which its porous particles take",
            where, cfg_.materials[r.material].name, b.name, cfg_.file, b.source_line));
      porous_made += porous;
      double pos[3] = {d.x[n] + fs.offset.x, d.y[n] + fs.offset.y, d.z[n] + fs.offset.z};
      // (how the position came about, for the messages below: the offset, a LAMMPS line's
      // image flags, which move it by whole boxes of the file's header)
      auto moved_by = [&] {
        std::string m = fs.offset.x != 0 || fs.offset.y != 0 || fs.offset.z != 0 ? " (after the offset)" : "";
        if (const auto f = d.image_of(n))
          m += fmt::format(" (unwrapped by the line's image flags {} {} {}, whole lengths of the header's box "
                           "{:.6g} x {:.6g} x {:.6g} m)",
                           (*f)[0], (*f)[1], (*f)[2], d.box_hi.x - d.box_lo.x, d.box_hi.y - d.box_lo.y,
                           d.box_hi.z - d.box_lo.z);
        return m;
      };
      std::int64_t idx[3] = {0, 0, 0};
      double worst = 0;
      for (int a = 0; a < 3; ++a) {
        const double lo = cfg_.lo[a], len = cfg_.hi[a] - cfg_.lo[a];
        if (cfg_.periodic[a]) {
          // (a position a million periods away, or not finite, wraps to nowhere in particular:
          // the wrap loses its digits)
          if (!(std::abs(pos[a] - lo) <= 1e6 * len))
            throw CaseError(fmt::format(
                "{}: particle at ({:.9g}, {:.9g}, {:.9g}){} lies more than 1e6 periods outside the "
                "periodic domain along {} [{}, {}) (body '{}', {}:{}): expected a position near the "
                "domain",
                where, pos[0], pos[1], pos[2], moved_by(),
                "xyz"[a], lo, cfg_.hi[a], b.name, cfg_.file, b.source_line));
          // (a file in other units wraps onto itself many times over: said as such)
          if (n == 0) {
            const std::vector<double>& c = a == 0 ? d.x : a == 1 ? d.y : d.z;
            const auto [c_lo, c_hi] = std::minmax_element(c.begin(), c.end());
            if (*c_hi - *c_lo > 30 * len)
              throw CaseError(fmt::format(
                  "{}: body '{}' ({}:{}): the file's particles span {:.6g} m along {}, {:.3g} times the periodic "
                  "domain's length {:.6g} m: a file in other units (the case is in m)? expected particles "
                  "within about one period",
                  d.path, b.name, cfg_.file, b.source_line, *c_hi - *c_lo, "xyz"[a], (*c_hi - *c_lo) / len, len));
          }
          pos[a] = lo + (pos[a] - lo) - len * std::floor((pos[a] - lo) / len);
          if (pos[a] >= lo + len) pos[a] = lo;
        } else if (!(pos[a] >= lo && pos[a] < cfg_.hi[a])) {
          // (a file in other units, mm or um for m: its particles span far more than the
          // domain; said with the span)
          const std::vector<double>& c = a == 0 ? d.x : a == 1 ? d.y : d.z;
          const auto [c_lo, c_hi] = std::minmax_element(c.begin(), c.end());
          const double span = *c_hi - *c_lo, ratio = span / len;
          const std::string units =
              d.size() > 1 && ratio > 30  // (not a small one: a thin wall's file spans a few dx)
                  ? fmt::format("; the file's particles span {:.6g} m along {}, {:.3g} times the domain's length: "
                                "a file in other units (the case is in m)?",
                                span, "xyz"[a], ratio)
                  : std::string();
          throw CaseError(fmt::format(
              "{}: particle at ({:.9g}, {:.9g}, {:.9g}){} lies outside the domain along {} "
              "[{}, {}) (body '{}', {}:{}){}",
              where, pos[0], pos[1], pos[2], moved_by(),
              "xyz"[a], lo, cfg_.hi[a], b.name, cfg_.file, b.source_line, units));
        }
        // (the cell it falls in; one in the partial cell at a closed hi has a cell of its own)
        idx[a] = std::min<std::int64_t>(
            owners_.cells(a) - 1, std::max<std::int64_t>(0, std::int64_t(std::floor((pos[a] - lo) / cfg_.dx))));
        // (the site's coordinate along a alone: the other indices are not set yet)
        worst = std::max(worst, std::abs(pos[a] - (cfg_.lo[a] + (double(idx[a]) + 0.5) * cfg_.dx)));
      }
      if (worst > 0.25 * cfg_.dx && b.overlap != "keep") ++off_site;
      if (!claim(idx, bi, where)) continue;
      ++made[d.has_types() ? d.type[n] : 0];
      Vec3 v;
      if (r.kind == Kind::fluid) {
        if (fs.velocity_given) v = b.velocity;
        else if (d.has_velocities()) v = {d.vx[n], d.vy[n], d.vz[n]};
        // (as a body's velocity key is checked when the case is read: the run would stop at
        // its first step; a new state only, as bodies are built for no restart)
        if (const std::string m = too_fast(norm(v), cfg_.max_mach, cfg_.c); !m.empty())
          throw CaseError(fmt::format("{}: the file's velocity ({:.6g}, {:.6g}, {:.6g}) m/s (body '{}', {}:{}): {}",
                                      where, v.x, v.y, v.z, b.name, cfg_.file, b.source_line, m));
      }
      ++added;
      if (!kept(r.kind, r.material, {pos[0], pos[1], pos[2]})) continue;
      p_.add(r.kind, pos[0], pos[1], pos[2], r.material, v.x, v.y, v.z);
      p_.id.back() = next_id_ - 1;
      set_initial_water(cfg_, b, p_);
    }
    if (b.water.given && porous_made == 0)
      throw CaseError(fmt::format("{}: psi or theta is given, but {} holds no particle of a porous "
                                  "material: expected no water keys (they are only for porous particles)",
                                  body_at, d.path));
    if (off_site > 0 && warn)
      pfsph::warn(fmt::format("{}: {} of {} particles lie more than dx/4 from a lattice site (sites at domain.lo "
                              "+ (i + 1/2) dx); overlaps are judged by the lattice cell each particle falls in "
                              "(shift them with the body's offset to align{})",
                              d.path, off_site, d.size(), file_shift_hint_));
    file_shift_hint_.clear();
    // What each type became, for `pfsph check` (a types table with two roles swapped shows
    // here, not in the fluid and solid totals alone)
    auto role_text = [&](const Role& r) {
      return r.kind == Kind::fluid ? std::string("fluid") : "'" + cfg_.materials.at(r.material).name + "'";
    };
    std::string what;
    for (std::size_t t = 0; t < made.size(); ++t) {
      if (made[t] == 0) continue;
      const Role r = d.has_types() && !fs.kind_given && role[t] ? *role[t] : body_role;
      std::string type;
      if (d.has_types()) {
        const std::string& name = !d.names[t].empty() && d.names[t] != d.labels[t] ? d.names[t]
                                  : t < d.mass_names.size() ? d.mass_names[t] : std::string();
        type = fmt::format("type {}{}: ", shown_text(d.labels[t]),
                           name.empty() || name == d.labels[t] ? std::string() : " (" + shown_text(name) + ")");
      }
      what += fmt::format("{}{}{} {}", what.empty() ? "" : ", ", type, made[t], role_text(r));
    }
    file_notes_.push_back(fmt::format("body '{}' reads {}: {}{}", b.name, d.path, what,
                                      fs.kind_given ? " (the body's kind)" : ""));
    return added;
  }

  // A file whose particles all sit the same distance off the sites along each axis (LAMMPS's
  // sc lattice starts at its box corner, pfsph's sites dx/2 in): the offset that puts them on
  // the sites, as the end of a message (", e.g. offset = [...]"); "" when they are on the
  // sites already, or not on one shifted lattice (within dx/100, the rounding of positions
  // written with 6 digits).
  std::string uniform_shift_hint(const ParticleFileData& d, const Vec3& offset) const {
    if (d.size() == 0) return "";
    const std::vector<double>* c[3] = {&d.x, &d.y, &d.z};
    double shift[3];
    bool off = false;
    for (int a = 0; a < 3; ++a) {
      // (the fraction of a cell past the cell's lower face: 0.5 on a site)
      auto fraction = [&](std::size_t n) {
        const double u = ((*c[a])[n] + offset[a] - cfg_.lo[a]) / cfg_.dx;
        return u - std::floor(u);
      };
      const double f0 = fraction(0);
      for (std::size_t n = 1; n < d.size(); ++n) {
        const double gap = std::abs(fraction(n) - f0);
        if (std::min(gap, 1.0 - gap) > 0.01) return "";
      }
      double s = 0.5 - f0;  // in (-0.5, 0.5]
      if (std::abs(std::abs(s) - 0.5) < 0.01) s = 0.5;  // (a corner lattice: shift it up by dx/2)
      if (std::abs(s) > 0.01) off = true;
      shift[a] = offset[a] + s * cfg_.dx;
    }
    if (!off) return "";
    // (6 digits, and as many more as an offset of many dx needs to show a shift of dx/2: an
    // offset of -1000 m at dx = 0.2 mm is -999.9999 m)
    const double largest = std::max({std::abs(shift[0]), std::abs(shift[1]), std::abs(shift[2])});
    const int digits = 6 + int(std::ceil(std::log10(std::max(1.0, largest / cfg_.dx))));
    return fmt::format(": all {} of them sit the same distance off the sites, and offset = [{:.{}g}, {:.{}g}, {:.{}g}] "
                       "puts them on the sites",
                       d.size(), shift[0], digits, shift[1], digits, shift[2], digits);
  }

  // Capacity for n particles in the per-particle arrays the builder fills.
  void reserve(std::size_t n) {
    auto r = [n](auto&... v) { (v.reserve(n), ...); };
    r(p_.x, p_.y, p_.z, p_.vx, p_.vy, p_.vz, p_.ax, p_.ay, p_.az, p_.rho, p_.kind, p_.material,
      p_.id, p_.p, p_.vbx, p_.vby, p_.vbz, p_.proximity_ratio);
  }

  struct Shapes {
    std::unique_ptr<BodyShape> lattice;
    std::unique_ptr<FractureShape> fracture;
    std::unique_ptr<ParticleFileData> file;
  };

  const CaseConfig& cfg_;
  Particles& p_;
  const BodyFilter* keep_;
  std::uint64_t next_id_;  // the id of the next particle made
  Lattice lat_;
  SiteOwners owners_;
  std::vector<std::string> file_notes_;  // (one line per file body built: what its types became)
  std::string file_shift_hint_;  // (uniform_shift_hint of the file body being added: the duplicate-cell message ends with it)
  std::vector<Shapes> shapes_;
};
}  // namespace

bool inside_body(const BodySpec& b, Vec3 r, double dx) { return BodyShape(b, dx).contains(r); }

void build_bodies(const CaseConfig& cfg, Particles& p, std::vector<std::size_t>* body_end,
                  const BodyFilter* keep) {
  Builder builder(cfg, p, keep);
  builder.prepare();
  if (body_end) body_end->clear();
  for (std::uint32_t bi = 0; bi < cfg.bodies.size(); ++bi) {
    const BodySpec& b = cfg.bodies[bi];
    const std::size_t added = builder.add_body(bi);  // (made, whether kept or not)
    if (body_end) body_end->push_back(p.n_local);
    if (added == 0)
      throw CaseError(fmt::format("{}:{}: body '{}' contains no free lattice site (dx = {}): "
                                  "it is smaller than the spacing, outside the domain, or "
                                  "entirely covered by earlier bodies",
                                  cfg.file, b.source_line, b.name, cfg.dx));
  }
}

std::vector<std::string> describe_file_bodies(const CaseConfig& cfg) {
  bool any = false;
  for (const BodySpec& b : cfg.bodies) any = any || b.shape == "file";
  if (!any) return {};
  const BodyFilter none_kept{[](Kind, std::uint16_t, const Vec3&) { return false; }, 0, /*warn=*/false};
  Particles none;
  Builder builder(cfg, none, &none_kept);
  builder.prepare();
  for (std::uint32_t bi = 0; bi < cfg.bodies.size(); ++bi) builder.add_body(bi);
  return builder.file_notes();
}

void visit_bodies(const CaseConfig& cfg,
                  const std::function<void(Kind, std::uint16_t material, const Vec3&)>& visit) {
  const BodyFilter probe{[&visit](Kind k, std::uint16_t material, const Vec3& r) {
                           visit(k, material, r);
                           return false;
                         },
                         0, /*warn=*/false};
  Particles none;
  build_bodies(cfg, none, nullptr, &probe);
}

}  // namespace pfsph

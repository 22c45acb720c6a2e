#include "io/vtk.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string_view>

#include <cmath>
#include <fmt/format.h>

#include "io/atomic_file.hpp"

namespace pfsph {
namespace {

// The binary blocks are raw memory; both writer and reader assume a little-endian host.
static_assert(std::endian::native == std::endian::little, "VTK/IO code assumes little-endian");

std::string xml_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string xml_unescape(std::string_view s) {
  static const std::pair<std::string_view, char> ents[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    bool hit = false;
    if (s[i] == '&')
      for (auto [e, c] : ents)
        if (s.substr(i, e.size()) == e) {
          out += c;
          i += e.size();
          hit = true;
          break;
        }
    if (!hit) out += s[i++];
  }
  return out;
}

// --- a tiny tag scanner: enough for the files we write ourselves ---
struct Tag {
  std::string name;                          // element name, "/Name" for a closing tag
  std::map<std::string, std::string> attrs;  // unescaped attribute values
};

// Calls f(tag) for every tag in `xml` (declarations and comments skipped).
template <class F>
void for_each_tag(std::string_view xml, F&& f) {
  std::size_t pos = 0;
  while ((pos = xml.find('<', pos)) != std::string_view::npos) {
    std::size_t end = xml.find('>', pos);
    if (end == std::string_view::npos) throw std::runtime_error("unterminated XML tag");
    std::string_view body = xml.substr(pos + 1, end - pos - 1);
    pos = end + 1;
    if (body.empty() || body[0] == '?' || body[0] == '!') continue;
    if (body.back() == '/') body.remove_suffix(1);
    Tag t;
    std::size_t i = body.find_first_of(" \t\r\n");
    t.name = std::string(body.substr(0, i));
    while (i != std::string_view::npos && i < body.size()) {
      std::size_t eq = body.find('=', i);
      if (eq == std::string_view::npos) break;
      std::size_t k0 = body.find_first_not_of(" \t\r\n", i);
      std::size_t q0 = body.find('"', eq);
      std::size_t q1 = q0 == std::string_view::npos ? q0 : body.find('"', q0 + 1);
      if (q1 == std::string_view::npos) throw std::runtime_error("malformed attribute in <" + t.name + ">");
      std::string_view key = body.substr(k0, eq - k0);
      while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.remove_suffix(1);
      t.attrs[std::string(key)] = xml_unescape(body.substr(q0 + 1, q1 - q0 - 1));
      i = q1 + 1;
    }
    f(t);
  }
}

const std::string& need(const Tag& t, const std::string& key) {
  auto it = t.attrs.find(key);
  if (it == t.attrs.end()) throw std::runtime_error("<" + t.name + "> lacks attribute " + key);
  return it->second;
}

template <class T>
T parse_num(const std::string& s, const char* what) {
  T v{};
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size())
    throw std::runtime_error(std::string("bad ") + what + " '" + s + "'");
  return v;
}

// --- writer: the header XML first (every array's offset follows from the count), then the
// appended blocks, each a UInt64 byte count and the parts of every rank in rank order ---
struct ArraySpec {
  const char* vtk_type;
  std::string name;
  int comps;
  std::size_t elem_bytes;  // bytes per component
};

std::string data_array_xml(const ArraySpec& a, std::uint64_t offset, const char* indent,
                           bool tuples_attr = false) {
  return fmt::format("{}<DataArray type=\"{}\" Name=\"{}\" {}=\"{}\" format=\"appended\" "
                     "offset=\"{}\"/>\n",
                     indent, a.vtk_type, xml_escape(a.name),
                     tuples_attr ? "NumberOfTuples" : "NumberOfComponents", a.comps, offset);
}

template <class T>
std::string_view bytes_of(const std::vector<T>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T)};
}

std::string block_header(std::uint64_t nbytes) {  // header_type="UInt64"
  return std::string(reinterpret_cast<const char*>(&nbytes), sizeof nbytes);
}

// The point arrays of a snapshot, in file order (PointData, then Points), with `extra`'s
// fields (Float32) after the fixed ones; and the cells' arrays after them.
std::vector<ArraySpec> point_arrays(const std::vector<SnapshotField>& extra) {
  std::vector<ArraySpec> arrays = {{"UInt8", "type", 1, 1},       {"UInt64", "id", 1, 8},
                                   {"UInt16", "material", 1, 2},  {"Float32", "velocity", 3, 4},
                                   {"Float32", "density", 1, 4},  {"Float32", "pressure", 1, 4},
                                   {"Float32", "proximity_ratio", 1, 4}};
  for (const SnapshotField& f : extra) arrays.push_back({"Float32", f.name, f.components, 4});
  arrays.push_back({"Float64", "Points", 3, 8});
  return arrays;
}
const ArraySpec kCellArrays[] = {{"Int64", "connectivity", 1, 8}, {"Int64", "offsets", 1, 8}, {"UInt8", "types", 1, 1}};

void check_size(std::size_t have, std::size_t need_n, const char* name) {
  if (have < need_n)
    throw std::runtime_error(fmt::format("write_vtu: Particles::{} has {} entries, need {}", name,
                                         have, need_n));
}

}  // namespace

void write_vtu(const std::string& path, const Particles& p, double time, std::uint64_t step,
               const std::vector<SnapshotField>& extra, const SolidSelection& solids,
               const Communicator& comm, const std::vector<SnapshotLabel>& labels) {
  const std::size_t nl = p.n_local;
  for (const SnapshotLabel& l : labels) {
    const bool plain = !l.name.empty() && std::all_of(l.name.begin(), l.name.end(), [](char c) {
      return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    });
    if (!plain || l.name == "TIME" || l.name == "STEP" || l.text.find('\0') != std::string::npos)
      throw std::runtime_error("write_vtu: bad label '" + l.name + "'");
  }
  check_size(p.x.size(), nl, "x");
  check_size(p.y.size(), nl, "y");
  check_size(p.z.size(), nl, "z");
  check_size(p.vx.size(), nl, "vx");
  check_size(p.vy.size(), nl, "vy");
  check_size(p.vz.size(), nl, "vz");
  check_size(p.rho.size(), nl, "rho");
  check_size(p.p.size(), nl, "p");
  check_size(p.kind.size(), nl, "kind");
  check_size(p.material.size(), nl, "material");
  check_size(p.id.size(), nl, "id");
  check_size(p.proximity_ratio.size(), nl, "proximity_ratio");
  static const char* builtin[] = {"type", "id", "material", "velocity", "density", "pressure",
                                  "proximity_ratio"};
  for (const SnapshotField& f : extra) {
    if (std::find(std::begin(builtin), std::end(builtin), f.name) != std::end(builtin) ||
        f.name.empty() || f.components < 1)
      throw std::runtime_error("write_vtu: bad extra field name/components '" + f.name + "'");
    if (f.values.size() != nl * static_cast<std::size_t>(f.components))
      throw std::runtime_error(fmt::format("write_vtu: extra field '{}' has {} values, need {}",
                                           f.name, f.values.size(), nl * std::size_t(f.components)));
  }

  // The local particles written: every fluid one, the solids `solids` keeps.
  auto written = [&](std::size_t i) { return p.kind[i] == Kind::fluid || solids.keeps(p.material[i]); };
  std::size_t n_mine = 0;
  for (std::size_t i = 0; i < nl; ++i) n_mine += written(i) ? 1 : 0;
  const std::uint64_t n = comm.sum(std::uint64_t(n_mine));  // points in the file (all ranks)

  // The point arrays every rank contributes, in file order: PointData, then Points.
  const std::vector<ArraySpec> arrays = point_arrays(extra);
  const auto& cells = kCellArrays;

  // This rank's part of point array k, made piece by piece (kPiecePoints points at a time,
  // from particle `next` on): writing a snapshot holds one piece of an array, not the array
  // (the positions' 24 bytes a particle: 400 MB for the 17 million of Chapter 5's fracture).
  constexpr std::size_t kPiecePoints = std::size_t(1) << 16;
  std::size_t next = 0;
  auto piece = [&](std::size_t k, std::string& out) {
    // values(i, c) gives component c of particle i, of type T; `comps` components a point.
    auto fill = [&](auto values, int comps) {
      using T = decltype(values(std::size_t{0}, 0));
      const std::size_t c = std::size_t(comps);
      out.resize(kPiecePoints * c * sizeof(T));
      std::size_t j = 0;
      for (; next < nl && j < kPiecePoints; ++next) {
        if (!written(next)) continue;
        for (std::size_t q = 0; q < c; ++q) {
          const T v = values(next, int(q));
          std::memcpy(out.data() + (j * c + q) * sizeof(T), &v, sizeof(T));
        }
        ++j;
      }
      out.resize(j * c * sizeof(T));
    };
    auto pick = [&](auto f) { fill([&](std::size_t i, int) { return f(i); }, 1); };
    switch (k) {
      case 0: return pick([&](std::size_t i) { return static_cast<std::uint8_t>(p.kind[i]); });
      case 1: return pick([&](std::size_t i) { return p.id[i]; });
      case 2: return pick([&](std::size_t i) { return p.material[i]; });
      case 3:
        return fill([&](std::size_t i, int q) { return static_cast<float>(q == 0 ? p.vx[i] : q == 1 ? p.vy[i] : p.vz[i]); },
                    3);
      case 4: return pick([&](std::size_t i) { return static_cast<float>(p.rho[i]); });
      case 5: return pick([&](std::size_t i) { return static_cast<float>(p.p[i]); });
      case 6: return pick([&](std::size_t i) { return p.proximity_ratio[i]; });
      default: break;
    }
    if (k < 7 + extra.size()) {
      const SnapshotField& f = extra[k - 7];
      const std::size_t c = static_cast<std::size_t>(f.components);
      return fill([&](std::size_t i, int q) { return f.values[i * c + std::size_t(q)]; }, f.components);
    }
    fill([&](std::size_t i, int q) { return q == 0 ? p.x[i] : q == 1 ? p.y[i] : p.z[i]; }, 3);
  };

  std::optional<AtomicFileWriter> file;
  if (comm.root()) {
    // The header: every block's offset from the counts alone.
    std::uint64_t offset = 0;
    auto next = [&offset](std::uint64_t nbytes) {
      const std::uint64_t at = offset;
      offset += 8 + nbytes;
      return at;
    };
    std::string xml =
        "<?xml version=\"1.0\"?>\n"
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\">\n"
        "  <UnstructuredGrid>\n"
        "    <FieldData>\n";
    xml += data_array_xml({"Float64", "TIME", 1, 8}, next(8), "      ", true);
    xml += data_array_xml({"UInt64", "STEP", 1, 8}, next(8), "      ", true);
    // (a VTK String array's binary form: each value's bytes and a NUL)
    for (const SnapshotLabel& l : labels)
      xml += data_array_xml({"String", l.name, 1, 1}, next(l.text.size() + 1), "      ", true);
    xml += "    </FieldData>\n";
    xml += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", n, n);
    xml += "      <PointData Scalars=\"density\" Vectors=\"velocity\">\n";
    for (std::size_t k = 0; k + 1 < arrays.size(); ++k)
      xml += data_array_xml(arrays[k], next(n * std::uint64_t(arrays[k].comps) * arrays[k].elem_bytes), "        ");
    xml += "      </PointData>\n      <Points>\n";
    xml += data_array_xml(arrays.back(), next(n * 3 * 8), "        ");
    xml += "      </Points>\n      <Cells>\n";
    for (const ArraySpec& c : cells) xml += data_array_xml(c, next(n * c.elem_bytes), "        ");
    xml += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n"
           "  <AppendedData encoding=\"raw\">\n   _";
    file.emplace(path);
    file->append(xml);
    file->append(block_header(8));
    file->append(std::string_view(reinterpret_cast<const char*>(&time), 8));
    file->append(block_header(8));
    file->append(std::string_view(reinterpret_cast<const char*>(&step), 8));
    for (const SnapshotLabel& l : labels) {
      file->append(block_header(l.text.size() + 1));
      file->append(l.text);
      file->append(std::string_view("\0", 1));
    }
  }
  for (std::size_t k = 0; k < arrays.size(); ++k) {
    if (file) file->append(block_header(n * std::uint64_t(arrays[k].comps) * arrays[k].elem_bytes));
    next = 0;
    comm.gather_pieces(std::uint64_t(n_mine) * std::uint64_t(arrays[k].comps) * arrays[k].elem_bytes,
                       [&](std::string& out) { piece(k, out); }, [&file](std::string_view b) { file->append(b); });
  }
  if (!file) return;
  // One VTK_VERTEX (type 1) per point: connectivity i, end offset i+1 (made here, in chunks).
  constexpr std::uint64_t kChunk = 1u << 20;
  for (int c = 0; c < 3; ++c) {
    file->append(block_header(n * cells[c].elem_bytes));
    for (std::uint64_t k0 = 0; k0 < n; k0 += kChunk) {
      const std::uint64_t k1 = std::min(n, k0 + kChunk);
      if (c == 2) {
        file->append(std::string(std::size_t(k1 - k0), '\1'));
        continue;
      }
      std::vector<std::int64_t> v(std::size_t(k1 - k0));
      for (std::uint64_t k = k0; k < k1; ++k) v[std::size_t(k - k0)] = std::int64_t(k + (c == 1 ? 1 : 0));
      file->append(bytes_of(v));
    }
  }
  file->append("\n  </AppendedData>\n</VTKFile>\n");
  file->commit();
}

PvdCollection::PvdCollection(std::string pvd_path) : path_(std::move(pvd_path)) {}

void PvdCollection::add(double time, const std::string& relative_vtu_file) {
  std::erase_if(entries_, [&](const auto& e) { return e.second == relative_vtu_file; });
  entries_.emplace_back(time, relative_vtu_file);
  write();
}

void PvdCollection::truncate_after(double time) {
  std::erase_if(entries_, [&](const auto& e) { return e.first > time; });
}

void PvdCollection::write() const {
  std::string s = "<?xml version=\"1.0\"?>\n"
                  "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                  "  <Collection>\n";
  // "{}" is the shortest representation that reads back to the same double.
  for (const auto& [t, f] : entries_)
    s += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", t,
                     xml_escape(f));
  s += "  </Collection>\n</VTKFile>\n";
  write_file_atomic(path_, s);
}

PvdCollection PvdCollection::load(const std::string& pvd_path) {
  const std::string text = read_file(pvd_path);
  PvdCollection c(pvd_path);
  try {
    bool collection = false;
    for_each_tag(text, [&](const Tag& t) {
      if (t.name == "VTKFile") collection = need(t, "type") == "Collection";
      if (t.name == "DataSet")
        c.entries_.emplace_back(parse_num<double>(need(t, "timestep"), "timestep"), need(t, "file"));
    });
    if (!collection) throw std::runtime_error("not a VTKFile of type Collection");
    // (a file cut short, or a line lost, may end before its closing tags: entries missing)
    const std::size_t end = text.rfind("</Collection>");
    if (end == std::string::npos || text.find("</VTKFile>", end) == std::string::npos)
      throw std::runtime_error("it ends before </Collection></VTKFile>: cut short or damaged");
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot parse '" + pvd_path + "': " + e.what());
  }
  return c;
}

// ---------------------------------------------------------------- read_vtu

namespace {

Snapshot parse_vtu(const std::string& file) {
  const std::size_t app = file.find("<AppendedData");
  if (file.rfind("<?xml", 0) != 0 || app == std::string::npos)
    throw std::runtime_error("not a pfsph VTU file (no XML header or AppendedData)");
  const std::size_t gt = file.find('>', app);
  const std::size_t us = gt == std::string::npos ? gt : file.find('_', gt);
  if (us == std::string::npos) throw std::runtime_error("AppendedData has no '_' marker");
  const std::size_t data0 = us + 1;
  std::string_view header(file.data(), gt + 1);  // binary data must not reach the tag scanner

  // The bytes of an appended block, as many as its count says.
  auto raw_block = [&](const Tag& t) -> std::string_view {
    if (need(t, "format") != "appended") throw std::runtime_error("array " + need(t, "Name") + " is not appended");
    const std::uint64_t at = parse_num<std::uint64_t>(need(t, "offset"), "offset");
    std::uint64_t len = 0;
    if (at > file.size() || data0 + at + sizeof len > file.size())
      throw std::runtime_error("file truncated (array " + need(t, "Name") + ")");
    const std::size_t off = data0 + std::size_t(at);
    std::memcpy(&len, file.data() + off, sizeof len);
    if (len > file.size() - off - sizeof len) throw std::runtime_error("file truncated (array " + need(t, "Name") + ")");
    return {file.data() + off + sizeof len, std::size_t(len)};
  };
  // Returns the raw bytes of an appended block, checking the size we expect.
  auto block = [&](const Tag& t, std::size_t nbytes) -> const char* {
    const std::string_view b = raw_block(t);
    if (b.size() != nbytes)
      throw std::runtime_error(fmt::format("array {} holds {} bytes, expected {}", need(t, "Name"), b.size(), nbytes));
    return b.data();
  };
  auto copy = [&](const Tag& t, auto& vec, std::size_t count) {
    const char* src = block(t, count * sizeof(vec[0]));  // (checked before any allocation)
    vec.resize(count);
    if (count) std::memcpy(vec.data(), src, count * sizeof(vec[0]));
  };

  Snapshot s;
  std::string section;
  std::size_t n = 0;
  int pieces = 0;
  bool grid = false, have_points = false;
  for_each_tag(header, [&](const Tag& t) {
    if (t.name == "VTKFile") {
      if (need(t, "type") != "UnstructuredGrid") throw std::runtime_error("VTKFile type is not UnstructuredGrid");
      if (need(t, "header_type") != "UInt64") throw std::runtime_error("header_type is not UInt64");
      if (need(t, "byte_order") != "LittleEndian") throw std::runtime_error("byte_order is not LittleEndian");
      // (a compressed file's blocks are not the raw arrays pfsph writes: read as raw, nonsense)
      if (const auto it = t.attrs.find("compressor"); it != t.attrs.end())
        throw std::runtime_error("compressed (compressor=\"" + it->second +
                                 "\"): pfsph reads the uncompressed snapshots it writes; save it uncompressed");
      grid = true;
    } else if (t.name == "AppendedData") {
      if (need(t, "encoding") != "raw") throw std::runtime_error("AppendedData encoding is not raw");
    } else if (t.name == "Piece") {
      if (++pieces > 1) throw std::runtime_error("more than one Piece");
      n = parse_num<std::size_t>(need(t, "NumberOfPoints"), "NumberOfPoints");
      // (each point's position alone takes 24 bytes of the file)
      if (n > file.size() / 24)
        throw std::runtime_error(fmt::format("NumberOfPoints = {} is more than the file's {} bytes hold", n, file.size()));
    } else if (t.name == "FieldData" || t.name == "PointData" || t.name == "Points" || t.name == "Cells") {
      section = t.name;
    } else if (!t.name.empty() && t.name[0] == '/') {
      if (t.name.substr(1) == section) section.clear();
    } else if (t.name == "DataArray") {
      const std::string& name = need(t, "Name");
      const std::string& type = need(t, "type");
      if (section == "Cells") {
        // Not returned (always one vertex per point), but checked so truncation is caught.
        block(t, n * (type == "UInt8" ? 1 : 8));
      } else if (section == "FieldData") {
        if (name == "TIME" && type == "Float64") {
          std::memcpy(&s.time, block(t, 8), 8);
          if (!std::isfinite(s.time)) throw std::runtime_error(fmt::format("TIME is {}, not a finite time", s.time));
          s.has_time = true;
        }
        if (name == "STEP" && type == "UInt64") std::memcpy(&s.step, block(t, 8), 8);
        if (type == "String") {  // (its first value: the bytes up to the first NUL)
          const std::string_view b = raw_block(t);
          s.labels[name] = std::string(b.substr(0, b.find('\0')));
        }
      } else if (section == "Points") {
        if (type != "Float64") throw std::runtime_error("Points are not Float64");
        std::vector<double> xyz;
        copy(t, xyz, 3 * n);
        s.position.resize(n);
        std::size_t bad = 0;
        for (std::size_t i = 0; i < n; ++i) {
          s.position[i] = {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
          bad += !(std::isfinite(xyz[3 * i]) && std::isfinite(xyz[3 * i + 1]) && std::isfinite(xyz[3 * i + 2]));
        }
        // (no measurement means anything then; a run's own snapshots never hold such points,
        // its unstable_state.vtu may)
        if (bad)
          throw std::runtime_error(fmt::format("{} of its {} points have a non-finite position (NaN or "
                                               "Inf): the state of a run that became unstable?", bad, n));
        have_points = true;
      } else if (section == "PointData") {
        const int comps = t.attrs.count("NumberOfComponents")
                              ? parse_num<int>(need(t, "NumberOfComponents"), "NumberOfComponents")
                              : 1;
        if (comps < 1) throw std::runtime_error("bad NumberOfComponents for " + name);
        const std::size_t count = n * static_cast<std::size_t>(comps);
        // (the integer arrays hold one value per particle: another count would misalign them)
        if ((name == "type" || name == "id" || name == "material") && comps != 1)
          throw std::runtime_error(fmt::format("array '{}' has {} components: expected 1 (one value per particle)",
                                               name, comps));
        if (name == "type" && type == "UInt8") {
          copy(t, s.type, count);
          // (any other byte would be read as a solid: a snapshot's fluid turned into walls)
          for (std::size_t i = 0; i < s.type.size(); ++i)
            if (s.type[i] > 1)
              throw std::runtime_error(fmt::format("array 'type' holds {} at particle {}: expected 0 (fluid) or 1 "
                                                   "(solid)",
                                                   int(s.type[i]), comps == 1 ? i : i / std::size_t(comps)));
        } else if (name == "id" && (type == "UInt64" || type == "Int64")) {
          copy(t, s.id, count);
        } else if (name == "material" && type == "UInt16") {
          copy(t, s.material, count);
        } else if (type == "Float32") {
          SnapshotField f{name, comps, {}};
          copy(t, f.values, count);
          s.fields[name] = std::move(f);
        } else {
          throw std::runtime_error("unsupported point array " + name + " of type " + type);
        }
      }
    }
  });
  const std::size_t last = file.find_last_not_of(" \t\r\n");
  if (last == std::string::npos || !std::string_view(file.data(), last + 1).ends_with("</VTKFile>"))
    throw std::runtime_error("file truncated (no closing </VTKFile>)");
  if (!grid || pieces != 1 || !have_points)
    throw std::runtime_error("not a pfsph VTU file (missing UnstructuredGrid, Piece or Points)");
  return s;
}

}  // namespace

Snapshot read_vtu(const std::string& path) {
  const std::string file = read_file(path);
  try {
    return parse_vtu(file);
  } catch (const std::exception& e) {
    throw std::runtime_error("read_vtu '" + path + "': " + e.what());
  }
}

Particles particles_of(const Snapshot& s) {
  Particles p;
  const std::size_t n = s.position.size();
  const auto v = s.fields.find("velocity");
  const bool has_v = v != s.fields.end() && v->second.components == 3 && v->second.values.size() == 3 * n;
  const bool has_id = s.id.size() == n;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t mat = s.material.size() == n ? s.material[i] : 0;
    const float* u = has_v ? &v->second.values[3 * i] : nullptr;
    p.add(s.type.at(i) == 0 ? Kind::fluid : Kind::solid, s.position[i].x, s.position[i].y, s.position[i].z, mat,
          u ? u[0] : 0.0, u ? u[1] : 0.0, u ? u[2] : 0.0);
    if (has_id) p.id[i] = s.id[i];
  }
  return p;
}

std::uint64_t snapshot_file_bytes(std::uint64_t points, const std::vector<SnapshotField>& extra) {
  std::uint64_t per_point = 0, blocks = 2;  // (blocks: TIME and STEP, 8 bytes each)
  for (const ArraySpec& a : point_arrays(extra)) per_point += std::uint64_t(a.comps) * a.elem_bytes, ++blocks;
  for (const ArraySpec& a : kCellArrays) per_point += std::uint64_t(a.comps) * a.elem_bytes, ++blocks;
  constexpr std::uint64_t kXmlBytes = 4096;  // (the header: about 2 KB with the water fields)
  return kXmlBytes + blocks * 8 + 16 + points * per_point;
}

}  // namespace pfsph

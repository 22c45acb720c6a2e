#include "io/particle_files.hpp"

#include "io/atomic_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string_view>
#include <unordered_map>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "io/case_file.hpp"

namespace pfsph {
namespace {

using std::string;
using std::string_view;

string lower(string_view s) {
  string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

string_view trim(string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Whitespace-separated tokens of s (into a reused vector).
void split_ws(string_view s, std::vector<string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\r') ++j;
    out.push_back(s.substr(i, j - i));
    i = j;
  }
}

bool parse_double(string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}

bool parse_int(string_view s, std::int64_t& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool starts_numeric(string_view s) {
  return !s.empty() && (std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-' ||
                        s[0] == '+' || s[0] == '.');
}

// A compressed particle file (LAMMPS read_data takes .gz, and write_data's files are often
// kept compressed), said with the command that decompresses it.
string compressed_file_message(const string& path, const char* tool) {
  return fmt::format("{}: compressed with {}: particle files are read as text; decompress it first ({} -dk {}) and "
                     "read the file that gives",
                     path, tool, tool, path);
}

// Line-by-line reader that knows the file and line for messages.
class LineReader {
 public:
  // (the file's type checked before it is opened: the open of a FIFO waits for a writer)
  explicit LineReader(const string& path) : path_(path) {
    string why = unreadable_file_reason(path);
    if (why == std::strerror(ENOENT)) why = "no such file";
    if (why.empty()) {
      in_.open(path, std::ios::binary);
      if (!in_) why = "it cannot be read (permissions?)";
    }
    if (!why.empty()) throw CaseError(fmt::format("{}: cannot open the particle file: {}", path, why));
    // (read as text, a compressed file fails on its first line with a message about the format)
    char magic[10] = {};
    in_.read(magic, sizeof magic);
    const std::string_view head(magic, std::size_t(in_.gcount()));
    in_.clear();
    in_.seekg(0);
    if (const char* tool = compressed_by(head))
      throw CaseError(compressed_file_message(path, tool));
  }
  // The compressor whose magic bytes start a file ("gzip", ...), or nullptr.
  static const char* compressed_by(std::string_view head) {
    if (head.starts_with("\x1f\x8b")) return "gzip";
    // (bzip2: "BZh", the block size '1'-'9', then a block's magic or the stream end's; "BZh"
    // alone also begins a LAMMPS title line, which is free text)
    if (head.size() >= 10 && head.starts_with("BZh") && head[3] >= '1' && head[3] <= '9' &&
        (head.substr(4) == "1AY&SY" || head.substr(4) == "\x17\x72\x45\x38\x50\x90"))
      return "bzip2";
    if (head.starts_with("\xfd" "7zXZ")) return "xz";
    if (head.starts_with("\x28\xb5\x2f\xfd")) return "zstd";
    return nullptr;
  }
  bool next(string& s) {
    if (!std::getline(in_, s)) return false;
    ++line_;
    // (a UTF-8 byte order mark, which some editors and spreadsheets write, is no text)
    if (line_ == 1 && s.starts_with("\xEF\xBB\xBF")) s.erase(0, 3);
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return true;
  }
  std::uint32_t line() const { return line_; }
  // How many particles a count in the file may reserve room for: no particle line is
  // shorter than 8 bytes, so a count beyond the file's size is not reserved (the reading
  // then fails on the missing lines, not on memory).
  std::size_t reservable(std::int64_t count) const {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(path_, ec);
    return std::size_t(std::min<std::uint64_t>(std::uint64_t(count), ec ? 0 : bytes / 8));
  }
  [[noreturn]] void fail(const string& msg) const {
    throw CaseError(fmt::format("{}:{}: {}", path_, line_, msg));
  }
  [[noreturn]] void fail_at(std::uint32_t line, const string& msg) const {
    throw CaseError(fmt::format("{}:{}: {}", path_, line, msg));
  }
  const string& path() const { return path_; }

 private:
  string path_;
  std::ifstream in_;
  std::uint32_t line_ = 0;
};

// (control characters, such as the CRs of a file with old Mac line ends, shown as ?: the
// terminal would act on them)
string token_text(string_view s) {
  string r = "'";  // (appended: GCC 12 warns falsely, -Wrestrict, of "'" + string)
  r += shown_text(s.substr(0, 60));
  r += s.size() > 60 ? "...'" : "'";
  return r;
}

// Index of `label` in d.labels, adding it when new.
std::uint32_t label_index(ParticleFileData& d, std::unordered_map<string, std::uint32_t>& index,
                          string_view label) {
  auto [it, fresh] = index.try_emplace(string(label), std::uint32_t(d.labels.size()));
  if (fresh) {
    d.labels.emplace_back(label);
    d.names.emplace_back(label);
  }
  return it->second;
}

// ------------------------------------------------------------------------------ LAMMPS

struct AtomStyle {
  const char* name;
  int type_col, x_col, ncols;  // 0-based columns; ncols without image flags
};
// (meso: the SPH package's style before LAMMPS renamed it sph (PR #1788), with the same
// columns 'id type rho e cv x y z'; the thesis's LAMMPS (fix_meso, fix_meso_stationary) and
// its write_data name it so)
constexpr AtomStyle kStyles[] = {
    {"atomic", 1, 2, 5},    {"charge", 1, 3, 6},    {"bond", 2, 3, 6},  {"angle", 2, 3, 6},
    {"molecular", 2, 3, 6}, {"full", 2, 4, 7},      {"sph", 1, 5, 8},   {"meso", 1, 5, 8},
};

string style_list() {
  string s;
  for (const auto& st : kStyles) s += (s.empty() ? "" : ", ") + string(st.name);
  return s;
}

// Sections whose lines are skipped (known to LAMMPS, no particle data for us).
bool is_section_name(string_view s) {
  static const char* names[] = {
      "Atoms", "Velocities", "Masses", "Atom Type Labels", "Bonds", "Angles", "Dihedrals",
      "Impropers", "Ellipsoids", "Lines", "Triangles", "Bodies", "Pair Coeffs", "PairIJ Coeffs",
      "Bond Coeffs", "Angle Coeffs", "Dihedral Coeffs", "Improper Coeffs", "BondBond Coeffs",
      "BondAngle Coeffs", "MiddleBondTorsion Coeffs", "EndBondTorsion Coeffs",
      "AngleTorsion Coeffs", "AngleAngleTorsion Coeffs", "BondBond13 Coeffs",
      "AngleAngle Coeffs", "Bond Type Labels", "Angle Type Labels", "Dihedral Type Labels",
      "Improper Type Labels"};
  for (const char* n : names)
    if (s == n) return true;
  return false;
}

ParticleFileData read_lammps(const string& path, std::array<bool, 3> periodic) {
  ParticleFileData d;
  d.path = path;
  d.format = "lammps";
  LineReader in(path);
  string s;
  std::vector<string_view> tok;
  if (!in.next(s)) in.fail("empty file: expected a LAMMPS data file (title line, header, sections)");
  d.comment = string(trim(s));

  std::int64_t n_atoms = -1, n_types = -1;
  std::uint32_t atoms_line = 0, types_line = 0;
  bool have_box[3] = {false, false, false};
  const char* axis_kw[3][2] = {{"xlo", "xhi"}, {"ylo", "yhi"}, {"zlo", "zhi"}};

  // Header: "<numbers> <keywords>" lines up to the first section name.
  string section, hint;
  for (;;) {
    if (!in.next(s)) break;
    string_view body = s;
    const auto hash = body.find('#');
    if (hash != string_view::npos) body = body.substr(0, hash);
    body = trim(body);
    if (body.empty()) continue;
    // (a header line whose numbers are "nan" or "inf", as a program that lost its box
    // writes: said as such, not as an unknown section)
    auto non_finite_word = [](string_view w) {
      if (!w.empty() && (w.front() == '+' || w.front() == '-')) w.remove_prefix(1);
      const string l = lower(w);
      return l == "nan" || l == "inf" || l == "infinity";
    };
    if (!starts_numeric(body) && non_finite_word(body.substr(0, body.find_first_of(" \t")))) {
      split_ws(body, tok);
      in.fail(fmt::format("expected finite numbers in the header line, got {}{}", token_text(body),
                          tok.size() == 4 && tok[2].size() == 3 && tok[2][1] == 'l' && tok[2][2] == 'o'
                              ? fmt::format(" (the box's bounds lo < hi before {} {})", tok[2], tok[3])
                              : string()));
    }
    if (!starts_numeric(body)) {
      section = string(body);
      if (hash != string_view::npos) hint = string(trim(string_view(s).substr(hash + 1)));
      break;
    }
    split_ws(body, tok);
    if (tok.size() >= 2 && tok.back() == "atoms" && tok.size() == 2) {
      if (!parse_int(tok[0], n_atoms) || n_atoms < 0)
        in.fail(fmt::format("expected a non-negative atom count, got {}", token_text(tok[0])));
      atoms_line = in.line();
    } else if (tok.size() == 3 && tok[1] == "atom" && tok[2] == "types") {
      if (!parse_int(tok[0], n_types) || n_types < 1)
        in.fail(fmt::format("expected a positive number of atom types, got {}", token_text(tok[0])));
      if (n_types > 65535)
        in.fail(fmt::format("{} atom types: at most 65535 are supported", n_types));
      types_line = in.line();
    } else if (tok.size() == 4 && tok[2].size() == 3 && tok[2][1] == 'l' && tok[2][2] == 'o') {
      int a = -1;
      for (int k = 0; k < 3; ++k)
        if (tok[2] == axis_kw[k][0] && tok[3] == axis_kw[k][1]) a = k;
      if (a < 0) in.fail("expected '<lo> <hi> xlo xhi' (or ylo yhi, zlo zhi)");
      double lo, hi;
      if (!parse_double(tok[0], lo) || !parse_double(tok[1], hi) || !(hi > lo))
        in.fail(fmt::format("expected two finite numbers lo < hi before {} {}, got {} {}", axis_kw[a][0],
                            axis_kw[a][1], token_text(tok[0]), token_text(tok[1])));
      d.box_lo[a] = lo;
      d.box_hi[a] = hi;
      have_box[a] = true;
    } else if ((tok.size() == 4 && (tok[3] == "avec" || tok[3] == "bvec" || tok[3] == "cvec")) ||
               (tok.size() == 5 && tok[3] == "abc" && tok[4] == "origin")) {
      // (LAMMPS's general triclinic box: positions in a rotated, skewed frame; read as an
      // axis-aligned box they would land elsewhere, silently)
      in.fail(fmt::format("a general triclinic box (header line '... {}') is not supported: the "
                          "domain is an axis-aligned box; write the file with an orthogonal box "
                          "(xlo xhi, ylo yhi, zlo zhi)",
                          tok.size() == 4 ? string(tok[3]) : string("abc origin")));
    } else if (tok.size() == 6 && tok[3] == "xy" && tok[4] == "xz" && tok[5] == "yz") {
      double t[3];
      for (int k = 0; k < 3; ++k)
        if (!parse_double(tok[k], t[k])) in.fail("expected three tilt factors before xy xz yz");
      if (t[0] != 0 || t[1] != 0 || t[2] != 0)
        in.fail("a triclinic box (non-zero xy xz yz tilt) is not supported: the domain is an "
                "axis-aligned box");
    }
    // Other header lines (bonds, bond types, extra ... per atom, ellipsoids, ...) carry
    // nothing for particles and are accepted as they are.
  }
  d.has_box = have_box[0] && have_box[1] && have_box[2];
  if (n_atoms < 0)
    in.fail("the header has no '<N> atoms' line (expected before the first section)");
  if (n_types < 0)
    in.fail("the header has no '<N> atom types' line (expected before the first section)");
  d.masses.assign(std::size_t(n_types), std::numeric_limits<double>::quiet_NaN());
  d.mass_line.assign(std::size_t(n_types), 0);
  d.mass_names.assign(std::size_t(n_types), string());
  for (std::int64_t t = 1; t <= n_types; ++t) {
    d.labels.push_back(std::to_string(t));
    d.names.emplace_back();
  }
  std::vector<string> type_label(static_cast<std::size_t>(n_types));  // Atom Type Labels, if any
  std::vector<std::uint32_t> label_line(static_cast<std::size_t>(n_types), 0);  // (where each was given)
  // A type column's value: a number 1..n_types, or (as LAMMPS takes it) a label defined in an
  // Atom Type Labels section before it. 0 when it is neither.
  auto type_of = [&](string_view v) -> std::int64_t {
    std::int64_t t;
    if (parse_int(v, t)) return t >= 1 && t <= n_types ? t : 0;
    for (std::size_t k = 0; k < type_label.size(); ++k)
      if (!type_label[k].empty() && type_label[k] == v) return std::int64_t(k + 1);
    return 0;
  };
  auto labels_known = [&] {
    string l;
    for (const string& t : type_label)
      if (!t.empty()) l += (l.empty() ? "" : ", ") + t;
    return l.empty() ? string() : " or a label of the Atom Type Labels section (" + l + ")";
  };
  bool style_guessed = false;  // Atoms without a style comment: atomic by its column count
  std::vector<std::int64_t> ids;
  std::vector<std::uint32_t> ignored;  // atoms whose flags along a non-periodic axis were ignored
  std::unordered_map<std::int64_t, std::uint32_t> index_of_id;
  bool have_atoms = false;
  std::vector<std::uint32_t> vel_line;
  struct Vel { std::int64_t id; double v[3]; std::uint32_t line; };
  std::vector<Vel> vels;

  while (!section.empty()) {
    if (!is_section_name(section))
      in.fail(fmt::format("expected a section name (Atoms, Velocities, Masses, ...), got {}",
                          token_text(section)));
    const string this_section = section;
    const std::uint32_t section_line = in.line();
    const AtomStyle* style = nullptr;
    if (this_section == "Atoms") {
      if (have_atoms) in.fail("a second Atoms section");
      have_atoms = true;
      const string h = hint.empty() ? "" : string(trim(string_view(hint).substr(0, hint.find_first_of(" \t"))));
      for (const auto& st : kStyles)
        if (h == st.name) style = &st;
      if (!h.empty() && !style)
        in.fail(fmt::format("atom style '{}' is not supported (supported: {})", h, style_list()));
      const std::size_t room = in.reservable(n_atoms);
      ids.reserve(room);
      d.x.reserve(room);
      d.y.reserve(room);
      d.z.reserve(room);
      d.type.reserve(room);
      d.line.reserve(room);
    }
    section.clear();
    hint.clear();
    for (;;) {
      if (!in.next(s)) break;
      string_view body = s;
      const auto hash = body.find('#');
      string_view comment = hash == string_view::npos ? string_view() : trim(body.substr(hash + 1));
      if (hash != string_view::npos) body = body.substr(0, hash);
      body = trim(body);
      if (body.empty()) continue;
      // (a Masses line may start with a type's label: "wall 8e-9")
      const bool labelled_mass = this_section == "Masses" && !is_section_name(body) &&
                                 type_of(body.substr(0, body.find_first_of(" \t"))) != 0;
      if (!starts_numeric(body) && !labelled_mass) {
        section = string(body);
        hint = string(comment);
        break;
      }
      split_ws(body, tok);
      if (this_section == "Atoms") {
        if (!style) {  // no style comment: atomic, recognised by its column count
          style_guessed = true;
          if (tok.size() == 5 || tok.size() == 8) style = &kStyles[0];
          else
            in.fail(fmt::format("expected 'id type x y z' (5 columns, or 8 with image flags), "
                                "got {} columns; for another atom style name it: 'Atoms # full' "
                                "(supported: {})",
                                tok.size(), style_list()));
        }
        const std::size_t nc = std::size_t(style->ncols);
        if (tok.size() != nc && tok.size() != nc + 3)
          in.fail(fmt::format("Atoms ({}): expected {} columns, or {} with image flags, got {}",
                              style->name, nc, nc + 3, tok.size()));
        std::int64_t id, type;
        if (!parse_int(tok[0], id) || id < 1)
          in.fail(fmt::format("Atoms: expected a positive integer atom id, got {}", token_text(tok[0])));
        // (no style comment: 8 columns are atomic with image flags; another style must be named)
        const string guessed = style_guessed
            ? fmt::format(" (the Atoms line names no style, so its {} columns are read as atomic{}; "
                          "for another style name it, e.g. 'Atoms # sph' (supported: {}))",
                          tok.size(), tok.size() == 8 ? " with image flags" : "", style_list())
            : "";
        type = type_of(tok[std::size_t(style->type_col)]);
        if (type == 0)
          in.fail(fmt::format("Atoms: expected an atom type from 1 to {} (header line {}){}, got {}{}",
                              n_types, types_line, labels_known(),
                              token_text(tok[std::size_t(style->type_col)]), guessed));
        double r[3];
        for (int k = 0; k < 3; ++k)
          if (!parse_double(tok[std::size_t(style->x_col + k)], r[k]))
            in.fail(fmt::format("Atoms: expected a number for {}, got {}{}", "xyz"[k],
                                token_text(tok[std::size_t(style->x_col + k)]), guessed));
        if (tok.size() == nc + 3) {
          std::array<std::int64_t, 3> flags{0, 0, 0};
          for (int k = 0; k < 3; ++k) {
            std::int64_t img;
            if (!parse_int(tok[nc + std::size_t(k)], img))
              in.fail(fmt::format("Atoms: expected an integer image flag for {}, got {}{}", "xyz"[k],
                                  token_text(tok[nc + std::size_t(k)]), guessed));
            if (img != 0 && !periodic[std::size_t(k)]) {
              // (as LAMMPS read_data does on a non-periodic axis: the flag reset to 0, the
              // atom kept where its line puts it)
              if (ignored.empty() || ignored.back() != ids.size()) ignored.push_back(std::uint32_t(ids.size()));
              d.ignored_image_axes[std::size_t(k)] = true;
            } else if (img != 0) {
              if (!have_box[k])
                in.fail(fmt::format("Atoms: image flag {} along {} needs the header's {} {} box "
                                    "line",
                                    img, "xyz"[k], axis_kw[k][0], axis_kw[k][1]));
              r[k] += double(img) * (d.box_hi[k] - d.box_lo[k]);
              flags[std::size_t(k)] = img;
            }
          }
          if (flags != std::array<std::int64_t, 3>{0, 0, 0}) {
            d.imaged.push_back(std::uint32_t(ids.size()));
            d.image_flags.push_back(flags);
          }
        }
        if (!index_of_id.try_emplace(id, std::uint32_t(ids.size())).second)
          in.fail(fmt::format("Atoms: atom id {} appears twice", id));
        ids.push_back(id);
        d.x.push_back(r[0]);
        d.y.push_back(r[1]);
        d.z.push_back(r[2]);
        d.type.push_back(std::uint32_t(type - 1));
        d.line.push_back(in.line());
      } else if (this_section == "Velocities") {
        if (tok.size() < 4)
          in.fail(fmt::format("Velocities: expected 'id vx vy vz', got {} columns", tok.size()));
        Vel v;
        if (!parse_int(tok[0], v.id))
          in.fail(fmt::format("Velocities: expected an atom id, got {}", token_text(tok[0])));
        for (int k = 0; k < 3; ++k)
          if (!parse_double(tok[std::size_t(1 + k)], v.v[k]))
            in.fail(fmt::format("Velocities: expected a number for v{}, got {}", "xyz"[k],
                                token_text(tok[std::size_t(1 + k)])));
        v.line = in.line();
        vels.push_back(v);
      } else if (this_section == "Masses" || this_section == "Atom Type Labels") {
        const bool masses = this_section == "Masses";
        // (Masses may name a type by its label, too)
        std::int64_t type = 0;
        if (tok.size() == 2 && masses) type = type_of(tok[0]);
        else if (tok.size() == 2 && !(parse_int(tok[0], type) && type >= 1 && type <= n_types)) type = 0;
        if (type == 0)
          in.fail(fmt::format("{}: expected '<type 1..{}{}> {}'", this_section, n_types,
                              masses && !labels_known().empty() ? " or its label" : "",
                              masses ? "<mass>" : "<label>"));
        if (masses) {
          double m;
          if (!parse_double(tok[1], m) || !(m > 0))
            in.fail(fmt::format("Masses: expected a positive mass, got {}", token_text(tok[1])));
          d.masses[std::size_t(type - 1)] = m;
          d.mass_line[std::size_t(type - 1)] = in.line();
          if (!comment.empty() && d.names[std::size_t(type - 1)].empty()) {
            string_view w = comment.substr(0, comment.find_first_of(" \t"));
            d.names[std::size_t(type - 1)] = string(w);
            d.mass_names[std::size_t(type - 1)] = string(w);
          }
        } else {
          // (LAMMPS gives a type one label, and a label one type: the later line would win
          // silently here, the water of a file becoming wall)
          const std::size_t k = std::size_t(type - 1);
          if (!type_label[k].empty())
            in.fail(fmt::format("Atom Type Labels: type {} is already labelled {} (line {}), got {}: expected "
                                "one label per type",
                                type, token_text(type_label[k]), label_line[k], token_text(tok[1])));
          for (std::size_t o = 0; o < type_label.size(); ++o)
            if (type_label[o] == tok[1])
              in.fail(fmt::format("Atom Type Labels: the label {} is already type {}'s (line {}): expected a "
                                  "different label for each type",
                                  token_text(tok[1]), o + 1, label_line[o]));
          type_label[k] = string(tok[1]);
          label_line[k] = in.line();
        }
      }
      // Lines of skipped sections are ignored.
    }
    (void)section_line;
  }
  for (std::size_t t = 0; t < type_label.size(); ++t)
    if (!type_label[t].empty()) d.names[t] = type_label[t];
  if (!have_atoms) in.fail("the file has no Atoms section");
  d.ignored_images = ignored.size();
  if (!ignored.empty()) d.ignored_image_line = d.line[ignored.front()];
  if (std::int64_t(d.size()) != n_atoms)
    in.fail_at(atoms_line, fmt::format("the header says {} atoms, but the Atoms section has {}",
                                       n_atoms, d.size()));
  if (!vels.empty()) {
    d.vx.assign(d.size(), 0.0);
    d.vy.assign(d.size(), 0.0);
    d.vz.assign(d.size(), 0.0);
    // (LAMMPS wants one line per atom: a second line for an id, or an atom without one, is
    // an error there too; a missing one here would start at rest unnoticed)
    std::vector<std::uint32_t> given(d.size(), 0);  // the Velocities line of each atom
    for (const Vel& v : vels) {
      auto it = index_of_id.find(v.id);
      if (it == index_of_id.end())
        in.fail_at(v.line, fmt::format("Velocities: atom id {} is not in the Atoms section", v.id));
      if (given[it->second] != 0)
        in.fail_at(v.line, fmt::format("Velocities: atom id {} appears twice (also line {})", v.id,
                                       given[it->second]));
      given[it->second] = v.line;
      d.vx[it->second] = v.v[0];
      d.vy[it->second] = v.v[1];
      d.vz[it->second] = v.v[2];
    }
    if (vels.size() != d.size()) {
      std::size_t first = 0;
      while (given[first] != 0) ++first;
      in.fail_at(vels.front().line,
                 fmt::format("the Velocities section has {} lines for the {} atoms: atom id {} (line {}) "
                             "has none; expected one line 'id vx vy vz' per atom",
                             vels.size(), d.size(), ids[first], d.line[first]));
    }
  }
  return d;
}

// ------------------------------------------------------------------------------ CSV

ParticleFileData read_csv(const string& path) {
  ParticleFileData d;
  d.path = path;
  d.format = "csv";
  LineReader in(path);
  string s;
  // The line's fields (RFC 4180): a field in double quotes may hold commas, and "" in it is
  // one quote; blanks around a field are dropped. (A quoted line break is not supported: a
  // quote left open at the line's end is an error.)
  std::vector<string> cells;
  std::size_t n_cells = 0;
  auto split_csv = [&](string_view line) {
    n_cells = 0;
    std::size_t i = 0;
    for (;;) {
      if (n_cells == cells.size()) cells.emplace_back();
      string& c = cells[n_cells++];
      c.clear();
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < line.size() && line[i] == '"') {
        const std::size_t open = i++;
        for (;;) {
          if (i >= line.size())
            in.fail(fmt::format("column {}: the quote opened at character {} is not closed on "
                                "this line (expected a closing \")",
                                n_cells, open + 1));
          if (line[i] == '"' && i + 1 < line.size() && line[i + 1] == '"') {
            c += '"';
            i += 2;
          } else if (line[i] == '"') {
            ++i;
            break;
          } else {
            c += line[i++];
          }
        }
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        if (i < line.size() && line[i] != ',')
          in.fail(fmt::format("column {}: expected ',' after the quoted value \"{}\", got {}",
                              n_cells, c, token_text(line.substr(i))));
      } else {
        const auto e = line.find(',', i);
        c = trim(line.substr(i, e == string_view::npos ? string_view::npos : e - i));
        i = e == string_view::npos ? line.size() : e;
      }
      if (i >= line.size()) break;
      ++i;  // the comma
    }
  };
  // Header: the first line that is neither empty nor a '#' comment.
  int col[7] = {-1, -1, -1, -1, -1, -1, -1};  // x y z type vx vy vz
  const char* names[7][2] = {{"x", "points:0"}, {"y", "points:1"}, {"z", "points:2"},
                             {"type", "type"},  {"vx", "velocity:0"}, {"vy", "velocity:1"},
                             {"vz", "velocity:2"}};
  std::size_t n_cols = 0;
  for (;;) {
    if (!in.next(s)) in.fail("empty file: expected a header line naming the columns x,y,z[,type]");
    string_view t = trim(s);
    if (!t.empty() && t.front() == '#' && d.comment.empty()) d.comment = string(trim(t.substr(1)));
    if (t.empty() || t.front() == '#') continue;
    split_csv(t);
    n_cols = n_cells;
    for (std::size_t c = 0; c < n_cells; ++c) {
      const string name = lower(cells[c]);
      for (int k = 0; k < 7; ++k)
        if (name == names[k][0] || name == names[k][1]) {
          if (col[k] >= 0) in.fail(fmt::format("column '{}' appears twice in the header", name));
          col[k] = int(c);
        }
    }
    if (col[0] < 0 || col[1] < 0 || col[2] < 0)
      in.fail(fmt::format("expected a header naming the columns x, y, z (and optionally type, "
                          "vx, vy, vz), got {}{}",
                          token_text(t),
                          t.find('\r') != string::npos ? " (carriage returns inside a line: a file with CR-only "
                                                          "line ends? save it with LF or CRLF line ends)"
                                                        : ""));
    const int nv = (col[4] >= 0) + (col[5] >= 0) + (col[6] >= 0);
    if (nv != 0 && nv != 3) in.fail("the header names some of vx, vy, vz but not all three");
    break;
  }
  const bool typed = col[3] >= 0, moving = col[4] >= 0;
  std::unordered_map<string, std::uint32_t> index;
  for (;;) {
    if (!in.next(s)) break;
    string_view t = trim(s);
    if (!t.empty() && t.front() == '#' && d.comment.empty()) d.comment = string(trim(t.substr(1)));
    if (t.empty() || t.front() == '#') continue;
    split_csv(t);
    if (n_cells != n_cols)
      in.fail(fmt::format("expected {} comma-separated values (as in the header), got {}", n_cols,
                          n_cells));
    double v[7];
    for (int k : {0, 1, 2, 4, 5, 6}) {
      if (col[k] < 0) continue;
      if (!parse_double(cells[std::size_t(col[k])], v[k]))
        in.fail(fmt::format("column '{}': expected a number, got {}", names[k][0],
                            token_text(cells[std::size_t(col[k])])));
    }
    d.x.push_back(v[0]);
    d.y.push_back(v[1]);
    d.z.push_back(v[2]);
    d.line.push_back(in.line());
    if (typed) {
      const string_view label = cells[std::size_t(col[3])];
      if (label.empty()) in.fail("column 'type': expected a type label, got an empty value");
      d.type.push_back(label_index(d, index, label));
    }
    if (moving) {
      d.vx.push_back(v[4]);
      d.vy.push_back(v[5]);
      d.vz.push_back(v[6]);
    }
  }
  return d;
}

// ------------------------------------------------------------------------------ XYZ

ParticleFileData read_xyz(const string& path) {
  ParticleFileData d;
  d.path = path;
  d.format = "xyz";
  LineReader in(path);
  string s;
  std::vector<string_view> tok;
  if (!in.next(s)) in.fail("empty file: expected the number of particles on the first line");
  std::int64_t n;
  if (!parse_int(trim(s), n) || n < 0)
    in.fail(fmt::format("expected the number of particles on the first line, got {}",
                        token_text(trim(s))));
  if (!in.next(s)) in.fail("the file ends after the count: expected a comment line");
  d.comment = string(trim(s));
  std::unordered_map<string, std::uint32_t> index;
  d.x.reserve(in.reservable(n));
  while (std::int64_t(d.size()) < n) {
    if (!in.next(s))
      in.fail(fmt::format("the first line says {} particles, but the file ends after {}", n,
                          d.size()));
    split_ws(trim(s), tok);
    if (tok.size() < 4)
      in.fail(fmt::format("expected 'label x y z', got {} columns", tok.size()));
    double r[3];
    for (int k = 0; k < 3; ++k)
      if (!parse_double(tok[std::size_t(1 + k)], r[k]))
        in.fail(fmt::format("expected a number for {}, got {}", "xyz"[k],
                            token_text(tok[std::size_t(1 + k)])));
    d.x.push_back(r[0]);
    d.y.push_back(r[1]);
    d.z.push_back(r[2]);
    d.line.push_back(in.line());
    d.type.push_back(label_index(d, index, tok[0]));
  }
  // Further frames of a trajectory file are not read; but a particle line after the
  // count's last one (where a frame would start with its count) means the count is wrong.
  while (in.next(s)) {
    split_ws(trim(s), tok);
    if (tok.empty()) continue;
    std::int64_t next_count;
    if (tok.size() == 1 && parse_int(tok[0], next_count)) break;  // the next frame
    in.fail(fmt::format("the first line says {} particles, but another particle line follows "
                        "(a further frame would start with its count)",
                        n));
  }
  return d;
}

// A file written in pieces, crash-safe like write_file_atomic (AtomicFileWriter,
// io/atomic_file.hpp): the text goes to the temp file in 4 MB chunks and is renamed over path
// on commit(), so millions of particles need no whole-file buffer and a reader never sees half
// a file. A symbolic link is followed; a FIFO or device (/dev/stdout) is written in place.
class ChunkedAtomicFile {
 public:
  explicit ChunkedAtomicFile(const string& path) : w_(path) {}
  fmt::memory_buffer& buffer() { return buf_; }
  void maybe_flush() {
    if (buf_.size() > (4u << 20)) flush();
  }
  void commit() {
    flush();
    w_.commit();
  }

 private:
  void flush() {
    w_.append(std::string_view(buf_.data(), buf_.size()));
    buf_.clear();
  }
  AtomicFileWriter w_;
  fmt::memory_buffer buf_;
};

}  // namespace

string particle_format_of(const string& path, const string& how_to_give) {
  const string ext = lower(std::filesystem::path(path).extension().string());
  if (ext == ".data" || ext == ".lmp" || ext == ".lammps" || ext == ".dat") return "lammps";
  if (ext == ".csv") return "csv";
  if (ext == ".xyz") return "xyz";
  if (ext == ".gz") throw CaseError(compressed_file_message(path, "gzip"));
  if (ext == ".bz2") throw CaseError(compressed_file_message(path, "bzip2"));
  if (ext == ".xz") throw CaseError(compressed_file_message(path, "xz"));
  if (ext == ".zst") throw CaseError(compressed_file_message(path, "zstd"));
  throw CaseError(fmt::format("{}: cannot tell the particle file format from the name (.data, "
                              ".lmp, .lammps, .dat: lammps; .csv; .xyz): {}",
                              path, how_to_give));
}

ParticleFileData read_particle_file(const string& path, const string& format, const string& how_to_give,
                                    std::array<bool, 3> periodic) {
  const string f = format == "auto" || format.empty() ? particle_format_of(path, how_to_give) : format;
  if (f == "lammps") return read_lammps(path, periodic);
  if (f == "csv") return read_csv(path);
  if (f == "xyz") return read_xyz(path);
  throw CaseError(fmt::format("{}: unknown particle file format '{}' (lammps, csv, xyz)", path, f));
}

void write_particle_file(const string& path, const string& format, const Particles& p,
                         std::size_t first, std::size_t last, const CaseConfig& cfg,
                         const string& comment_text, const string& atom_style) {
  // One line: a control character (a newline in a case path) would end the comment line and
  // make the file unreadable; each becomes '?'.
  string comment = comment_text;
  for (char& ch : comment)
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) ch = '?';
  if (format != "lammps" && format != "csv" && format != "xyz")
    throw CaseError(fmt::format("{}: unknown particle file format '{}' (lammps, csv, xyz)", path,
                                format));
  if (atom_style != "atomic" && atom_style != "sph")
    throw CaseError(fmt::format("{}: unknown LAMMPS atom style '{}' (atomic, sph)", path, atom_style));
  const bool sph = atom_style == "sph";
  last = std::min(last, p.n_local);
  first = std::min(first, last);
  const std::size_t n = last - first;
  auto name_of = [&](std::size_t i) -> const string& {
    static const string fluid = "fluid";
    return p.kind[i] == Kind::fluid ? fluid : cfg.materials.at(p.material[i]).name;
  };
  auto type_of = [&](std::size_t i) {
    return p.kind[i] == Kind::fluid ? 1u : 2u + unsigned(p.material[i]);
  };
  bool moving = false;
  for (std::size_t i = first; i < last && !moving; ++i)
    moving = p.vx[i] != 0 || p.vy[i] != 0 || p.vz[i] != 0;

  ChunkedAtomicFile file(path);
  fmt::memory_buffer& out = file.buffer();
  auto app = fmt::appender(out);
  if (format == "lammps") {
    fmt::format_to(app, "LAMMPS data file: {} (units si, atom style {})\n\n", comment, atom_style);
    fmt::format_to(app, "{} atoms\n{} atom types\n\n", n, 1 + cfg.materials.size());
    for (int a = 0; a < 3; ++a)
      fmt::format_to(app, "{} {} {}lo {}hi\n", cfg.lo[a], cfg.hi[a], "xyz"[a], "xyz"[a]);
    const double mass = cfg.rho0 * cfg.dx * cfg.dx * cfg.dx;
    fmt::format_to(app, "\nMasses\n\n1 {} # fluid\n", mass);
    for (std::size_t m = 0; m < cfg.materials.size(); ++m)
      fmt::format_to(app, "{} {} # {}\n", m + 2, mass, cfg.materials[m].name);
    fmt::format_to(app, "\nAtoms # {}\n\n", atom_style);
    for (std::size_t i = first; i < last; ++i) {
      fmt::format_to(app, "{} {} ", i - first + 1, type_of(i));
      // (sph: rho esph cv before the position; pfsph reads them back as nothing)
      if (sph) fmt::format_to(app, "{} 0 1 ", cfg.rho0);
      fmt::format_to(app, "{} {} {}\n", p.x[i], p.y[i], p.z[i]);
      file.maybe_flush();
    }
    if (moving) {
      fmt::format_to(app, "\nVelocities\n\n");
      for (std::size_t i = first; i < last; ++i) {
        fmt::format_to(app, "{} {} {} {}\n", i - first + 1, p.vx[i], p.vy[i], p.vz[i]);
        file.maybe_flush();
      }
    }
  } else if (format == "csv") {
    fmt::format_to(app, "# {}\nx,y,z,type{}\n", comment, moving ? ",vx,vy,vz" : "");
    for (std::size_t i = first; i < last; ++i) {
      fmt::format_to(app, "{},{},{},{}", p.x[i], p.y[i], p.z[i], name_of(i));
      if (moving) fmt::format_to(app, ",{},{},{}", p.vx[i], p.vy[i], p.vz[i]);
      out.push_back('\n');
      file.maybe_flush();
    }
  } else {
    fmt::format_to(app, "{}\n{}\n", n, comment);
    for (std::size_t i = first; i < last; ++i) {
      fmt::format_to(app, "{} {} {} {}\n", name_of(i), p.x[i], p.y[i], p.z[i]);
      file.maybe_flush();
    }
  }
  file.commit();
}

}  // namespace pfsph

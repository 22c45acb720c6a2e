#include "io/case_file.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "io/atomic_file.hpp"
#include "physics/richards.hpp"
#include "physics/timestep.hpp"

namespace pfsph {
namespace {

using std::string;
using std::string_view;

// Values put in by --set carry this prefix in their toml++ source path, so that a message
// about them can point at the override instead of a line of the file.
constexpr string_view kOverrideTag = "--set ";

string shown(const toml::node& n) {
  if (n.is_table()) return "a table";
  if (n.is_string()) {
    // (appended, not "\"" + string: GCC 12 warns falsely, -Wrestrict, on the latter)
    string quoted = "\"";
    quoted += *n.value<string>();
    quoted += '"';
    return quoted;
  }
  // (numbers as the shortest decimal that reads back, as typed: toml++ writes 17 digits,
  // -6.3899999999999998e-06 for -6.39e-6)
  string s;
  if (n.is_floating_point()) {
    s = fmt::format("{}", *n.value<double>());
    // (a float as TOML writes it: "got 10" for 10.0 read as an integer key's error)
    if (s.find_first_not_of("-0123456789") == string::npos) s += ".0";
  } else if (n.is_array()) {
    s = "[";
    for (const toml::node& e : *n.as_array()) s += (s.size() > 1 ? ", " : "") + shown(e);
    s += "]";
  } else {
    std::ostringstream os;
    n.visit([&os](const auto& v) { os << v; });
    s = os.str();
  }
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

// "<file>:<line>" for a value from the file, "<file>: --set k=v" for one from an override.
string locate(const string& file, const toml::node* n, int fallback_line) {
  if (n) {
    const auto& src = n->source();
    if (src.path && src.path->starts_with(kOverrideTag)) return file + ": " + *src.path;
    if (src.begin.line > 0) return fmt::format("{}:{}", file, src.begin.line);
  }
  if (fallback_line > 0) return fmt::format("{}:{}", file, fallback_line);
  return file;
}

std::size_t edit_distance(string_view a, string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

// " (did you mean 'x'?)" when one candidate is close enough to be an obvious typo.
string suggestion(string_view word, const std::vector<string>& candidates, string_view prefix) {
  const string* best = nullptr;
  std::size_t best_d = 0;
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(word, c);
    if (!best || d < best_d) best = &c, best_d = d;
  }
  if (!best || best_d > std::max<std::size_t>(1, std::min(word.size(), best->size()) / 3 + 1))
    return "";
  return fmt::format(" (did you mean '{}{}'?)", prefix, *best);
}

string join_quoted(const std::vector<string>& v) {
  string s;
  for (const auto& x : v) s += (s.empty() ? "\"" : ", \"") + x + "\"";
  return s;
}

enum class Sign { any, positive, non_negative };

// A start speed at which the weakly compressible fluid is far from incompressible: its density
// varies by about Ma^2 (9 % at Ma = 0.3; SPH takes c at least 10 times the largest speed for
// 1 %), where stop.max_mach (default 10) only catches a blow-up.
string compressible_speed(const string& where, const string& key, double speed, double c) {
  if (!(speed > 0.3 * c)) return {};
  return fmt::format("{}: key '{}': a speed of {:.6g} m/s is {:.3g} times the sound speed fluid.c = {:.6g} m/s{}: "
                     "the weakly compressible fluid's density then varies by about Ma^2 = {:.2g} of rho0, where "
                     "the model stands for a nearly incompressible liquid; a fluid.c of at least 10 times the "
                     "speed ({:.3g} m/s) keeps it within 1 % (at a smaller time step)",
                     where, key, speed, speed / c, c, speed >= c ? " (supersonic)" : "",
                     speed * speed / (c * c), 10.0 * speed);
}

}  // namespace

// An initial speed beyond stop.max_mach times the sound speed: the run would stop at its
// first step (Simulation::check_health), so the case says so first.
string too_fast(double speed, double max_mach, double c) {
  if (!(speed > max_mach * c)) return {};
  return fmt::format("a speed of {:.6g} m/s is more than stop.max_mach = {:.3g} times the sound speed "
                     "fluid.c = {:.6g} m/s; expected a speed well below c (the weakly compressible model "
                     "needs it), or a larger fluid.c",
                     speed, max_mach, c);
}

namespace {

// The keys that take a time-dependent value { schedule = [[t, value], ...] }.
constexpr const char* kTimeDependentKeys =
    "fluid.s_ff, fluid.c, fluid.mu, material.<name>.s_sf, material.<name>.K_s (isotropic), "
    "gravity.g, physics.wall_omega, time.dt, inflow.<name>.Q, matrix_source.<name>.rate and "
    "body.<name>.psi (fixed_head bodies)";

string number_phrase(Sign s, string_view what) {
  const char* base = s == Sign::positive       ? "a positive number"
                     : s == Sign::non_negative ? "a non-negative number"
                                               : "a number";
  return what.empty() ? string(base) : fmt::format("{} ({})", base, what);
}

// Reads one TOML table (possibly absent) under a dotted path. Each table declares its
// valid keys up front; check_keys() rejects any other key before a value is read, so a
// misspelt key is reported as such rather than as a missing required one.
// The keys of the tables a [[body]] holds: a key given one level too high (body.frac.aperture
// for body.frac.fracture.aperture) is named with its table.
const std::vector<string> kSurfaceKeys = {"type", "base", "thickness", "H", "l", "d", "A", "T",
                                          "inclination_deg", "bars_along", "zeta", "delta", "seed"};
const std::vector<string> kFractureKeys = {"origin", "width", "length", "aperture", "thickness", "backing",
                                           "inclination_deg", "walls", "roughness", "facing_roughness",
                                           "zeta", "delta", "seed", "facing_seed"};

// " (did you mean 'body.NAME.fracture.k'?)" for a key k of a body's own table that belongs
// to one of the tables a body holds ("" when none has it, or k is no such key).
// `shape`: the body's (a key of the other table is no likely slip: `type` on a sphere).
string nested_suggestion(string_view path, string_view k, string_view shape) {
  if (!path.starts_with("body.")) return "";
  string found;
  for (const auto& [table, keys] : {std::pair{"fracture", &kFractureKeys}, std::pair{"surface", &kSurfaceKeys}})
    if (shape == table && std::find(keys->begin(), keys->end(), k) != keys->end())
      found += fmt::format("{}'{}.{}.{}'", found.empty() ? "" : " or ", path, table, k);
  return found.empty() ? "" : " (did you mean " + found + "?)";
}

class Table {
 public:
  Table(const string& file, const toml::table* t, string path, int line,
        std::vector<string> keys)
      : file_(file), t_(t), path_(std::move(path)), line_(line), known_(std::move(keys)) {}

  string key(string_view k) const { return path_.empty() ? string(k) : path_ + "." + string(k); }
  int line() const { return line_; }
  void rename(string path) { path_ = std::move(path); }

  // (a dotted k, such as types.2, names a key of a sub-table: its line is that key's)
  const toml::node* get(string_view k) const {
    if (!t_) return nullptr;
    if (k.find('.') == string_view::npos) return t_->get(k);
    return t_->at_path(k).node();
  }

  // "file:line" of key k (of the table where k is absent): for warnings.
  string where(string_view k) const { return locate(file_, get(k), line_); }
  [[noreturn]] void fail(string_view k, const string& msg) const {
    throw CaseError(fmt::format("{}: key '{}': {}", locate(file_, get(k), line_), key(k), msg));
  }
  // Two keys that exclude each other, both given: the message points at the one a --set put
  // in (the user's latest word), else at `b`.
  [[noreturn]] void fail_both(string_view a, string_view b, const string& msg) const {
    const toml::node* na = get(a);
    const bool a_from_set = na && na->source().path && na->source().path->starts_with(kOverrideTag);
    fail(a_from_set ? a : b, msg);
  }
  [[noreturn]] void expected(string_view k, const string& what) const {
    const toml::node* n = get(k);
    if (!n) fail(k, fmt::format("required, expected {}{}", what, t_ ? "" : missing_table()));
    // (a schedule where the key takes none: said so, whatever the key's type)
    if (n->is_table() && n->as_table()->get("schedule"))
      fail(k, fmt::format("cannot vary in time: only {} take {{ schedule = [[t, value], ...] }}",
                          kTimeDependentKeys));
    fail(k, fmt::format("expected {}, got {}", what, shown(*n)));
  }

  double number(string_view k, std::optional<double> def, Sign s, string_view what) const {
    const toml::node* n = get(k);
    if (!n) {
      if (def) return *def;
      expected(k, number_phrase(s, what));
    }
    if (n->is_table() && n->as_table()->get("schedule"))
      fail(k, fmt::format("cannot vary in time: only {} take {{ schedule = [[t, value], ...] }}",
                          kTimeDependentKeys));
    std::optional<double> v = n->is_number() ? n->value<double>() : std::nullopt;
    bool ok = v && std::isfinite(*v) && (s != Sign::positive || *v > 0) &&
              (s != Sign::non_negative || *v >= 0);
    if (!ok) expected(k, number_phrase(s, what));
    return *v;
  }
  // A value that may vary in time: a number, or { schedule = [[t, v], ...] } (docs/case-format.md,
  // "Time-dependent values"). Returns the value at t = 0 and fills `schedule` (left empty for
  // a plain number). `width` 3: each v is an array of 3 numbers, spread over three series.
  double scheduled(string_view k, std::optional<double> def, Sign s, string_view what,
                   TimeSeries& schedule) const {
    const toml::node* n = get(k);
    if (!n || !n->is_table()) return number(k, def, s, what);
    TimeSeries* one[1] = {&schedule};
    read_points(k, s, what, one, 1);
    return piecewise_linear(schedule, 0.0);
  }
  void read_points(string_view k, Sign s, string_view what, TimeSeries** series, int width) const {
    const toml::table& t = *get(k)->as_table();
    const string value = width == 1 ? number_phrase(s, what) : fmt::format("an array of 3 numbers ({})", what);
    const string form = fmt::format("{{ schedule = [[t, value], ...] }} with t in s, strictly increasing, "
                                    "and each value {}", value);
    // (located at the part at fault: a --set of fluid.s_ff.schedule is blamed, not the file's line)
    auto fail_at = [&](const toml::node* at, const string& msg) {
      throw CaseError(fmt::format("{}: key '{}': {}", locate(file_, at ? at : get(k), line_), key(k), msg));
    };
    for (auto&& [kk, v] : t)
      if (kk.str() != "schedule")
        fail_at(&v, fmt::format("unknown key '{}' in a time-dependent value: expected {}", kk.str(), form));
    const toml::node* sn = t.get("schedule");
    const toml::array* a = sn ? sn->as_array() : nullptr;
    if (!a || a->empty()) fail_at(sn, "expected " + form);
    for (int c = 0; c < width; ++c) series[c]->clear();
    for (const auto& el : *a) {
      auto fail_point = [&](const string& msg) {
        throw CaseError(fmt::format("{}: key '{}': schedule point {}: {}", locate(file_, &el, line_),
                                    key(k), shown(el), msg));
      };
      const toml::array* pt = el.as_array();
      if (!pt || pt->size() != 2 || !(*pt)[0].is_number()) fail_point("expected [t, value] with t a number (s)");
      const double tt = *(*pt)[0].value<double>();
      if (!std::isfinite(tt)) fail_point("t must be finite");
      if (!series[0]->empty() && !(tt > series[0]->back().first))
        fail_point(fmt::format("times must increase: t = {} s follows t = {} s", tt, series[0]->back().first));
      const toml::array* va = width == 1 ? nullptr : (*pt)[1].as_array();
      if (width > 1 && (!va || int(va->size()) != width)) fail_point("expected the value to be " + value);
      for (int c = 0; c < width; ++c) {
        const toml::node& vn = width == 1 ? (*pt)[1] : (*va)[std::size_t(c)];
        std::optional<double> v = vn.is_number() ? vn.value<double>() : std::nullopt;
        if (!v || !std::isfinite(*v) || (s == Sign::positive && !(*v > 0)) ||
            (s == Sign::non_negative && !(*v >= 0)))
          fail_point("expected the value to be " + value);
        series[c]->emplace_back(tt, *v);
      }
    }
  }
  std::uint64_t count(string_view k, std::uint64_t def, string_view what) const {
    const toml::node* n = get(k);
    if (!n) return def;
    if (!n->is_integer() || *n->value<std::int64_t>() < 0)
      expected(k, fmt::format("a non-negative integer ({})", what));
    return static_cast<std::uint64_t>(*n->value<std::int64_t>());
  }
  bool boolean(string_view k, bool def) const {
    const toml::node* n = get(k);
    if (!n) return def;
    if (!n->is_boolean()) expected(k, "true or false");
    return *n->value<bool>();
  }
  // A string; with `choices`, one of them. No default (nullopt) makes the key required.
  string text(string_view k, std::optional<string> def,
              const std::vector<string>& choices = {}) const {
    const toml::node* n = get(k);
    if (!n) {
      if (def) return *def;
      expected(k, choices.empty() ? "a string" : "one of " + join_quoted(choices));
    }
    if (!n->is_string())
      expected(k, choices.empty() ? "a string" : "one of " + join_quoted(choices));
    string v = *n->value<string>();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end())
      fail(k, fmt::format("expected one of {}, got \"{}\"{}", join_quoted(choices), v,
                          suggestion(v, choices, "")));
    return v;
  }
  Vec3 vec3(string_view k, std::optional<Vec3> def, string_view what) const {
    const toml::node* n = get(k);
    string phrase = fmt::format("an array of 3 numbers ({})", what);
    if (!n) {
      if (def) return *def;
      expected(k, phrase);
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) expected(k, phrase);
    Vec3 r;
    for (int i = 0; i < 3; ++i) {
      std::optional<double> v = (*a)[i].is_number() ? (*a)[i].value<double>() : std::nullopt;
      if (!v || !std::isfinite(*v)) expected(k, phrase);
      r[i] = *v;
    }
    return r;
  }
  void bool3(string_view k, bool out[3]) const {
    const toml::node* n = get(k);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) expected(k, "an array of 3 booleans (x, y, z)");
    for (int i = 0; i < 3; ++i) {
      if (!(*a)[i].is_boolean()) expected(k, "an array of 3 booleans (x, y, z)");
      out[i] = *(*a)[i].value<bool>();
    }
  }
  // The sub-table `k` with its valid keys, already checked for unknown ones.
  Table sub(string_view k, std::vector<string> keys) const {
    const toml::node* n = get(k);
    if (n && !n->is_table()) expected(k, "a table");
    int line = n ? static_cast<int>(n->source().begin.line) : line_;
    Table t(file_, n ? n->as_table() : nullptr, key(k), line, std::move(keys));
    t.check_keys();
    return t;
  }

  void check_keys() const {
    if (!t_) return;
    for (auto&& [k, v] : *t_) {
      if (std::find(known_.begin(), known_.end(), k.str()) != known_.end()) continue;
      string prefix = path_.empty() ? "" : path_ + ".";
      // (a key of a nested table exactly first: zeta is a surface's, not a typo of theta)
      const toml::node* shape = t_->get("shape");
      string hint = nested_suggestion(path_, k.str(), shape && shape->is_string() ? *shape->value<string>() : "");
      if (hint.empty()) hint = suggestion(k.str(), known_, prefix);
      throw CaseError(fmt::format("{}: unknown {} '{}{}'{}", locate(file_, &v, line_),
                                  v.is_table() ? "table" : "key", prefix, k.str(), hint));
    }
  }

 private:
  string missing_table() const { return fmt::format(" (there is no [{}] table)", path_); }

  const string& file_;
  const toml::table* t_;
  string path_;
  int line_;
  std::vector<string> known_;
};

bool is_identifier(const string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

// ---------------------------------------------------------------- overrides

}  // namespace

std::size_t invalid_utf8_at(std::string_view text) {
  const auto* u = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = u[i];
    int len;
    std::uint32_t cp;
    if (c < 0x80) { ++i; continue; }
    if ((c & 0xe0) == 0xc0) { len = 2; cp = c & 0x1f; }
    else if ((c & 0xf0) == 0xe0) { len = 3; cp = c & 0x0f; }
    else if ((c & 0xf8) == 0xf0) { len = 4; cp = c & 0x07; }
    else return i;
    if (i + std::size_t(len) > n) return i;
    for (int k = 1; k < len; ++k) {
      if ((u[i + std::size_t(k)] & 0xc0) != 0x80) return i;
      cp = (cp << 6) | (u[i + std::size_t(k)] & 0x3f);
    }
    // (overlong forms, surrogates and code points beyond U+10FFFF are not UTF-8 either)
    const std::uint32_t min_cp = len == 2 ? 0x80 : (len == 3 ? 0x800 : 0x10000);
    if (cp < min_cp || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return i;
    i += std::size_t(len);
  }
  return n;
}

string shown_text(std::string_view text) {
  string r(text);
  for (char& ch : r)
    if ((unsigned char)ch < 0x20 || ch == 0x7f) ch = '?';
  for (std::size_t k = invalid_utf8_at(r); k < r.size(); k = invalid_utf8_at(r)) r[k] = '?';
  return r;
}

namespace {

string trim(string_view s) {
  auto b = s.find_first_not_of(" \t\r");
  auto e = s.find_last_not_of(" \t\r");
  return b == string_view::npos ? string() : string(s.substr(b, e - b + 1));
}

// Parses `value` as a TOML value, tagging its source with the override text. A bare word
// (auto, blocks, dual-sinusoidal) that is not valid TOML is taken as a string.
toml::table parse_value(const string& file, const string& value, const string& text) {
  string src = string(kOverrideTag) + text;
  try {
    return toml::parse("v = " + value, src);
  } catch (const toml::parse_error& e) {
    const bool control = std::any_of(value.begin(), value.end(), [](char ch) {
      return (unsigned char)ch < 0x20 || ch == 0x7f;
    });
    bool bare = !value.empty() && !control && value.find_first_of(" \t\"'[]{}=,#\\") == string::npos;
    if (bare) {
      try {
        return toml::parse("v = \"" + value + "\"", src);
      } catch (const toml::parse_error&) {
      }
    }
    const std::string shown_src = shown_text(src);  // (control characters shown, not printed)
    throw CaseError(fmt::format("{}: {}: the value is not a TOML value ({}){}", file, shown_src,
                                e.description(),
                                control ? " (it holds a control character, e.g. a CR of a file edited on "
                                          "Windows, shown as ?)"
                                        : ""));
  }
}

// Applies one --set; returns a warning when it replaces a table that held keys it leaves out
// (`--set output={}` resets every output key to its default), else "".
string apply_override(toml::table& root, const string& file, const string& text) {
  auto fail = [&](const string& msg) -> void {
    throw CaseError(fmt::format("{}: {}{}: {}", file, kOverrideTag, text, msg));
  };
  if (const std::size_t at = invalid_utf8_at(text); at < text.size()) {
    string shown = text;  // (the bytes that are not UTF-8 shown as ?, not printed)
    for (std::size_t k = at; k < shown.size(); k = invalid_utf8_at(shown))
      shown[k] = '?';
    throw CaseError(fmt::format("{}: {}{}: not valid UTF-8 (byte 0x{:02x} at position {}, shown as ?): "
                                "a case's keys and values are UTF-8 text",
                                file, kOverrideTag, shown, (unsigned)(unsigned char)text[at], at + 1));
  }
  // (overrides.txt holds one --set a line: a value with a line break in it would come back as
  // several, and a TOML value's own line breaks are not needed on the command line)
  if (const std::size_t nl = text.find_first_of("\n\r"); nl != string::npos) {
    throw CaseError(fmt::format("{}: {}{}: holds a line break (shown as ?): expected one key=value on one line "
                                "per --set",
                                file, kOverrideTag, shown_text(text)));
  }
  auto eq = text.find('=');
  if (eq == string::npos) fail("expected key=value");
  string key = trim(string_view(text).substr(0, eq));
  string value = trim(string_view(text).substr(eq + 1));
  std::vector<string> parts;
  for (std::size_t b = 0;;) {
    auto e = key.find('.', b);
    parts.push_back(key.substr(b, e == string::npos ? string::npos : e - b));
    if (e == string::npos) break;
    b = e + 1;
  }
  for (const auto& p : parts)
    if (p.empty()) fail("expected a dotted key such as fluid.c or body.<name>.radius");

  toml::table* t = &root;
  std::size_t i = 0;
  if (parts[0] == "body" || parts[0] == "material" || parts[0] == "inflow" ||
      parts[0] == "outflow" || parts[0] == "matrix_source") {
    // Array entries are addressed by their name: body.<name>.<key>.
    if (parts.size() < 3) fail(fmt::format("expected {}.<name>.<key>=value", parts[0]));
    std::vector<string> names;
    t = nullptr;
    if (toml::array* arr = root[parts[0]].as_array()) {
      for (auto& el : *arr) {
        toml::table* et = el.as_table();
        if (!et) continue;
        if (auto nm = (*et)["name"].value<string>()) {
          names.push_back(*nm);
          if (*nm == parts[1]) t = et;
        }
      }
    }
    if (!t)
      fail(fmt::format("there is no [[{}]] named '{}'{}", parts[0], parts[1],
                       names.empty() ? "" : " (names: " + join_quoted(names) + ")"));
    i = 2;
  }
  for (; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      // An empty table tagged with the override, so that messages about it point here.
      toml::table made = parse_value(file, "{}", text);
      t->insert(parts[i], std::move(*made.get("v")));
      n = t->get(parts[i]);
    }
    if (!n->is_table()) fail(fmt::format("'{}' is not a table", parts[i]));
    t = n->as_table();
  }
  toml::table parsed = parse_value(file, value, text);
  // (a table given for a table replaces it, as TOML assigns a value: the keys it leaves out
  // take their defaults, which a --set meant to change one key would not expect)
  string dropped;
  const toml::node* before = t->get(parts.back());
  if (const toml::table* now = parsed.get("v")->as_table(); now && before && before->is_table())
    for (auto&& [k, v] : *before->as_table())
      if (!now->contains(k.str())) dropped += (dropped.empty() ? "'" : ", '") + string(k.str()) + "'";
  t->insert_or_assign(parts.back(), std::move(*parsed.get("v")));
  // An inflow's rate is Q or schedule, two spellings of one thing: a --set of one replaces
  // the other, as a --set replaces any value.
  if (parts[0] == "inflow" && parts.size() == 3 && (parts[2] == "Q" || parts[2] == "schedule"))
    t->erase(parts[2] == "Q" ? "schedule" : "Q");
  if (dropped.empty()) return "";
  return fmt::format("{}: {}{}: replaces the table '{}' whole, so its {} no longer hold{} the value{} {} had (a "
                     "default takes the place, or an error where one is required); to change single keys: "
                     "--set {}.<key>=value",
                     file, kOverrideTag, text, key, dropped, dropped.find(',') == string::npos ? "s" : "",
                     dropped.find(',') == string::npos ? "" : "s", dropped.find(',') == string::npos ? "it" : "they",
                     key);
}

// A case path whose name says it is another kind of file (a particle file, a snapshot), for
// the TOML error it gives: its own message ("expected '='") does not say what went wrong.
string not_a_case_hint(const string& path) {
  string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  if (ext == ".vtu" || ext == ".pvd")
    return fmt::format(" ({} is named like a run's snapshot: `pfsph export` and `pfsph analyze` read "
                       "snapshots; a case file is TOML, docs/case-format.md)", path);
  if (ext == ".data" || ext == ".lmp" || ext == ".lammps" || ext == ".dat" || ext == ".csv" || ext == ".xyz")
    return fmt::format(" ({} is named like a particle file: a case file is TOML, docs/case-format.md, and "
                       "reads a particle file through a body with shape = \"file\", \"Particle files\"; "
                       "`pfsph export` of such a case writes its particles in another format)", path);
  return "";
}

toml::table parse_file(const string& path) {
  // (the type checked before toml++ opens it: the open of a FIFO waits for a writer)
  if (const string why = unreadable_file_reason(path); !why.empty())
    throw CaseError(fmt::format("{}: cannot open the case file: {}", path, why));
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw CaseError(fmt::format("{}:{}:{}: TOML syntax error: {}{}", path, e.source().begin.line,
                                e.source().begin.column, e.description(), not_a_case_hint(path)));
  }
}

// ---------------------------------------------------------------- sections

const std::vector<string> kDomainKeys = {"lo", "hi", "periodic", "escape"};

// A box's corners: hi > lo on every axis (but `free_axis`, unused by the shape), else the
// error names the table's hi.
void require_box(const Table& t, const Vec3& lo, const Vec3& hi, int free_axis = -1) {
  for (int a = 0; a < 3; ++a)
    if (!(hi[a] > lo[a]) && a != free_axis)
      t.fail("hi", fmt::format("expected hi > lo on every axis, got hi = [{}, {}, {}] with lo = [{}, {}, {}]", hi.x,
                               hi.y, hi.z, lo.x, lo.y, lo.z));
}

void read_domain(const Table& top, CaseConfig& c) {
  Table t = top.sub("domain", kDomainKeys);
  c.lo = t.vec3("lo", std::nullopt, "lower corner, m");
  c.hi = t.vec3("hi", std::nullopt, "upper corner, m");
  require_box(t, c.lo, c.hi);
  t.bool3("periodic", c.periodic);
  c.escape = t.text("escape", "stop", {"stop", "remove"});
}

void check_periodic_lattice(const Table& top, const CaseConfig& c) {
  Table t = top.sub("domain", kDomainKeys);
  // The lattice must tile across a periodic boundary, or the images would overlap or gap.
  for (int a = 0; a < 3; ++a) {
    if (!c.periodic[a]) continue;
    double n = (c.hi[a] - c.lo[a]) / c.dx;
    if (std::abs(n - std::round(n)) > 1e-6)
      t.fail("hi", fmt::format("axis {} is periodic, so hi - lo = {} must be a multiple of "
                               "particles.dx = {} (it is {} dx)",
                               "xyz"[a], c.hi[a] - c.lo[a], c.dx, n));
  }
}

// A periodic axis at least as long as the search radius: each particle then meets every
// neighbour, and every neighbour's periodic image, that one image on either side holds (the
// halo makes those); a shorter period would need images of images, and the density and
// forces would miss them.
void check_periodic_length(const Table& top, const CaseConfig& c) {
  Table t = top.sub("domain", kDomainKeys);
  const double cut = c.h * (1.0 + c.skin);
  for (int a = 0; a < 3; ++a)
    if (c.periodic[a] && c.hi[a] - c.lo[a] < cut)
      t.fail("hi", fmt::format("axis {} is periodic with hi - lo = {} m, shorter than the neighbour "
                               "search radius h (1 + run.skin) = {} m: expected a period of at least "
                               "that ({} dx)",
                               "xyz"[a], c.hi[a] - c.lo[a], cut, std::ceil(cut / c.dx - 1e-9)));
}

// Above this h/dx the warning below: 6 dx gives 905 neighbours, 5.3 times the 170 of 3.42 dx.
constexpr double kManyNeighboursH = 6.0;

void read_particles(const Table& top, CaseConfig& c) {
  Table t = top.sub("particles", {"dx", "h", "h_factor", "rho0"});
  c.dx = t.number("dx", std::nullopt, Sign::positive, "lattice spacing, m");
  const bool has_h = t.get("h") != nullptr, has_factor = t.get("h_factor") != nullptr;
  if (has_h && has_factor) t.fail_both("h", "h_factor", "give either h or h_factor, not both");
  // The kernel vanishes at r = h: at h = dx the nearest lattice neighbours, at distance dx,
  // do not count, and no particle interacts with any other.
  if (has_factor) {
    double f = t.number("h_factor", std::nullopt, Sign::positive, "h = h_factor * dx");
    if (!(f > 1))
      t.fail("h_factor", fmt::format("expected h_factor > 1 (h > dx: the kernel vanishes at r = h, so at "
                                     "h = dx a particle has no neighbour; typically 3.42), got {}",
                                     f));
    c.h = f * c.dx;
  } else {
    c.h = t.number("h", std::nullopt, Sign::positive, "kernel support radius, m; or h_factor = h/dx instead");
    if (!(c.h > c.dx * (1 + 1e-9)))
      t.fail("h", fmt::format("expected h > dx (kernel support radius, m; dx = {}; the kernel vanishes "
                              "at r = h, so at h = dx a particle has no neighbour; typically 3.42 dx), "
                              "got {}",
                              c.dx, c.h));
  }
  if (c.h < 2 * c.dx) {
    // (the lattice sites other than its own within h of a particle)
    const double q = c.h / c.dx;
    const int m = int(std::ceil(q));
    int neighbours = 0;
    for (int i = -m; i <= m; ++i)
      for (int j = -m; j <= m; ++j)
        for (int k = -m; k <= m; ++k)
          if ((i || j || k) && double(i * i + j * j + k * k) < q * q) ++neighbours;
    c.warnings.push_back(fmt::format(
        "{}: particles.{} gives h = {:.3g} dx: a particle of the lattice has only {} neighbours "
        "within h, too few for the SPH sums (h = 3.42 dx, as in the dissertation, gives 170; "
        "below 2 dx the density and forces are crude and a run tends to go unstable)",
        c.file, has_factor ? "h_factor" : "h", q, neighbours));
  } else if (c.h > kManyNeighboursH * c.dx) {
    // A step costs about the number of neighbours: (h/dx)^3 rises fast (often dx changed
    // without h), and a run or check then seems to hang.
    const double q = c.h / c.dx, neighbours = 4.0 / 3.0 * kPi * q * q * q;
    const double times = std::pow(q / 3.42, 3);  // (the sphere's volume against h = 3.42 dx's)
    c.warnings.push_back(fmt::format(
        "{}: particles.{} gives h = {:.3g} dx: a particle has about {:.3g} neighbours within h, "
        "{} times as many as at h = 3.42 dx (the dissertation's 170), and a step costs about "
        "that many times as much{}",
        c.file, has_factor ? "h_factor" : "h", q, neighbours,
        times >= 10 ? fmt::format("{:.0f}", times) : fmt::format("{:.2g}", times),
        has_factor ? "" : " (did particles.dx change without particles.h? h_factor = 3.42 follows dx)"));
  }
  c.rho0 = t.number("rho0", 1000.0, Sign::positive, "reference density, kg/m^3");
}

// The lattice the builder lays over the domain (Lattice, geometry/lattice.cpp), counted in
// double before any integer holds it: a domain of 1e300 m or a dx of 1e-300 m would
// overflow the site indices.
constexpr double kMaxDomainSites = 1099511627776.0;  // 2^40
void check_domain_sites(const Table& top, const CaseConfig& c) {
  double n[3], sites = 1;
  for (int a = 0; a < 3; ++a) {
    n[a] = std::max(1.0, std::floor((c.hi[a] - c.lo[a]) / c.dx + 0.5 - 1e-9));
    sites *= n[a];
  }
  if (sites <= kMaxDomainSites) return;
  // (blame particles.dx where a --set changed it and not the domain: the user's latest word)
  const toml::node* ndx = top.get("particles.dx");
  const toml::node* nhi = top.get("domain.hi");
  auto from_set = [](const toml::node* nd) {
    return nd && nd->source().path && nd->source().path->starts_with(kOverrideTag);
  };
  const bool blame_dx = from_set(ndx) && !from_set(nhi);
  const string msg = fmt::format(
      "the domain of {:.3g} x {:.3g} x {:.3g} m holds {:.3g} lattice sites ({:.3g} x {:.3g} x {:.3g}) "
      "at particles.dx = {} m, more than the 2^40 (1.1e12) the builder handles: expected a domain "
      "closer to the bodies or a larger particles.dx (both in m)",
      c.hi.x - c.lo.x, c.hi.y - c.lo.y, c.hi.z - c.lo.z, sites, n[0], n[1], n[2], c.dx);
  if (blame_dx) top.sub("particles", {"dx", "h", "h_factor", "rho0"}).fail("dx", msg);
  top.sub("domain", kDomainKeys).fail("hi", msg);
}

void read_fluid(const Table& top, CaseConfig& c) {
  Table t = top.sub("fluid", {"c", "gamma", "mu", "s_ff", "pressure_floor"});
  c.c = t.scheduled("c", c.navier_stokes ? std::nullopt : std::optional<double>(1.0), Sign::positive,
                    "speed of sound, m/s", c.c_schedule);
  c.gamma = t.number("gamma", 7.0, Sign::positive, "EOS exponent");
  c.mu = t.scheduled("mu", 1.296e-3, Sign::non_negative, "dynamic viscosity, Pa s", c.mu_schedule);
  if (t.get("pressure_floor")) {
    c.pressure_floor = t.number("pressure_floor", std::nullopt, Sign::any, "lowest EOS pressure, Pa");
    // A floor above the Tait EOS's scale B = rho0 c^2 / gamma raises the pressure of water at
    // rest (0 at rho0) to a background pressure larger than any the EOS gives up to twice
    // rho0's compression: it has no meaning as a floor (the largest c of a schedule counts).
    double c_max = c.c;
    for (const auto& pt : c.c_schedule) c_max = std::max(c_max, pt.second);
    const double scale = c.rho0 * c_max * c_max / c.gamma;
    if (c.pressure_floor > scale)
      t.fail("pressure_floor",
             fmt::format("expected a floor of at most the EOS scale B = particles.rho0 fluid.c^2 / "
                         "fluid.gamma = {:.6g} Pa (0 or a negative pressure is the usual floor), got {}",
                         scale, c.pressure_floor));
  }
  c.s_ff = t.scheduled("s_ff", 0.0, Sign::non_negative, "fluid-fluid pairwise-force strength, N",
                       c.s_ff_schedule);
}

// Calls f(Table) for each entry of an array of tables [[name]]; f checks the keys once it
// has read the entry's name (so that messages can use it).
template <class F>
void for_each_entry(const Table& top, const string& file, const char* name,
                    const std::vector<string>& keys, F f) {
  const toml::node* n = top.get(name);
  if (!n) return;
  const toml::array* arr = n->as_array();
  if (!arr || !arr->is_array_of_tables())
    top.expected(name, fmt::format("an array of tables ([[{}]] sections)", name));
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::table* et = (*arr)[i].as_table();
    f(Table(file, et, fmt::format("{}[{}]", name, i + 1),
            static_cast<int>(et->source().begin.line), keys));
  }
}

// Reads `name`, checks it can be used in a dotted override key and is unique, and renames
// the table's path to "<array>.<name>".
string read_name(Table& t, const char* array, std::vector<string>& seen) {
  string name = t.text("name", std::nullopt);
  if (!is_identifier(name))
    t.fail("name", fmt::format("expected a name of letters, digits, '_' or '-', got \"{}\"",
                               name));
  if (std::find(seen.begin(), seen.end(), name) != seen.end())
    t.fail("name", fmt::format("another [[{}]] is already named \"{}\"", array, name));
  // A particle file's type label "fluid" (and a types table's value "fluid") means fluid: a
  // material of that name could not be told from it (an export read back would make its
  // solids fluid).
  if (string_view(array) == "material" && name == "fluid")
    t.fail("name", "\"fluid\" is reserved: particle files and types tables use it for fluid "
                   "particles; expected another name for the material");
  seen.push_back(name);
  t.rename(string(array) + "." + name);
  t.check_keys();
  return name;
}

// The Richards parameters of a porous [[material]] (spec §4, physics/richards.hpp).
// Where a porous material's keys are written ("file:line", "material.<name>.<key>"), for the
// checks that need gravity (check_porous_ranges).
struct PorousKeyPlaces {
  std::pair<string, string> S_s, vg_alpha, K_s;
};

// The largest van Genuchten n taken (read_porous_material).
constexpr double kMaxVgN = 100;

void read_porous_material(const Table& t, SolidMaterial& m, std::vector<string>& warnings,
                          PorousKeyPlaces& places) {
  // (one message for both ends of the range: 0 and 40 are the same mistake)
  m.theta_s = t.number("theta_s", std::nullopt, Sign::any, "saturated water content (porosity), 0..1");
  if (!(m.theta_s > 0 && m.theta_s <= 1)) t.expected("theta_s", "a number in (0, 1] (saturated water content, porosity)");
  m.theta_r = t.number("theta_r", 0.0, Sign::non_negative, "residual water content, 0 <= theta_r < theta_s");
  if (m.theta_r >= m.theta_s)
    t.fail("theta_r", fmt::format("expected theta_r < theta_s = {}, got {}", m.theta_s, m.theta_r));
  const toml::node* k = t.get("K_s");
  if (k && k->is_array()) {
    const Vec3 v = t.vec3("K_s", std::nullopt, "diagonal saturated conductivity Kx, Ky, Kz, m/s");
    for (int a = 0; a < 3; ++a) m.K_s[a] = v[a];
    const double lo = std::min({v.x, v.y, v.z}), sum = v.x + v.y + v.z;
    if (!(lo > 0))
      t.expected("K_s", "a positive number or an array of 3 positive numbers (saturated conductivity, m/s)");
    // The pair projection needs K'a = (5 Ka - sum K)/2 > 0 (physics/richards.hpp).
    if (!(5 * lo > sum))
      t.fail("K_s", fmt::format("anisotropy too strong for the SPH pair operator: it needs 5 min(K) > "
                                "Kx + Ky + Kz, got [{}, {}, {}]",
                                v.x, v.y, v.z));
  } else {
    const double v = t.scheduled("K_s", std::nullopt, Sign::positive,
                                 "saturated conductivity, m/s; or [Kx, Ky, Kz], which cannot vary in time: a "
                                 "schedule's values are numbers", m.K_s_schedule);
    m.K_s[0] = m.K_s[1] = m.K_s[2] = v;
  }
  // A K_s no soil or rock has (clean gravel reaches about 1 m/s) is a unit slip, m/day or cm/s
  // for m/s, more likely than a case: it also makes the Richards step tiny.
  double k_most = std::max({m.K_s[0], m.K_s[1], m.K_s[2]});
  for (const auto& pt : m.K_s_schedule) k_most = std::max(k_most, pt.second);
  if (k_most > 1.0)
    warnings.push_back(fmt::format(
        "{}: key '{}': a saturated conductivity of {:g} m/s is more than any soil's or rock's (clean gravel "
        "reaches about 1 m/s, sandstones 1e-10 to 1e-5 m/s), and its Richards step is short to match: K_s is "
        "in m/s (from m/day divide by 86400, from cm/s by 100)",
        t.where("K_s"), t.key("K_s"), k_most));
  m.S_s = t.number("S_s", std::nullopt, Sign::positive,
                   "specific storage, 1/Pa; must be positive: a saturated particle needs a capacity");
  m.vg_alpha = t.number("vg_alpha", std::nullopt, Sign::positive, "van Genuchten alpha, 1/m");
  m.vg_n = t.number("vg_n", std::nullopt, Sign::positive, "van Genuchten n > 1");
  if (!(m.vg_n > 1)) t.expected("vg_n", "a number > 1 (van Genuchten n; m = 1 - 1/n)");
  // Soils and rocks have n from about 1.05 to 10 (uniform sands and glass beads reach 15 to
  // 20). A larger n makes the retention curve a step whose dry side has no capacity (at
  // psi = -3.8 m, alpha = 1/m the Richards step is 6.5e-13 s at n = 20 and 0 s at n = 100,
  // which the time-step check refuses), and from about 1e16 on m = 1 - 1/n rounds to 1, which
  // every check passed and a run turned into nonsense (a negative water_carried).
  if (m.vg_n > kMaxVgN)
    t.fail("vg_n", fmt::format("expected a van Genuchten n from 1 to {:g} (soils and rocks have about 1.05 to 10, "
                               "uniform sands up to about 20; beyond {:g} the retention curve is a step the "
                               "Richards stage cannot follow), got {:g}",
                               kMaxVgN, kMaxVgN, m.vg_n));
  places.S_s = {t.where("S_s"), t.key("S_s")};
  places.vg_alpha = {t.where("vg_alpha"), t.key("vg_alpha")};
  places.K_s = {t.where("K_s"), t.key("K_s")};
}

// A porous material's derived storage, capacity and conductivity over the heads a case holds
// (|psi| <= 1e6 m), which the snapshots carry as Float32 (theta, storage) and the Richards
// exchange as Float32 conductivities: finite there, or the key that makes them overflow is
// refused (S_s = 1e308 gave a storage of -inf, and series.csv's step 0 water_matrix = -inf).
// Needs rho0 and gravity, read after the materials.
void check_porous_ranges(const CaseConfig& c, const std::vector<PorousKeyPlaces>& places) {
  constexpr double kFloatMax = double(std::numeric_limits<float>::max());
  const double head = -RichardsMaterial::kPsiMin, rho_g = c.rho0 * norm(c.g);
  auto fail = [](const std::pair<string, string>& at, const string& msg) {
    throw CaseError(fmt::format("{}: key '{}': {}", at.first, at.second, msg));
  };
  for (std::size_t k = 0; k < c.materials.size() && k < places.size(); ++k) {
    const SolidMaterial& m = c.materials[k];
    if (!m.porous) continue;
    // The elastic storage rho0 |g| S_s G(psi), |G(psi)| <= |psi|; a positive head's storage is
    // Theta_s + rho0 |g| S_s psi.
    const double rg = rho_g * m.S_s;
    if (!(rg * head <= kFloatMax))
      fail(places[k].S_s,
           fmt::format("S_s = {:g} 1/Pa gives rho0 |g| S_s = {:g} 1/m, whose storage over the heads' range "
                       "(|psi| up to {:g} m) reaches {:g}, beyond the {:.3g} that the snapshots' Float32 water "
                       "arrays hold (series.csv's water_matrix would be infinite): expected a specific storage "
                       "per pascal (rocks and soils about 1e-11 to 1e-6 1/Pa)",
                       m.S_s, rg, head, rg * head, kFloatMax));
    // C_m = alpha m/(1-m) (Theta_s - Theta_r) Se^(1/m) (1 - Se^(1/m))^m <= alpha (n - 1) (Theta_s - Theta_r)
    const double cm = m.vg_alpha * (m.vg_n - 1.0) * (m.theta_s - m.theta_r);
    if (!(cm + rg <= kFloatMax))
      fail(places[k].vg_alpha,
           fmt::format("vg_alpha = {:g} 1/m gives a water capacity dW/dpsi of up to {:g} 1/m (alpha (n - 1) "
                       "(theta_s - theta_r) with vg_n = {:g}), beyond the {:.3g} a Float32 holds: expected an "
                       "alpha of a soil or rock (about 0.01 to 100 1/m)",
                       m.vg_alpha, cm, m.vg_n, kFloatMax));
    // The pair conductivity K' = (5 K_a - sum K)/2 <= 2.5 max K, carried as Float32.
    double k_most = std::max({m.K_s[0], m.K_s[1], m.K_s[2]});
    for (const auto& pt : m.K_s_schedule) k_most = std::max(k_most, pt.second);
    if (!(5.0 * k_most <= kFloatMax))
      fail(places[k].K_s, fmt::format("K_s = {:g} m/s: the Richards exchange's pair conductivity (up to 2.5 K_s, "
                                      "Float32) would be infinite: expected a conductivity in m/s (soils and "
                                      "rocks below about 1 m/s)",
                                      k_most));
  }
}

// The keys of a body's initial water and constant head.
constexpr const char* kBodyWaterKeys[] = {"theta", "psi", "psi_gradient", "psi_origin", "fixed_head",
                                          "free_drainage"};

// Initial water and constant head of a solid body (keys theta, psi, psi_gradient,
// psi_origin, fixed_head); only porous materials take them.
void read_body_water(const Table& t, const SolidMaterial& m, BodyWater& w) {
  if (!m.porous) {
    for (const char* k : kBodyWaterKeys)
      if (t.get(k))
        t.fail(k, fmt::format("only used with a porous material (material \"{}\" is impermeable)", m.name));
    return;
  }
  w.given = true;
  const bool has_theta = t.get("theta") != nullptr;
  if (has_theta) {
    for (const char* k : {"psi", "psi_gradient", "psi_origin"})
      if (t.get(k)) t.fail_both("theta", k, "give either theta or psi (with psi_gradient, psi_origin), not both");
    w.theta_given = true;
    w.theta = t.number("theta", std::nullopt, Sign::positive, "initial water content");
    if (!(w.theta > m.theta_r && w.theta <= m.theta_s))
      t.fail("theta", fmt::format("expected theta_r < theta <= theta_s of material \"{}\" ({} < theta <= {}), "
                                  "got {}",
                                  m.name, m.theta_r, m.theta_s, w.theta));
    // Its head must be a number: a theta within rounding of theta_r gives -infinity.
    {
      const double head =
          VanGenuchten::make(m.theta_s, m.theta_r, m.vg_alpha, m.vg_n).psi_of_theta(w.theta);
      // The head is -(Se^(-1/m) - 1)^(1/n) / alpha, m = 1 - 1/n: huge where ln(1/Se) is (theta
      // near theta_r) or where 1/m is (n near 1); the larger factor is the one to name.
      const double se = (w.theta - m.theta_r) / (m.theta_s - m.theta_r), vg_m = 1.0 - 1.0 / m.vg_n;
      const bool n_cause = 1.0 / vg_m > -std::log(se);
      const string n_why =
          n_cause ? fmt::format("because vg_n = {} of material \"{}\" is so close to 1 (m = 1 - 1/n = {:.3g}, "
                                "and Se^(-1/m) is huge even at Se = {:.3g})",
                                m.vg_n, m.name, vg_m, se)
                  : "";
      if (!std::isfinite(head)) {
        if (n_cause)
          t.fail("theta", fmt::format("theta = {} gives a pressure head of -infinity {}: expected a vg_n "
                                      "further from 1 (material.{}.vg_n)",
                                      w.theta, n_why, m.name));
        t.fail("theta", fmt::format("theta = {} is so close to theta_r = {} that its pressure head "
                                    "is -infinity: expected a larger theta (or give psi)",
                                    w.theta, m.theta_r));
      }
      if (head < RichardsMaterial::kPsiMin)
        t.fail("theta", fmt::format("theta = {} gives a pressure head of {:.4g} m, below the {:.0e} m "
                                    "the engine resolves (heads below are clamped){}: expected a {}",
                                    w.theta, head, RichardsMaterial::kPsiMin, n_cause ? ", " + n_why : "",
                                    n_cause ? fmt::format("vg_n further from 1 (material.{}.vg_n)", m.name)
                                            : string("larger theta")));
    }
  } else {
    if (!t.get("psi"))
      t.expected("psi", "a number (initial pressure head, m) or a theta key: a porous body needs its initial water");
    w.psi = t.scheduled("psi", std::nullopt, Sign::any, "pressure head at psi_origin, m",
                        w.psi_schedule);
    // (heads beyond +-1e6 m: below -1e6 the engine clamps, above it is no water a matrix holds)
    const double psi_limit = -RichardsMaterial::kPsiMin;
    // The offending value: a schedule's first point outside (w.psi is its value at t = 0).
    std::optional<std::pair<double, double>> bad;
    for (const auto& pt : w.psi_schedule)
      if (!bad && !(std::abs(pt.second) <= psi_limit)) bad = pt;
    if (bad || (w.psi_schedule.empty() && !(std::abs(w.psi) <= psi_limit)))
      t.fail("psi", fmt::format("expected a pressure head from {:.0e} to {:.0e} m (heads below are "
                                "clamped to the lower bound), got {}",
                                -psi_limit, psi_limit,
                                bad ? fmt::format("{} m at t = {} s (a point of its schedule)", bad->second, bad->first)
                                    : fmt::format("{}", w.psi)));
    w.psi_gradient = t.vec3("psi_gradient", Vec3{}, "head gradient, m/m");
    w.psi_origin = t.vec3("psi_origin", Vec3{}, "point where the head is psi, m");
  }
  w.fixed_head = t.boolean("fixed_head", false);
  w.free_drainage = t.boolean("free_drainage", false);
  if (w.fixed_head && w.free_drainage)
    t.fail_both("fixed_head", "free_drainage",
                "a boundary body either holds its head (fixed_head) or lets water drain at the unit "
                "gradient (free_drainage), not both");
  // A free body's psi is only its start; a held one may follow psi(t).
  if (!w.psi_schedule.empty() && !w.fixed_head)
    t.fail("psi", w.free_drainage
                      ? "a free-drainage body's head follows the matrix next to it: psi is only its "
                        "initial head, not a schedule (a head that varies in time needs fixed_head = true)"
                      : "a head that varies in time needs fixed_head = true (the psi of a free body is "
                        "only its initial head)");
}

void read_materials(const Table& top, CaseConfig& c, std::vector<PorousKeyPlaces>& places) {
  std::vector<string> seen;
  const std::vector<string> porous_keys = {"theta_s", "theta_r", "K_s", "S_s", "vg_alpha", "vg_n"};
  std::vector<string> keys = {"name", "s_sf", "porous"};
  keys.insert(keys.end(), porous_keys.begin(), porous_keys.end());
  for_each_entry(top, c.file, "material", keys, [&](Table t) {
    SolidMaterial m;
    m.name = read_name(t, "material", seen);
    m.s_sf = t.scheduled("s_sf", 0.0, Sign::non_negative, "solid-fluid pairwise-force strength, N",
                         m.s_sf_schedule);
    m.porous = t.boolean("porous", false);
    if (!m.porous)
      for (const auto& k : porous_keys)
        if (t.get(k)) t.fail(k, "only used with porous = true (this material is impermeable)");
    places.emplace_back();
    if (m.porous) read_porous_material(t, m, c.warnings, places.back());
    c.materials.push_back(m);
  });
  if (c.materials.size() > 65535) top.fail("material", "at most 65535 materials");
}

constexpr double kMaxWallOmega = 10;

const std::vector<string> kPhysicsKeys = {"pairwise_force", "wall_treatment", "wall_omega", "wall_velocity",
                                          "wall_penetration", "navier_stokes", "richards_dt_safety",
                                          "richards_pair_conductivity", "richards_every"};

void read_physics(const Table& top, CaseConfig& c) {
  Table t = top.sub("physics", kPhysicsKeys);
  c.pairwise_force = t.boolean("pairwise_force", true);
  c.wall_treatment = t.boolean("wall_treatment", true);
  c.wall_omega = t.scheduled("wall_omega", 1.0, Sign::non_negative, "push-back distance factor",
                             c.wall_omega_schedule);
  {
    // The push-back is omega dx (1 - phi/0.5), at most omega dx a step: the spec's omega is 1,
    // and beyond a few kernel radii (h = 3.42 dx) it throws the particle out of the water.
    double largest = c.wall_omega;
    for (const auto& pt : c.wall_omega_schedule) largest = std::max(largest, pt.second);
    if (largest > kMaxWallOmega)
      t.fail("wall_omega", fmt::format("expected a push-back distance factor from 0 to {} (the push-back "
                                       "is omega dx (1 - phi/0.5) a step; the spec uses 1), got {}",
                                       kMaxWallOmega, largest));
  }
  const string wall_velocity = t.text("wall_velocity", "invert", {"invert", "approaching", "reflect"});
  c.wall_velocity = wall_velocity == "approaching" ? WallVelocity::approaching
                    : wall_velocity == "reflect"   ? WallVelocity::reflect
                                                   : WallVelocity::invert;
  c.wall_penetration =
      t.text("wall_penetration", "proximity_ratio", {"proximity_ratio", "solid_density"}) == "solid_density"
          ? WallPenetration::solid_density
          : WallPenetration::proximity_ratio;
  c.navier_stokes = t.boolean("navier_stokes", true);
  if (!c.wall_treatment)
    for (const char* k : {"wall_omega", "wall_velocity", "wall_penetration"})
      if (t.get(k))
        c.warnings.push_back(fmt::format("{}: physics.{} has no effect with physics.wall_treatment = false",
                                         c.file, k));
  c.richards_dt_safety = t.number("richards_dt_safety", 0.5, Sign::positive,
                                  "factor on the Richards time-step bound, at most 1");
  if (c.richards_dt_safety > 1)
    t.fail("richards_dt_safety", fmt::format("expected at most 1 (the bound keeps the explicit update "
                                             "monotone and stable; beyond it the stability limit depends "
                                             "on the lattice and h: 1.84 at h = 3.42 dx, 1.39 at 2 dx), got {}",
                                             c.richards_dt_safety));
  const string mean = t.text("richards_pair_conductivity", "arithmetic",
                             {"arithmetic", "harmonic", "geometric", "upstream"});
  c.richards_pair_conductivity = mean == "harmonic"    ? PairConductivity::harmonic
                                 : mean == "geometric" ? PairConductivity::geometric
                                 : mean == "upstream"  ? PairConductivity::upstream
                                                       : PairConductivity::arithmetic;
  if (const toml::node* n = t.get("richards_every"); n && n->is_string()) {
    if (*n->value<string>() != "auto") t.expected("richards_every", "a whole number >= 1 or \"auto\"");
    c.richards_every = CaseConfig::kRichardsEveryAuto;
  } else {
    // (one message for 0, -2 and 2.5 alike)
    const toml::node* n_every = t.get("richards_every");
    if (n_every && !(n_every->is_integer() && *n_every->value<std::int64_t>() >= 1))
      t.expected("richards_every", "a whole number >= 1 or \"auto\" (the Richards stage every N-th step "
                                   "of a coupled run)");
    c.richards_every = t.count("richards_every", 1, "the Richards stage every N-th step");
  }
}

void read_time(const Table& top, CaseConfig& c) {
  Table t = top.sub("time", {"end", "max_steps", "dt", "dt_safety", "stop_when_no_fluid"});
  c.max_steps = t.count("max_steps", 0, "step limit; 0 = none");
  c.t_end = t.number("end", c.max_steps > 0 ? std::optional<double>(0.0) : std::nullopt,
                     c.max_steps > 0 ? Sign::non_negative : Sign::positive,
                     "end time, s; needed unless time.max_steps is set");
  if (c.t_end <= 0 && c.max_steps == 0)
    t.expected("end", "a positive number (end time, s) unless time.max_steps is set");
  if (const toml::node* n = t.get("dt"); n && n->is_string()) {
    if (*n->value<string>() != "auto") t.expected("dt", "a positive number (s) or \"auto\"");
    c.dt_fixed.reset();
  } else if (n) {
    c.dt_fixed = t.scheduled("dt", std::nullopt, Sign::positive, "fixed time step, s; or \"auto\"",
                             c.dt_schedule);
  }
  c.dt_safety = t.number("dt_safety", 1.0, Sign::positive, "factor on the time-step limits");
  // (an imbibing droplet: the matrix alone goes on after its last particle, at the fluid's
  // time step, which the answer to "when is it absorbed" does not need)
  c.stop_when_no_fluid = t.boolean("stop_when_no_fluid", false);
  if (c.stop_when_no_fluid && !c.navier_stokes)
    t.fail("stop_when_no_fluid", "expected false with physics.navier_stokes = false: a Richards-only run has no "
                                 "fluid particles to run out of");
  // The limits of Chapter 3.2 are the stable step (the acoustic one holds its own Courant
  // factor 0.25): a factor above 1 steps past them.
  if (c.dt_safety > 1)
    t.fail("dt_safety", fmt::format("expected a factor in (0, 1] on the time-step limits of Chapter 3.2 "
                                    "(they are the stable step; above 1 steps past them), got {}",
                                    c.dt_safety));
}

// "auto" where the viscous limit is the smallest of the case's (a fluid far more viscous than
// water): as printed (Eq. 3.20c, spec §3) rho h^2/(9 mu) = (h/3)^2/nu is 8 times Morris et
// al.'s 0.125 (h/3)^2/nu, and at a time.dt_safety above 0.25 such a run gains spurious speeds
// (a resting block at mu = 10 Pa s: 0.09 m/s after 300 steps at 1, 0.009 at 0.5, the
// settling's 0.002 at 0.25; docs/case-format.md, [time]).
void warn_viscous_auto(CaseConfig& c) {
  if (c.dt_fixed || !c.navier_stokes || !(c.dt_safety > 0.25)) return;
  std::vector<double> times{0.0};
  for (const TimeSeries* s : {&c.c_schedule, &c.mu_schedule})
    for (const auto& pt : *s) times.push_back(pt.first);
  auto at = [](const TimeSeries& s, double fixed, double t) { return s.empty() ? fixed : piecewise_linear(s, t); };
  for (const double t : times) {
    const TimeStepLimits lim{c.h, at(c.c_schedule, c.c, t), at(c.mu_schedule, c.mu, t), 1.0};
    if (!(lim.viscous(c.rho0) < lim.acoustic())) continue;
    c.warnings.push_back(fmt::format(
        "{}: the viscous limit rho0 h^2/(9 mu) = {:.4g} s is below the acoustic one ({:.4g} s) at fluid.mu = {:.4g} Pa s{}: "
        "as printed (Eq. 3.20c) it is 8 times Morris et al.'s 0.125 (h/3)^2/nu, and at time.dt_safety = {:g} a run "
        "limited by it gains spurious speeds; time.dt_safety = 0.25 or less keeps it stable (docs/case-format.md, [time])",
        c.file, lim.viscous(c.rho0), lim.acoustic(), lim.mu,
        c.c_schedule.empty() && c.mu_schedule.empty() ? "" : fmt::format(" (t = {:.4g} s of the schedules)", t),
        c.dt_safety));
    return;
  }
}

// A fixed time step above the Navier-Stokes limits that the case alone sets (Chapter 3.2,
// physics/timestep.hpp: the acoustic one and the viscous one at rho0; the force limit needs
// the accelerations, which only a run has) goes unstable within a few steps.
void warn_fixed_dt(CaseConfig& c) {
  if (!c.dt_fixed || !c.navier_stokes) return;
  // With schedules of dt, c or mu: the worst time among their points and the midpoints
  // between them (a product of two linear pieces peaks inside one only when both change).
  std::vector<double> times{0.0};
  for (const TimeSeries* s : {&c.dt_schedule, &c.c_schedule, &c.mu_schedule})
    for (const auto& pt : *s) times.push_back(pt.first);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  for (std::size_t k = 0, n = times.size(); k + 1 < n; ++k) times.push_back(0.5 * times[k] + 0.5 * times[k + 1]);
  auto at = [](const TimeSeries& s, double fixed, double t) { return s.empty() ? fixed : piecewise_linear(s, t); };
  double worst = 0, dt = 0, limit = 0, when = 0;
  bool by_acoustic = true;
  for (const double t : times) {
    const TimeStepLimits lim{c.h, at(c.c_schedule, c.c, t), at(c.mu_schedule, c.mu, t), 1.0};
    const double acoustic = lim.acoustic(), viscous = lim.viscous(c.rho0);
    const double d = at(c.dt_schedule, *c.dt_fixed, t), l = std::min(acoustic, viscous);
    if (d / l > worst) {
      worst = d / l;
      dt = d;
      limit = l;
      when = t;
      by_acoustic = acoustic <= viscous;
    }
  }
  const bool varies = !c.dt_schedule.empty() || !c.c_schedule.empty() || !c.mu_schedule.empty();
  if (worst > 1 + 1e-9)
    c.warnings.push_back(fmt::format(
        "{}: time.dt = {:.4g} s is {:.3g} times the {} limit of the Navier-Stokes step, {:.4g} s ({}){}: "
        "a fixed step above it tends to go unstable within a few steps (\"auto\" takes the limits "
        "each step)",
        c.file, dt, worst, by_acoustic ? "acoustic" : "viscous", limit,
        by_acoustic ? "0.25 (h/3)/c from particles.h and fluid.c"
                    : "rho0 h^2/(9 mu) from particles.h, rho0 and fluid.mu",
        varies ? fmt::format(", at t = {:.4g} s of the schedules", when) : ""));
}

void read_run(const Table& top, CaseConfig& c) {
  Table t = top.sub("run", {"skin", "seed", "damping", "decomposition_axis"});
  if (const toml::node* n = t.get("skin"); n && n->is_string()) {
    if (*n->value<string>() != "auto") t.expected("skin", "a number from 0 to 1 (fraction of h) or \"auto\"");
    c.skin_auto = true;
    c.skin = 0.05;
  } else {
    c.skin = t.number("skin", 0.05, Sign::non_negative, "neighbour-search skin, fraction of h, or \"auto\"");
    // (a skin of several h buys nothing and moves the pair positions' float origin away
    // from the particles, which costs their precision)
    if (c.skin > 1.0) t.expected("skin", "a number from 0 to 1 (fraction of h) or \"auto\"");
  }
  c.seed = t.count("seed", 1, "random seed");
  const string axis = t.text("decomposition_axis", "longest", {"longest", "x", "y", "z"});
  c.decomposition_axis = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
  Table d = t.sub("damping", {"until", "rate"});
  c.damping.until = d.number("until", 0.0, Sign::non_negative, "damping active for t < until, s");
  c.damping.rate = d.number("rate", 0.0, Sign::non_negative, "velocity damping rate, 1/s");
}

void read_output(const Table& top, CaseConfig& c) {
  Table t = top.sub("output",
                    {"snapshot_every", "series_every", "checkpoint_every", "solids_every_snapshot"});
  c.snapshot_every = t.number("snapshot_every", 0.0, Sign::non_negative,
                              "snapshot interval, s; 0 = first and last only");
  c.series_every = t.count("series_every", 50, "steps between time-series rows; 0 = the first and last rows only");
  c.checkpoint_every = t.count("checkpoint_every", 5000, "steps; 0 = only at the end");
  c.write_solids_every_snapshot = t.boolean("solids_every_snapshot", true);
}

// Keys that belong to one variant only (a shape, a surface type); given for another variant
// they are almost certainly a mistake, so they are an error rather than silently ignored.
struct VariantKey {
  const char* key;
  std::vector<string> variants;
};

void reject_foreign_keys(Table& t, const char* selector, const string& chosen,
                         const std::vector<VariantKey>& keys) {
  for (const auto& vk : keys) {
    if (!t.get(vk.key)) continue;
    if (std::find(vk.variants.begin(), vk.variants.end(), chosen) == vk.variants.end())
      t.fail(vk.key, fmt::format("only used with {} = {} (this one has {} = \"{}\"{})", selector,
                                 join_quoted(vk.variants), selector, chosen,
                                 t.get(selector) ? "" : ", the default, as it gives none"));
  }
}

void read_surface(const Table& body, SurfaceSpec& s, CaseConfig& c) {
  const double dx = c.dx;
  Table t = body.sub("surface", kSurfaceKeys);
  const std::vector<string> types = {"flat",       "bars",           "blocks",
                                     "sinusoidal", "dual-sinusoidal", "self-affine"};
  s.type = t.text("type", "flat", types);
  s.base = t.number("base", 0.0, Sign::any, "y of the nominal surface top in the local frame, m");
  s.thickness = t.number("thickness", 0.0, Sign::non_negative,
                         "solid depth below the lowest point of the surface, m; 0 = 5 dx");
  s.inclination_deg = t.number("inclination_deg", 0.0, Sign::any, "degrees, -90..90");
  if (std::abs(s.inclination_deg) > 90)
    t.expected("inclination_deg", "a number from -90 to 90 (degrees)");
  const bool rect = s.type == "bars" || s.type == "blocks";
  const bool sine = s.type == "sinusoidal" || s.type == "dual-sinusoidal";
  reject_foreign_keys(t, "type", s.type,
                      {{"H", {"bars", "blocks"}},
                       {"l", {"bars", "blocks"}},
                       {"d", {"bars", "blocks"}},
                       {"bars_along", {"bars"}},
                       {"A", {"sinusoidal", "dual-sinusoidal"}},
                       {"T", {"sinusoidal", "dual-sinusoidal"}},
                       {"zeta", {"self-affine"}},
                       {"delta", {"self-affine"}},
                       {"seed", {"self-affine"}}});
  if (rect) {
    s.H = t.number("H", std::nullopt, Sign::positive, "bar/block height, m");
    s.l = t.number("l", std::nullopt, Sign::positive, "bar/block width, m");
    s.d = t.number("d", std::nullopt, Sign::positive, "gap between bars/blocks, m");
  }
  if (s.type == "bars") s.bars_along = t.text("bars_along", "z", {"x", "z"});
  if (sine) {
    s.A = t.number("A", std::nullopt, Sign::non_negative, "sinusoid magnitude (peak to peak), m");
    s.T = t.number("T", std::nullopt, Sign::positive, "sinusoid period, m");
  }
  // The lattice builds the pattern in whole sites: a size below dx is not resolved (bars
  // lower than a site vanish, narrower ones are a site wide or none), and one that is no
  // whole number of dx is built as whole sites either side of it, irregularly (bars 3 or 5
  // sites apart for a gap of 3.5 dx). Said, not refused: the case may mean it.
  auto resolved = [&](const char* key, double v, const char* what) {
    const double q = v / dx;
    if (q < 1 - 1e-9)
      c.warnings.push_back(fmt::format(
          "{}: key '{}': {} {} = {:g} m is {:.3g} dx, below particles.dx = {:g} m: the lattice cannot resolve it "
          "(the surface built is not the one described)",
          t.where(key), t.key(key), what, key, v, q, dx));
    else if (std::abs(q - std::round(q)) > 1e-6 * q) {
      // (along the surface: with a whole period l + d every bar gets the same sites, else
      // they differ from bar to bar)
      const double period = (s.l + s.d) / dx;
      const bool even = string(key) == "H" || std::abs(period - std::round(period)) <= 1e-6 * period;
      c.warnings.push_back(fmt::format(
          "{}: key '{}': {} {} = {:g} m is {:.4g} dx, not a whole number of particles.dx = {:g} m: the lattice "
          "builds it {} or {} sites {}{}",
          t.where(key), t.key(key), what, key, v, q, dx, std::floor(q), std::ceil(q),
          string(key) == "H" ? "high" : "wide",
          even ? "" : ", unevenly along the surface (l + d is no whole number of dx either)"));
    }
  };
  if (rect) {
    resolved("H", s.H, "the bar/block height");
    resolved("l", s.l, "the bar/block width");
    resolved("d", s.d, "the gap");
  }
  if (sine && s.T < 2 * dx * (1 - 1e-9))
    c.warnings.push_back(fmt::format(
        "{}: key '{}': the period T = {:g} m is {:.3g} dx, below 2 particles.dx: the lattice samples the sinusoid "
        "too coarsely to follow it (the surface built is another, aliased pattern)",
        t.where("T"), t.key("T"), s.T, s.T / dx));
  if (sine && s.A > 0 && s.A < dx * (1 - 1e-9))
    c.warnings.push_back(fmt::format(
        "{}: key '{}': the magnitude A = {:g} m (peak to peak) is {:.3g} dx, below particles.dx: at most one layer "
        "of sites shows its relief",
        t.where("A"), t.key("A"), s.A, s.A / dx));
  if (s.type == "self-affine") {
    const char* zeta_phrase = "a number with 0 < zeta < 1 (Hurst exponent)";
    s.zeta = t.number("zeta", std::nullopt, Sign::any, "Hurst exponent, 0 < zeta < 1");
    if (!(s.zeta > 0 && s.zeta < 1)) t.expected("zeta", zeta_phrase);
    s.delta = t.number("delta", std::nullopt, Sign::positive,
                       "largest displacement from the mean plane, m");
    const toml::node* n = t.get("seed");
    if (!n || !n->is_integer() || *n->value<std::int64_t>() < 0)
      t.expected("seed", "a non-negative integer (random seed of the height field)");
    s.seed = static_cast<std::uint64_t>(*n->value<std::int64_t>());
    s.dx = dx;
  }
  // Default: 5 layers, or the kernel support h in whole layers if that is deeper, so that a
  // fluid particle on the surface sees a full kernel of solid particles below it.
  const double support = std::ceil(c.h / dx - 1e-9) * dx;
  if (s.thickness == 0) s.thickness = std::max(5 * dx, support);
  else if (s.thickness < c.h * (1 - 1e-9))
    c.warnings.push_back(fmt::format(
        "{}: key '{}': a surface {:.4g} m deep is thinner than the kernel support h = {:.4g} m: "
        "water on it sees too few solid particles below (its density and the wall force fall "
        "short) unless another solid body lies under it; the default ({:.4g} m) is at least h",
        t.where("thickness"), t.key("thickness"), s.thickness, c.h, std::max(5 * dx, support)));
}

// A self-affine height field has one node per lattice spacing and is periodic over the
// body's lateral extent, which must therefore be a whole number of spacings.
// On a periodic axis it must not exceed the period: the lattice sites beyond it wrap onto
// those of the other end, and the wall would be two halves of the field folded together.
void check_self_affine_extent(const Table& t, const BodySpec& b, const CaseConfig& c) {
  const double dx = c.dx;
  double nodes[2];
  for (int j = 0; j < 2; ++j) {
    const int a = j == 0 ? 0 : 2;
    const double period = c.hi[a] - c.lo[a];
    if (c.periodic[a] && b.hi[a] - b.lo[a] > period + 1e-6 * dx)
      t.fail("hi", fmt::format("axis {0} is periodic with period {1} m, and the self-affine surface "
                               "spans hi.{0} - lo.{0} = {2} m: its sites beyond one period would "
                               "fold onto the others; expected at most the period",
                               "xyz"[a], period, b.hi[a] - b.lo[a]));
    const double n = (b.hi[a] - b.lo[a]) / dx;
    if (std::abs(n - std::round(n)) > 1e-6 || std::round(n) < 1)
      t.fail("hi", fmt::format("a self-affine surface has one height node per lattice spacing "
                               "and is periodic over the body, so hi.{0} - lo.{0} = {1} must be "
                               "a whole number of particles.dx = {2} (it is {3:.6g} dx)",
                               "xyz"[a], b.hi[a] - b.lo[a], dx, n));
    nodes[j] = std::round(n);
  }
  if (nodes[0] * nodes[1] < 2)
    t.fail("hi", fmt::format("a self-affine surface of one height node has no relief (its zero-mean "
                             "field is 0): expected at least 2 nodes of particles.dx = {} across x or z",
                             dx));
  if (nodes[0] * nodes[1] > double(1 << 27))
    t.fail("hi", fmt::format("a self-affine surface of {} x {} height nodes is too large "
                             "(at most 2^27 nodes)",
                             nodes[0], nodes[1]));
}

// Bars, blocks and sinusoids on a periodic x or z. A surface spanning the axis meets itself
// at the seam (and one longer than the period folds its sites onto the first period's: the
// first claim wins): unless the period is a whole number of the pattern's, two bars merge
// there or one is cut, or the sinusoid kinks: a silent defect under the droplet. Along an
// axis the pattern does not vary on (flat surfaces, bars along it) the seam is harmless.
// Self-affine surfaces: check_self_affine_extent.
void check_surface_periodic_extent(const Table& t, const BodySpec& b, const CaseConfig& c) {
  const SurfaceSpec& s = b.surface;
  const double eps = 1e-6 * c.dx;
  for (int a : {0, 2}) {
    if (!c.periodic[a]) continue;
    const char ax = "xyz"[a];
    const double period = c.hi[a] - c.lo[a], extent = b.hi[a] - b.lo[a];
    // (the axis along which the pattern varies: u is x, w is z)
    const bool carries = s.type == "blocks" || s.type == "dual-sinusoidal" ||
                         (s.type == "sinusoidal" && a == 0) ||
                         (s.type == "bars" && a == (s.bars_along == "x" ? 2 : 0));
    // (a surface a dx or more shorter than the period ends inside the domain: no seam)
    if (!carries || extent <= period - c.dx) continue;
    const bool rect = s.type == "bars" || s.type == "blocks";
    const double pattern = rect ? s.l + s.d : s.T;
    const double n = period / pattern;
    if (std::round(n) >= 1 && std::abs(period - std::round(n) * pattern) <= eps) continue;
    // (what would fit: the whole numbers of patterns either side of n, at least one)
    const double fewer = std::max(1.0, std::floor(n)), more = std::max(1.0, std::ceil(n));
    auto fit = [&](double k) {
      const double p = period / k;
      if (!rect) return fmt::format("T = {:.6g} m ({:g} periods)", p, k);
      return p > s.l ? fmt::format("l + d = {:.6g} m ({:g} patterns, d = {:.6g} m)", p, k, p - s.l)
                     : fmt::format("l + d = {:.6g} m ({:g} patterns)", p, k);
    };
    const string fits = fewer == more ? fit(fewer) : fit(fewer) + " or " + fit(more);
    const string domains = fewer == more ? fmt::format("{:.6g} m", more * pattern)
                                         : fmt::format("{:.6g} or {:.6g} m", fewer * pattern, more * pattern);
    t.fail(rect ? "surface.d" : "surface.T",
           fmt::format("the {0} surface repeats every {1} = {2:.6g} m along {3}, which is periodic with "
                       "period {4} m ([domain] hi.{3} - lo.{3}) and which the surface spans: {5:.6g} "
                       "patterns, so the pattern breaks at the seam ({6}); expected a period that "
                       "is a whole number of {1}: e.g. {7}, a domain period of {8}, a closed {3} "
                       "axis, or a surface at least a dx shorter than the period",
                       s.type, rect ? "l + d" : "T", pattern, ax, period, n,
                       rect ? "two bars or blocks merge there, or one is cut" : "a kink in the sinusoid",
                       fits, domains));
  }
}

// Bars and blocks wider, or gaps longer, than the surface itself along an axis the pattern
// varies on: the pattern starts with a bar at the surface's lower edge, so with l at least the
// extent the surface is all bar top (flat, at `base`: no gap), and with d at least the extent
// it holds one bar and a gap to its edge (no pattern repeats, no second bar). Said, not
// refused: the case may mean it.
void check_surface_pattern_extent(const Table& t, const BodySpec& b, CaseConfig& c) {
  const SurfaceSpec& s = b.surface;
  if (s.type != "bars" && s.type != "blocks") return;
  for (int a : {0, 2}) {
    // (bars along z vary along x, bars along x along z; blocks along both)
    if (s.type == "bars" && a != (s.bars_along == "x" ? 2 : 0)) continue;
    const char ax = "xyz"[a];
    const double extent = b.hi[a] - b.lo[a];
    const string what = s.type == "bars" ? "bar" : "block";
    if (s.l >= extent * (1 - 1e-9))
      c.warnings.push_back(fmt::format(
          "{}: key '{}': the {} width l = {:g} m is at least the surface's extent along {} ({:g} m, hi.{} - lo.{}): "
          "the surface has no gap along {} (one {} top across it{}); expected l + d within the extent",
          t.where("surface.l"), t.key("surface.l"), what, s.l, ax, extent, ax, ax, ax, what,
          s.type == "bars" ? ": a flat surface at base" : ""));
    else if (s.d >= extent * (1 - 1e-9))
      c.warnings.push_back(fmt::format(
          "{}: key '{}': the gap d = {:g} m is at least the surface's extent along {} ({:g} m, hi.{} - lo.{}): the "
          "surface holds one {} (l = {:g} m, at lo.{}) and a gap of {:g} m to its edge, no second {} (the pattern "
          "does not repeat); expected l + d within the extent",
          t.where("surface.d"), t.key("surface.d"), s.d, ax, extent, ax, ax, what, s.l, ax, extent - s.l, what));
  }
}

// Reads a non-negative integer seed (a required key unless `def` is given).
std::uint64_t read_seed(const Table& t, const char* key, std::optional<std::uint64_t> def) {
  const toml::node* n = t.get(key);
  if (!n && def) return *def;
  if (!n || !n->is_integer() || *n->value<std::int64_t>() < 0)
    t.expected(key, "a non-negative integer (random seed of the height field)");
  return static_cast<std::uint64_t>(*n->value<std::int64_t>());
}

// [body.fracture]: see FractureSpec (case_config.hpp) and docs/case-format.md.
void read_fracture(const Table& body, FractureSpec& f, const CaseConfig& c) {
  Table t = body.sub("fracture", kFractureKeys);
  f.origin = t.vec3("origin", std::nullopt, "lower corner of the aperture, m");
  f.width = t.number("width", std::nullopt, Sign::positive, "extent along x, across the flow, m");
  f.length = t.number("length", std::nullopt, Sign::positive, "extent along the flow, m");
  f.aperture = t.number("aperture", std::nullopt, Sign::positive,
                        "distance between the nominal wall planes, m");
  // Default: the kernel support h rounded up to whole lattice layers, so that a fluid
  // particle at the wall sees a full kernel of solid particles.
  const double layers = std::ceil(c.h / c.dx - 1e-9);
  f.thickness = t.number("thickness", layers * c.dx, Sign::positive,
                         "solid depth of each wall below its lowest point (backing = \"flat\") or below its "
                         "surface (\"follow\"), m");
  f.backing = t.text("backing", "flat", {"flat", "follow"});
  if (f.thickness < c.h * (1 - 1e-9))
    t.fail("thickness", fmt::format("expected at least h = {} (a wall must be one kernel support "
                                    "deep), got {}",
                                    c.h, f.thickness));
  f.inclination_deg = t.number("inclination_deg", 0.0, Sign::any, "degrees from the vertical");
  if (std::abs(f.inclination_deg) > 90)
    t.expected("inclination_deg", "a number from -90 to 90 (degrees from the vertical)");
  f.walls = t.text("walls", "mated", {"mated", "independent"});
  // Mated walls: every column across the gap has b/dx free sites; below one dx the gap is a
  // patchwork of isolated sites, not an aperture.
  if (f.walls == "mated" && f.aperture < c.dx * (1 - 1e-9))
    t.fail("aperture", fmt::format("expected an aperture of at least particles.dx = {} m (mated walls: "
                                   "every column across the gap holds aperture / dx free sites; "
                                   "below dx the gap is isolated single sites), got {}",
                                   c.dx, f.aperture));
  reject_foreign_keys(t, "walls", f.walls,
                      {{"facing_roughness", {"independent"}}, {"facing_seed", {"independent"}}});
  f.roughness = t.text("roughness", "flat", {"flat", "self-affine"});
  f.facing_roughness = f.walls == "mated"
                           ? f.roughness
                           : t.text("facing_roughness", f.roughness, {"flat", "self-affine"});
  const bool rough = f.roughness == "self-affine" || f.facing_roughness == "self-affine";
  if (!rough)
    for (const char* k : {"zeta", "delta", "seed"})
      if (t.get(k)) t.fail(k, "only used when a wall has roughness = \"self-affine\"");
  if (rough) {
    f.zeta = t.number("zeta", std::nullopt, Sign::any, "Hurst exponent, 0 < zeta < 1");
    if (!(f.zeta > 0 && f.zeta < 1))
      t.expected("zeta", "a number with 0 < zeta < 1 (Hurst exponent)");
    f.delta = t.number("delta", std::nullopt, Sign::positive,
                       "largest displacement of a wall from its nominal plane, m");
    f.seed = read_seed(t, "seed", std::nullopt);
    if (f.walls == "independent") f.facing_seed = read_seed(t, "facing_seed", f.seed + 1);
    // One height node per lattice spacing, periodic over the wall.
    const double n_u = f.width / c.dx, n_v = f.length / c.dx;
    for (const auto& [key, n] : {std::pair{"width", n_u}, std::pair{"length", n_v}})
      if (std::abs(n - std::round(n)) > 1e-6)
        t.fail(key, fmt::format("a rough wall has one height node per lattice spacing and is "
                                "periodic over the fracture, so {} must be a whole number of "
                                "particles.dx = {} (it is {:.6g} dx)",
                                key, c.dx, n));
    if (std::round(n_u) * std::round(n_v) > double(1 << 27))
      t.fail(n_v > n_u ? "length" : "width", fmt::format("a rough wall of {} x {} height nodes is too large (at most "
                                  "2^27 nodes)",
                                  std::round(n_u), std::round(n_v)));
  }
  // Across a periodic x boundary the walls must continue into their own images.
  if (c.periodic[0] && std::abs(f.width - (c.hi.x - c.lo.x)) > 1e-6 * c.dx)
    t.fail("width", fmt::format("the domain is periodic along x (the fracture's width), so the "
                                "fracture must span it: width = hi.x - lo.x = {}, got {}",
                                c.hi.x - c.lo.x, f.width));
}

// A `types` table of a file body: label -> "fluid" or a [[material]] name.
void read_types(const Table& t, const CaseConfig& c, ParticleFileSpec& f) {
  const toml::node* n = t.get("types");
  if (!n) return;
  const toml::table* tt = n->as_table();
  if (tt && tt->empty())
    t.fail("types", "expected at least one entry, file type -> \"fluid\" or a [[material]] name, "
                    "e.g. { 1 = \"fluid\", 2 = \"rock\" }; got an empty table");
  if (!tt)
    t.expected("types", "a table of file type -> \"fluid\" or a [[material]] name, e.g. "
                        "{ 1 = \"fluid\", 2 = \"rock\" }");
  std::vector<string> names = {"fluid"};
  for (const auto& m : c.materials) names.push_back(m.name);
  for (auto&& [k, v] : *tt) {
    const string key = fmt::format("types.{}", k.str());
    if (!v.is_string())
      t.fail(key, fmt::format("expected \"fluid\" or a [[material]] name, got {}", shown(v)));
    const string what = *v.value<string>();
    if (std::find(names.begin(), names.end(), what) == names.end())
      t.fail(key, fmt::format("expected \"fluid\" or a [[material]] name ({}), got \"{}\"{}",
                              join_quoted(names), what, suggestion(what, names, "")));
    f.types.emplace_back(string(k.str()), what);
  }
}

void read_file_body(const Table& t, const CaseConfig& c, BodySpec& b) {
  ParticleFileSpec& f = b.file;
  f.path = t.text("file", std::nullopt);
  if (f.path.empty()) t.fail("file", "expected the path of a particle file, got \"\"");
  const std::filesystem::path p(f.path);
  f.resolved = p.is_absolute() ? f.path : (std::filesystem::path(c.file).parent_path() / p).string();
  f.format = t.text("format", "auto", {"auto", "lammps", "csv", "xyz"});
  f.offset = t.vec3("offset", Vec3{}, "shift added to every position, m");
  f.kind_given = t.get("kind") != nullptr;
  f.velocity_given = t.get("velocity") != nullptr;
  read_types(t, c, f);
  if (f.kind_given && !f.types.empty())
    t.fail("types", "give either kind (and material) for every particle, or types for a "
                    "per-type mapping, not both");
}

// The water keys of a file body without kind: they apply to its porous particles (of any
// porous material its types, or its file's labels, name), checked against each such material.
// Whether the file holds porous particles is known when it is read (build_bodies refuses
// porous particles without these keys).
void read_file_body_water(const Table& t, const CaseConfig& c, BodySpec& b) {
  const char* given = nullptr;
  for (const char* k : kBodyWaterKeys)
    if (!given && t.get(k)) given = k;
  if (!given) return;
  std::vector<const SolidMaterial*> porous;
  for (const SolidMaterial& m : c.materials) {
    bool named = b.file.types.empty();
    for (const auto& [label, what] : b.file.types) named = named || what == m.name;
    if (m.porous && named) porous.push_back(&m);
  }
  if (porous.empty())
    t.fail(given, b.file.types.empty()
                      ? "only used for porous particles, and no [[material]] is porous"
                      : "only used for porous particles, and the body's types name no porous [[material]]");
  read_body_water(t, *porous.front(), b.water);
  for (std::size_t k = 1; k < porous.size(); ++k) {
    BodyWater other;  // (the same keys, checked against each material: theta's range)
    read_body_water(t, *porous[k], other);
  }
}

void read_body(Table t, CaseConfig& c, std::vector<string>& seen) {
  BodySpec b;
  b.source_line = t.line();
  b.name = read_name(t, "body", seen);
  b.kind = t.text("kind", "fluid", {"fluid", "solid"});
  b.shape = t.text("shape", "box", {"box", "sphere", "cylinder", "surface", "fracture", "file"});
  b.overlap = t.text("overlap", "error", {"error", "skip", "keep"});
  if (b.overlap == "keep" && b.shape != "file")
    t.fail("overlap", "\"keep\" is for shape = \"file\" bodies only (particles off the lattice); "
                      "lattice bodies take one particle per site: use \"error\" or \"skip\"");
  reject_foreign_keys(t, "shape", b.shape,
                      {{"lo", {"box", "surface"}},
                       {"hi", {"box", "surface"}},
                       {"center", {"sphere", "cylinder"}},
                       {"radius", {"sphere", "cylinder"}},
                       {"axis", {"cylinder"}},
                       {"length", {"cylinder"}},
                       {"surface", {"surface"}},
                       {"fracture", {"fracture"}},
                       {"file", {"file"}},
                       {"format", {"file"}},
                       {"types", {"file"}},
                       {"offset", {"file"}}});
  // (a file body without kind may hold porous particles: they take its water keys)
  const bool per_type = b.shape == "file" && !t.get("kind");
  std::vector<VariantKey> kind_keys = {{"material", {"solid"}}, {"velocity", {"fluid"}}};
  if (!per_type)
    for (const char* k : kBodyWaterKeys) kind_keys.push_back({k, {"solid"}});
  reject_foreign_keys(t, "kind", b.kind, kind_keys);
  if (b.shape == "fracture" && b.kind != "solid")
    t.fail("kind", "a fracture's walls are solid: set kind = \"solid\" and a material");

  if (b.kind == "solid") {
    b.material = t.text("material", std::nullopt);
    auto it = std::find_if(c.materials.begin(), c.materials.end(),
                           [&](const SolidMaterial& m) { return m.name == b.material; });
    if (it == c.materials.end()) {
      std::vector<string> names;
      for (const auto& m : c.materials) names.push_back(m.name);
      t.fail("material", fmt::format("no [[material]] is named \"{}\"{}", b.material,
                                     names.empty() ? " (there are no [[material]] sections)"
                                                   : suggestion(b.material, names, "")));
    }
    b.material_index = static_cast<std::uint16_t>(it - c.materials.begin());
    read_body_water(t, *it, b.water);
  } else {
    b.velocity = t.vec3("velocity", Vec3{}, "initial velocity, m/s");
    if (const string m = too_fast(norm(b.velocity), c.max_mach, c.c); !m.empty() && c.initial_state_error.empty())
      c.initial_state_error = fmt::format("{}: key '{}': {}", t.where("velocity"), t.key("velocity"), m);
    else if (b.kind == "fluid")
      if (const string w = compressible_speed(t.where("velocity"), t.key("velocity"), norm(b.velocity), c.c);
          !w.empty())
        c.warnings.push_back(w);
  }

  if (b.shape == "sphere") {
    b.center = t.vec3("center", std::nullopt, "sphere centre, m");
    b.radius = t.number("radius", std::nullopt, Sign::positive, "sphere radius, m");
    // (a droplet within one kernel support is a few dozen particles, all of them surface: no
    // bulk density, no pressure jump to measure; radius 6e-5 m at dx 5e-5 m is 8 of them)
    if (b.kind == "fluid" && b.radius < c.h)
      c.warnings.push_back(fmt::format(
          "{}: key '{}': a fluid sphere of radius {:g} m, less than the kernel support h = {:g} m, is {}, all at "
          "its surface: too few for a droplet (its density, pressure and angles are not a droplet's); a radius of "
          "several h was meant?",
          t.where("radius"), t.key("radius"), b.radius, c.h,
          b.radius < 0.5 * c.dx ? std::string("at most one particle (none if its centre is off a lattice site)")
                                : fmt::format("about {:.0f} particles", 4.18879 * b.radius * b.radius * b.radius /
                                                                             (c.dx * c.dx * c.dx))));
  } else if (b.shape == "cylinder") {
    b.center = t.vec3("center", std::nullopt, "the middle of the cylinder's axis, m");
    b.radius = t.number("radius", std::nullopt, Sign::positive, "cylinder radius, m");
    b.length = t.number("length", std::nullopt, Sign::positive, "cylinder length along its axis, m");
    const string axis = t.text("axis", "y", {"x", "y", "z"});
    b.axis = axis == "x" ? 0 : axis == "y" ? 1 : 2;
  } else if (b.shape == "fracture") {
    read_fracture(t, b.fracture, c);
  } else if (b.shape == "file") {
    read_file_body(t, c, b);
    if (per_type) read_file_body_water(t, c, b);
    c.bodies.push_back(std::move(b));  // its extent is checked particle by particle
    return;
  } else {
    b.lo = t.vec3("lo", c.lo, "lower corner, m; default: the domain's");
    b.hi = t.vec3("hi", c.hi, "upper corner, m; default: the domain's");
    require_box(t, b.lo, b.hi, b.shape == "surface" ? 1 : -1);  // (surfaces: y unused)
  }
  if (b.shape == "surface") read_surface(t, b.surface, c);
  if (b.shape == "surface" && b.surface.type == "self-affine") check_self_affine_extent(t, b, c);
  else if (b.shape == "surface") check_surface_periodic_extent(t, b, c);
  if (b.shape == "surface") check_surface_pattern_extent(t, b, c);
  // An inclined surface across a whole periodic x meets itself at the seam a height
  // L tan(angle) apart: a cliff, and a wall thinner than h there.
  if (b.shape == "surface" && b.surface.inclination_deg != 0 && c.periodic[0] &&
      b.hi.x - b.lo.x > (c.hi.x - c.lo.x) - c.dx)
    t.fail("surface.inclination_deg",
           fmt::format("an inclined surface spanning the periodic x axis does not continue across it "
                       "(it would meet itself {:.3g} m higher: a cliff at the seam); expected a closed x "
                       "axis, a surface shorter than the period, or tilted gravity on a flat surface "
                       "(as the droplet-sliding study does)",
                       (c.hi.x - c.lo.x) * std::tan(std::abs(b.surface.inclination_deg) * std::numbers::pi / 180)));

  // A body sticking out through a closed side would be cut silently; say so instead.
  const Box3 bb = body_bounds(b);
  const double eps = 1e-6 * c.dx;
  // A fracture's walls, or a surface's depth, longer than a periodic axis would fold onto
  // themselves (the first claim of a site wins): a fracture's gap filled, a surface's profile
  // lost. (Along a fracture's width, x, the period must be the width, checked above; boxes,
  // spheres and cylinders below, after the closed axes.)
  for (int a = 0; a < 3; ++a) {
    const double period = c.hi[a] - c.lo[a];
    const bool folds = (b.shape == "fracture" && a != 0) || (b.shape == "surface" && a == 1);
    if (folds && c.periodic[a] && bb.hi[a] - bb.lo[a] > period + eps)
      throw CaseError(fmt::format(
          "{}:{}: body '{}': its {} extend {:.6g} m along {} (from {} to {}), more than the periodic "
          "length {} m: they would fold onto themselves{}; expected at most the period, or a closed {} axis",
          c.file, b.source_line, b.name, b.shape == "fracture" ? "walls" : "solid (depth and profile)",
          bb.hi[a] - bb.lo[a], "xyz"[a], bb.lo[a], bb.hi[a], period,
          b.shape == "fracture" ? " and fill the aperture" : " and fill the domain", "xyz"[a]));
  }
  for (int a = 0; a < 3; ++a) {
    if (c.periodic[a]) continue;
    if (bb.lo[a] < c.lo[a] - eps || bb.hi[a] > c.hi[a] + eps)
      throw CaseError(fmt::format(
          "{}:{}: body '{}': extends from {} to {} along {}, outside the non-periodic domain "
          "[{}, {}]",
          c.file, b.source_line, b.name, bb.lo[a], bb.hi[a], "xyz"[a], c.lo[a], c.hi[a]));
  }
  // A box, sphere or cylinder longer than a periodic axis would be clipped to the period
  // without a word: a box twice the period made as many particles as one of a period, a
  // sphere wider than it a slab (its sites beyond one period fold onto the others).
  for (int a = 0; a < 3; ++a) {
    const double period = c.hi[a] - c.lo[a];
    if ((b.shape == "box" || b.shape == "sphere" || b.shape == "cylinder") && c.periodic[a] &&
        bb.hi[a] - bb.lo[a] > period + eps)
      throw CaseError(fmt::format(
          "{}:{}: body '{}': the {} spans {:.6g} m along {} (from {} to {}), more than the periodic length {} m: its "
          "sites beyond one period would fold onto the others (the {} clipped to one period{}); expected at most "
          "the period, or a closed {} axis",
          c.file, b.source_line, b.name, b.shape, bb.hi[a] - bb.lo[a], "xyz"[a], bb.lo[a], bb.hi[a], period,
          b.shape, b.shape == "box" ? "" : ", a slab", "xyz"[a]));
  }
  c.bodies.push_back(std::move(b));
}

// ---------------------------------------------------------------- inflow and outflow

std::vector<std::pair<double, double>> read_schedule(const Table& t) {
  const char* phrase = "an array of [t, Q] pairs (s, m^3/s) with t increasing and Q >= 0";
  const toml::node* n = t.get("schedule");
  const toml::array* a = n ? n->as_array() : nullptr;
  if (!a || a->empty()) t.expected("schedule", phrase);
  std::vector<std::pair<double, double>> s;
  for (const auto& el : *a) {
    const toml::array* pt = el.as_array();
    if (!pt || pt->size() != 2 || !(*pt)[0].is_number() || !(*pt)[1].is_number())
      t.expected("schedule", phrase);
    const double tt = *(*pt)[0].value<double>(), q = *(*pt)[1].value<double>();
    if (!std::isfinite(tt) || !std::isfinite(q)) t.expected("schedule", phrase);
    if (q < 0)
      t.fail("schedule", fmt::format("Q = {} m^3/s at t = {} s is negative (an inflow only adds "
                                     "water; use an [[outflow]] to remove it)",
                                     q, tt));
    if (!s.empty() && !(tt > s.back().first))
      t.fail("schedule", fmt::format("times must increase: t = {} s follows t = {} s", tt,
                                     s.back().first));
    s.emplace_back(tt, q);
  }
  return s;
}

void read_inflow(Table t, CaseConfig& c, std::vector<string>& seen) {
  InflowSpec f;
  f.source_line = t.line();
  f.name = read_name(t, "inflow", seen);
  f.lo = t.vec3("lo", std::nullopt, "lower corner of the insertion box, m");
  f.hi = t.vec3("hi", std::nullopt, "upper corner of the insertion box, m");
  require_box(t, f.lo, f.hi);
  const double eps = 1e-6 * c.dx;
  for (int a = 0; a < 3; ++a)
    if (f.lo[a] < c.lo[a] - eps || f.hi[a] > c.hi[a] + eps)
      t.fail(f.lo[a] < c.lo[a] - eps ? "lo" : "hi",
             fmt::format("the insertion box extends from {} to {} along {}, outside the "
                         "domain [{}, {}]",
                         f.lo[a], f.hi[a], "xyz"[a], c.lo[a], c.hi[a]));
  const bool has_q = t.get("Q") != nullptr, has_schedule = t.get("schedule") != nullptr;
  if (has_q && has_schedule) t.fail_both("Q", "schedule", "give either Q or schedule, not both");
  if (!has_q && !has_schedule)
    t.expected("Q", "a non-negative number (volumetric rate, m^3/s), or a schedule instead");
  if (has_q && t.get("Q")->is_table()) {  // Q = { schedule = [[t, Q], ...] }
    TimeSeries* one[1] = {&f.schedule};
    t.read_points("Q", Sign::non_negative, "volumetric rate, m^3/s", one, 1);
  } else if (has_q)
    f.schedule = {{0.0, t.number("Q", std::nullopt, Sign::non_negative,
                                 "volumetric rate, m^3/s")}};
  else
    f.schedule = read_schedule(t);
  f.start = t.number("start", 0.0, Sign::non_negative, "time the inflow starts, s");
  f.end = t.number("end", 1e300, Sign::positive, "time the inflow ends, s");
  if (!(f.end > f.start))
    t.fail(t.get("end") ? "end" : "start",
           t.get("end") ? fmt::format("expected end > start = {} s, got {} s", f.start, f.end)
                        : fmt::format("expected a start before the end of time (end not given), got {} s", f.start));
  // The time the run can reach: time.end, or without it (time.end = 0, a step limit) that
  // many steps of the largest step it may take: the fixed dt's largest value, or the
  // acoustic limit (physics/timestep.hpp) at the smallest c, which bounds an automatic dt.
  double horizon = c.t_end, dt_max = 0;
  if (!(c.t_end > 0) && c.max_steps > 0) {
    if (c.dt_fixed) {
      dt_max = *c.dt_fixed;
      for (const auto& pt : c.dt_schedule) dt_max = std::max(dt_max, pt.second);
    } else {
      double c_min = c.c;
      for (const auto& pt : c.c_schedule) c_min = std::min(c_min, pt.second);
      dt_max = c.dt_safety * TimeStepLimits{c.h, c_min, 0.0, 1.0}.acoustic();
    }
    horizon = double(c.max_steps) * dt_max;
  }
  if (horizon > 0) {
    // The volume requested by then (the integral of Q, as requested_volume in
    // sim/inflow_outflow.cpp has it), in particles of V0 = dx^3: a rate no run could hold
    // (a unit slip, 1.6 for 1.6e-6 m^3/s) is refused here, not found out hours into a run.
    const double a = f.start, b = std::min(horizon, f.end);
    double v = 0;
    if (b > a) {
      std::vector<double> cuts{a, b};
      for (const auto& pt : f.schedule)
        if (pt.first > a && pt.first < b) cuts.push_back(pt.first);
      std::sort(cuts.begin(), cuts.end());
      for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
        v += (0.5 * piecewise_linear(f.schedule, cuts[k]) + 0.5 * piecewise_linear(f.schedule, cuts[k + 1])) *
             (cuts[k + 1] - cuts[k]);
    }
    const double v0 = c.dx * c.dx * c.dx, particles = v / v0;
    constexpr double kMaxInflowParticles = 1099511627776.0;  // 2^40
    if (!(particles <= kMaxInflowParticles))
      t.fail(has_q ? "Q" : "schedule",
             fmt::format("requests {:.3g} m^3 by {}, {:.3g} particles of V0 = particles.dx^3 = "
                         "{:.3g} m^3, more than the 2^40 (1.1e12) a run can hold: expected a rate in m^3/s",
                         v,
                         c.t_end > 0 ? fmt::format("time.end = {} s", c.t_end)
                                     : fmt::format("t = {:.3g} s (time.max_steps = {} steps of at most "
                                                   "dt = {:.3g} s; time.end = 0)",
                                                   horizon, c.max_steps, dt_max),
                         particles, v0));
  }
  f.velocity = t.vec3("velocity", Vec3{}, "initial velocity of inserted particles, m/s");
  if (const string m = too_fast(norm(f.velocity), c.max_mach, c.c); !m.empty()) t.fail("velocity", m);
  if (const string w = compressible_speed(t.where("velocity"), t.key("velocity"), norm(f.velocity), c.c); !w.empty())
    c.warnings.push_back(w);
  f.spacing = t.number("spacing", c.dx, Sign::positive, "insertion lattice spacing, m");
  f.min_distance = t.number("min_distance", 0.9 * c.dx, Sign::positive,
                            "smallest distance of an inserted particle to any other, m");
  if (f.min_distance > c.h)
    t.fail("min_distance", fmt::format("expected at most the kernel radius h = {} m (the free-site "
                                       "search sees periodic images only that far), got {} m",
                                       c.h, f.min_distance));
  f.jitter = t.number("jitter", 0.02, Sign::non_negative,
                      "random site offset per axis, fraction of spacing");
  if (f.jitter >= 0.5)
    t.fail("jitter", fmt::format("expected 0 <= jitter < 0.5 (fraction of spacing), got {}",
                                 f.jitter));
  f.mode = t.text("mode", "pour", {"pour", "buffer"});
  reject_foreign_keys(t, "mode", f.mode,
                      {{"fill", {"pour"}}, {"jitter", {"pour"}}, {"batch", {"pour"}}});
  f.fill = t.text("fill", "layers", {"layers", "random"});
  const double batch = t.number("batch", 1.0, Sign::positive, "particles inserted together (a drop), an integer >= 1");
  if (batch != std::floor(batch) || batch > 1e6)
    t.fail("batch", fmt::format("expected a whole number of particles from 1 to 1e6, got {}", batch));
  f.batch = int(batch);
  if (f.fill == "layers" || f.mode == "buffer") {
    const Vec3 dir = norm(f.velocity) > 0 ? f.velocity : c.g;
    if (norm(dir) > 0) f.downstream = (1.0 / norm(dir)) * dir;
  }
  double sites = 1;
  for (int a = 0; a < 3; ++a) {
    if (f.sites_along(a) == 0)
      t.fail("hi", fmt::format("the insertion box is {} m thick along {}, too thin for one site "
                               "of spacing {} m (sites at lo + (i + 1/2) spacing)",
                               f.hi[a] - f.lo[a], "xyz"[a], f.spacing));
    sites *= double(f.sites_along(a));
  }
  // (the sites are listed at each insertion: a lattice far finer than the particles'
  // would exhaust the memory, not fill the box)
  constexpr double kMaxSites = 1e8;
  if (sites > kMaxSites)
    t.fail("spacing", fmt::format("the insertion box holds {:.3g} sites of spacing {} m, more than "
                                  "{:.0e}: expected a spacing near particles.dx = {} m",
                                  sites, f.spacing, kMaxSites, c.dx));
  if (f.mode == "buffer") {
    // The buffer's layers move along one axis: the downstream direction must be one.
    int axis = -1;
    for (int a = 0; a < 3; ++a)
      if (std::abs(f.downstream[a]) > 1.0 - 1e-12) axis = a;
    if (axis < 0)
      t.fail(norm(f.velocity) > 0 ? "velocity" : "mode",
             fmt::format("a buffer moves its layers along an axis: expected velocity (or, without "
                         "it, gravity) along x, y or z, got the direction [{}, {}, {}]",
                         f.downstream.x, f.downstream.y, f.downstream.z));
    f.buffer_axis = axis;
    f.buffer_sign = f.downstream[axis] > 0 ? 1 : -1;
    if (f.sites_along(axis) < 2)
      t.fail("hi", fmt::format("a buffer needs at least 2 layers of spacing {} m along {} "
                               "(better: more than h = {} m), the box is {} m thick",
                               f.spacing, "xyz"[axis], c.h, f.hi[axis] - f.lo[axis]));
    // Its layers move at u = Q spacing / (n_site V0) (sim/inflow_outflow.cpp), the speed its
    // water enters with: at least that of every site across the box free, at the largest Q.
    double q_max = 0;
    for (const auto& pt : f.schedule) q_max = std::max(q_max, pt.second);
    const double across = double(f.sites_along((axis + 1) % 3)) * double(f.sites_along((axis + 2) % 3));
    const double u = q_max * f.spacing / (across * c.dx * c.dx * c.dx);
    const char* q_key = has_q ? "Q" : "schedule";
    if (const string w = compressible_speed(t.where(q_key), t.key(q_key), u, c.c); !w.empty())
      c.warnings.push_back(fmt::format(
          "{} (the buffer's layers move at u = Q spacing/(n_site V0): {:.6g} m/s at its largest Q, {:.6g} m^3/s, "
          "with all {:.0f} sites across the box free; fewer free sites move them faster)",
          w, u, q_max, across));
  }
  if (t.get("within")) {
    f.within = t.text("within", std::nullopt);
    std::vector<string> fractures;
    for (const auto& b : c.bodies)
      if (b.shape == "fracture") fractures.push_back(b.name);
    if (std::find(fractures.begin(), fractures.end(), f.within) == fractures.end())
      t.fail("within", fmt::format("expected the name of a fracture body (its open gap holds the "
                                   "sites), got \"{}\"{}",
                                   f.within,
                                   fractures.empty() ? " (the case has no shape = \"fracture\" body)"
                                                     : suggestion(f.within, fractures, "")));
  }
  c.inflows.push_back(std::move(f));
}

// [[matrix_source]]: water given to (rate > 0) or taken from (rate < 0) the free porous
// particles in a box (MatrixSourceSpec). Needs the Richards stage (a porous body); whether
// the box holds any free porous particle the built case says (Simulation).
void read_matrix_source(Table t, CaseConfig& c, std::vector<string>& seen) {
  MatrixSourceSpec m;
  m.source_line = t.line();
  m.name = read_name(t, "matrix_source", seen);
  m.lo = t.vec3("lo", std::nullopt, "lower corner of the box, m");
  m.hi = t.vec3("hi", std::nullopt, "upper corner of the box, m");
  require_box(t, m.lo, m.hi);
  m.rate = t.scheduled("rate", std::nullopt, Sign::any,
                       "volumetric rate, m^3/s: > 0 adds water to the matrix, < 0 takes it", m.rate_schedule);
  m.psi_min = t.number("psi_min", MatrixSourceSpec{}.psi_min, Sign::any,
                       "head below which extraction takes no more water from a particle, m");
  if (m.psi_min >= 0 || m.psi_min < MatrixSourceSpec{}.psi_min)
    t.fail("psi_min", fmt::format("expected a suction from {:g} m (the driest head the matrix represents) to "
                                  "below 0, got {:g} m",
                                  MatrixSourceSpec{}.psi_min, m.psi_min));
  // (psi_min limits an extraction only: with a rate that never takes, a likely sign slip)
  if (t.get("psi_min") && m.rate >= 0 &&
      std::none_of(m.rate_schedule.begin(), m.rate_schedule.end(), [](const auto& pt) { return pt.second < 0; }))
    c.warnings.push_back(fmt::format(
        "{}: key '{}': psi_min limits an extraction only, but the rate is never negative (it never takes water), "
        "so it has no effect: evaporation and pumping are a negative rate",
        t.where("psi_min"), t.key("psi_min")));
  // (a particle in two boxes would take both rates and split its limit between them)
  for (const auto& o : c.matrix_sources) {
    bool overlaps = true;
    for (int a = 0; a < 3; ++a) overlaps = overlaps && m.lo[a] <= o.hi[a] && o.lo[a] <= m.hi[a];
    if (overlaps)
      t.fail("lo", fmt::format("the box [{}, {}, {}]-[{}, {}, {}] meets that of [[matrix_source]] '{}' (line {}): "
                               "expected boxes that do not touch (one particle, one source)",
                               m.lo.x, m.lo.y, m.lo.z, m.hi.x, m.hi.y, m.hi.z, o.name, o.source_line));
  }
  c.matrix_sources.push_back(std::move(m));
}

void read_outflow(Table t, CaseConfig& c, std::vector<string>& seen) {
  OutflowSpec o;
  o.source_line = t.line();
  o.name = read_name(t, "outflow", seen);
  RegionSpec& r = o.region;
  r.shape = t.text("shape", "box", {"box", "plane"});
  reject_foreign_keys(t, "shape", r.shape,
                      {{"lo", {"box"}}, {"hi", {"box"}}, {"axis", {"plane"}},
                       {"position", {"plane"}}, {"side", {"plane"}}});
  if (r.shape == "box") {
    r.lo = t.vec3("lo", std::nullopt, "lower corner of the removal box, m");
    r.hi = t.vec3("hi", std::nullopt, "upper corner of the removal box, m");
    require_box(t, r.lo, r.hi);
  } else {
    const string axis = t.text("axis", std::nullopt, {"x", "y", "z"});
    r.axis = axis[0] - 'x';
    r.position = t.number("position", std::nullopt, Sign::any, "coordinate of the plane, m");
    r.below = t.text("side", std::nullopt, {"below", "above"}) == "below";
  }
  // The key the messages below name: the region's key a --set gave (a side or axis typed on
  // the command line is the likely cause), else position (a plane) or lo (a box).
  const char* at = r.shape == "box" ? "lo" : "position";
  for (const char* k : r.shape == "box" ? std::vector<const char*>{"lo", "hi"}
                                        : std::vector<const char*>{"position", "side", "axis"})
    if (const toml::node* n = t.get(k); n && n->source().path && n->source().path->starts_with(kOverrideTag)) {
      at = k;
      break;
    }
  // A sink that swallows a source's particles as they appear is a mistake.
  for (const auto& f : c.inflows) {
    bool overlaps = true;
    for (int a = 0; a < 3; ++a) {
      if (r.shape == "box") overlaps = overlaps && r.lo[a] < f.hi[a] && f.lo[a] < r.hi[a];
      else if (a == r.axis) overlaps = r.below ? f.lo[a] < r.position : f.hi[a] > r.position;
    }
    if (overlaps)
      t.fail(at,
             fmt::format("the outflow region overlaps the insertion box of [[inflow]] '{}' "
                         "(line {}): its particles would be removed as they appear",
                         f.name, f.source_line));
  }
  // A region that holds a fluid body whole empties it at the first step (a side or a sign
  // mistyped): an error; one that meets part of it, or misses the domain, is said.
  auto holds = [&](Vec3 lo, Vec3 hi) {  // the region holds all of [lo, hi]
    if (r.shape == "box") {
      for (int a = 0; a < 3; ++a)
        if (!(lo[a] >= r.lo[a] && hi[a] <= r.hi[a])) return false;
      return true;
    }
    return r.below ? hi[r.axis] <= r.position : lo[r.axis] >= r.position;
  };
  auto meets = [&](Vec3 lo, Vec3 hi) {  // the region and [lo, hi] share a volume
    if (r.shape == "box") {
      for (int a = 0; a < 3; ++a)
        if (!(r.lo[a] < hi[a] && lo[a] < r.hi[a])) return false;
      return true;
    }
    return r.below ? lo[r.axis] < r.position : hi[r.axis] > r.position;
  };
  if (holds(c.lo, c.hi))
    t.fail(at, "the outflow region holds the whole domain: it would remove every fluid particle at once; "
               "expected a region at an outlet (for a plane, check `side`)");
  // (particles may stand up to half a cut outside a closed side before they count as lost)
  const Vec3 margin{c.h, c.h, c.h};
  if (!meets(c.lo - margin, c.hi + margin))
    c.warnings.push_back(fmt::format("{}: outflow '{}' lies outside the domain (lo, hi), so it removes "
                                     "nothing",
                                     t.where(at), o.name));
  for (const auto& b : c.bodies) {
    if (b.kind != "fluid" || (b.shape != "box" && b.shape != "sphere")) continue;
    const Vec3 rad{b.radius, b.radius, b.radius};
    const Vec3 lo = b.shape == "box" ? b.lo : b.center - rad, hi = b.shape == "box" ? b.hi : b.center + rad;
    if (holds(lo, hi))
      t.fail(at, fmt::format("the outflow region holds all of fluid body '{}' (line {}): its particles would "
                             "be removed at the first step; expected a region at an outlet{}",
                             b.name, b.source_line, r.shape == "plane" ? " (check `side`)" : ""));
    if (meets(lo, hi))
      c.warnings.push_back(fmt::format("{}: outflow '{}' covers part of fluid body '{}' (line {}): the "
                                       "particles there are removed at the first step",
                                       t.where(at), o.name, b.name, b.source_line));
  }
  // A plane through a fracture (its extent along the plane's axis, walls included, more than a
  // dx on both sides) takes the water out inside it, not at its outlet: the arrival and the
  // outflow ratio would be those of a shorter fracture.
  if (r.shape == "plane")
    for (const auto& b : c.bodies) {
      if (b.shape != "fracture") continue;
      const Box3 box = body_bounds(b);
      if (r.position > box.lo[r.axis] + c.dx && r.position < box.hi[r.axis] - c.dx)
        c.warnings.push_back(fmt::format(
            "{}: outflow '{}': the plane {} = {:g} m cuts through fracture '{}' (line {}), which spans {} = {:g} .. "
            "{:g} m: the water leaves inside the fracture, not at its outlet (a plane beyond its end was meant?)",
            t.where(at), o.name, "xyz"[r.axis], r.position, b.name, b.source_line, "xyz"[r.axis], box.lo[r.axis],
            box.hi[r.axis]));
    }
  c.outflows.push_back(std::move(o));
}

// Calls fn(key, schedule, least) for every time-dependent value of c, in the order of
// kTimeDependentKeys; `least` is the number of points from which it varies (an inflow's
// constant Q is one point).
template <class Fn>
void for_each_schedule(const CaseConfig& c, Fn fn) {
  fn("fluid.s_ff", c.s_ff_schedule, 1);
  fn("fluid.c", c.c_schedule, 1);
  fn("fluid.mu", c.mu_schedule, 1);
  for (const auto& m : c.materials) {
    fn("material." + m.name + ".s_sf", m.s_sf_schedule, 1);
    fn("material." + m.name + ".K_s", m.K_s_schedule, 1);
  }
  fn("gravity.g", c.g_schedule[0], 1);
  fn("physics.wall_omega", c.wall_omega_schedule, 1);
  fn("time.dt", c.dt_schedule, 1);
  for (const auto& f : c.inflows) fn("inflow." + f.name + ".Q", f.schedule, 2);
  for (const auto& m : c.matrix_sources) fn("matrix_source." + m.name + ".rate", m.rate_schedule, 1);
  for (const auto& b : c.bodies) fn("body." + b.name + ".psi", b.water.psi_schedule, 1);
}

// Initial heads a slip of sign or axis gives: a free porous body started at a uniform positive
// psi (saturated, under pressure; a suction is negative), and a psi_gradient across gravity
// (the default gravity is -y; a column written with z up needs gravity.g along z).
void warn_initial_heads(CaseConfig& c) {
  const double g_norm = std::sqrt(c.g.x * c.g.x + c.g.y * c.g.y + c.g.z * c.g.z);
  for (const BodySpec& b : c.bodies) {
    const BodyWater& w = b.water;
    if (!w.given || w.theta_given) continue;
    const Vec3& d = w.psi_gradient;
    const double d_norm = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    // (a held head above 0 is a pond or a water table: meant; the profile's slips are not)
    if (w.psi > 0 && d_norm == 0 && !w.held())
      c.warnings.push_back(fmt::format(
          "{}:{}: body '{}': psi = {:g} m: its matrix starts saturated under a positive head (below a water "
          "table); an unsaturated matrix has a suction, a negative psi: psi = {:g} was meant?",
          c.file, b.source_line, b.name, w.psi, -w.psi));
    if (d_norm > 0 && g_norm > 0) {
      const Vec3 cross{d.y * c.g.z - d.z * c.g.y, d.z * c.g.x - d.x * c.g.z, d.x * c.g.y - d.y * c.g.x};
      const double sin_angle = std::sqrt(cross.x * cross.x + cross.y * cross.y + cross.z * cross.z) / (d_norm * g_norm);
      if (sin_angle > 1e-6)
        c.warnings.push_back(fmt::format(
            "{}:{}: body '{}': psi_gradient = [{:g}, {:g}, {:g}] is not along gravity.g = [{:g}, {:g}, {:g}]{}: "
            "the head varies across the vertical (a hydrostatic profile has psi_gradient = g/|g|, psi falling "
            "by 1 m per m upward)",
            c.file, b.source_line, b.name, d.x, d.y, d.z, c.g.x, c.g.y, c.g.z,
            c.g_schedule[0].empty() ? "" : " (at t = 0)"));
    }
    // (a hydrostatic profile changes psi by 1 m per m; ten or a hundred, the head's change
    // over the body given where its gradient was meant, builds heads of many metres)
    if (d_norm > 2)
      c.warnings.push_back(fmt::format(
          "{}:{}: body '{}': psi_gradient = [{:g}, {:g}, {:g}] changes psi by {:.3g} m per m: a hydrostatic profile "
          "changes it by 1 m per m (psi_gradient = g/|g|; psi_gradient is dimensionless, m of head per m)",
          c.file, b.source_line, b.name, d.x, d.y, d.z, d_norm));
  }
}

// A coupled step is chosen from the conductivities of the step before it: a K_s schedule
// that more than doubles within one acoustic step (the longest a coupled step is) takes that
// step past the Richards bound (docs/case-format.md, "Time-dependent values").
void warn_k_s_jumps(CaseConfig& c) {
  if (!c.navier_stokes || !(c.c > 0)) return;
  const double step = c.dt_fixed ? *c.dt_fixed : c.dt_safety * 0.25 * (c.h / 3.0) / c.c;
  for (const SolidMaterial& m : c.materials) {
    const TimeSeries& s = m.K_s_schedule;
    for (std::size_t k = 0; k + 1 < s.size(); ++k) {
      const double k0 = s[k].second, k1 = s[k + 1].second, span = s[k + 1].first - s[k].first;
      if (!(k1 > 2 * k0)) continue;
      const double per_step = span > 0 ? (k1 - k0) / k0 * step / span : INFINITY;
      if (per_step <= 1) continue;
      c.warnings.push_back(fmt::format(
          "{}: material '{}': K_s rises from {:g} to {:g} m/s between t = {:g} and {:g} s, more than twofold "
          "within one time step (about {:.3g} s): a coupled step is chosen from the conductivities before it, so "
          "that step goes past the Richards bound; let K_s rise over many steps",
          c.file, m.name, k0, k1, s[k].first, s[k + 1].first, step));
      break;
    }
  }
}

void warn_schedules_after_end(CaseConfig& c) {
  // A schedule is held at its first value before its first point: one whose points all lie
  // at or after time.end never changes during the run (times in ms, or counted from
  // another origin, are the likely slip). Its first point alone is no schedule, so not said.
  // (time.end = 0: the run ends at time.max_steps, at no time known here)
  if (!(c.t_end > 0)) return;
  for_each_schedule(c, [&](const string& key, const TimeSeries& s, std::size_t) {
    if (s.size() >= 2 && s.front().first >= c.t_end)
      c.warnings.push_back(fmt::format(
          "{}: {}: every point of its schedule lies at or after time.end = {:g} s (the first at t = {:g} s), "
          "so it keeps its first value, {:g}, for the whole run (schedule times are simulation times in s, "
          "from t = 0)",
          c.file, key, c.t_end, s.front().first, s.front().second));
  });
  for (const auto& f : c.inflows)
    if (f.start >= c.t_end)
      c.warnings.push_back(fmt::format("{}:{}: [[inflow]] '{}': start = {:g} s is at or after time.end = {:g} s, "
                                       "so it inserts nothing",
                                       c.file, f.source_line, f.name, f.start, c.t_end));
}

}  // namespace

SurfaceFrame::SurfaceFrame(const BodySpec& b)
    : x0(b.lo.x),
      y0(b.surface.base),
      cos_a(std::cos(b.surface.inclination_deg * M_PI / 180)),
      sin_a(std::sin(b.surface.inclination_deg * M_PI / 180)) {}

Vec3 SurfaceFrame::to_local(Vec3 r) const {
  const double dx = r.x - x0, dy = r.y - y0;
  return {x0 + dx * cos_a - dy * sin_a, y0 + dx * sin_a + dy * cos_a, r.z};
}

Vec3 SurfaceFrame::to_global(Vec3 l) const {
  const double u = l.x - x0, v = l.y - y0;
  return {x0 + u * cos_a + v * sin_a, y0 - u * sin_a + v * cos_a, l.z};
}

double surface_lowest(const SurfaceSpec& s) {
  if (s.type == "bars" || s.type == "blocks") return s.base - s.H;
  if (s.type == "sinusoidal") return s.base - std::abs(s.A) / 2;
  if (s.type == "dual-sinusoidal") return s.base - std::abs(s.A);
  if (s.type == "self-affine") return s.base - std::abs(s.delta);  // max |h| = delta
  return s.base;
}

double surface_highest(const SurfaceSpec& s) {
  if (s.type == "sinusoidal") return s.base + std::abs(s.A) / 2;
  if (s.type == "dual-sinusoidal") return s.base + std::abs(s.A);
  if (s.type == "self-affine") return s.base + std::abs(s.delta);
  return s.base;
}

FractureFrame::FractureFrame(const FractureSpec& f)
    : origin(f.origin),
      cos_a(std::cos(f.inclination_deg * M_PI / 180)),
      sin_a(std::sin(f.inclination_deg * M_PI / 180)) {}

double fracture_wall_delta(const FractureSpec& f, int wall) {
  const string& r = wall == 1 ? f.roughness : f.facing_roughness;
  return r == "self-affine" ? std::abs(f.delta) : 0.0;
}

Box3 body_bounds(const BodySpec& b) {
  if (b.shape == "sphere") {
    const Vec3 r{b.radius, b.radius, b.radius};
    return {b.center - r, b.center + r};
  }
  if (b.shape == "cylinder") {
    Vec3 r{b.radius, b.radius, b.radius};
    r[b.axis] = 0.5 * b.length;
    return {b.center - r, b.center + r};
  }
  if (b.shape == "file")  // not known before the file is read
    return {{-1e300, -1e300, -1e300}, {1e300, 1e300, 1e300}};
  if (b.shape == "fracture") {
    const FractureSpec& fs = b.fracture;
    const FractureFrame f(fs);
    const double w_lo = -(fracture_wall_delta(fs, 1) + fs.thickness);
    const double w_hi = fs.aperture + fracture_wall_delta(fs, 2) + fs.thickness;
    Box3 box{{fs.origin.x, 1e300, 1e300}, {fs.origin.x + fs.width, -1e300, -1e300}};
    for (int corner = 0; corner < 4; ++corner) {
      const Vec3 g = f.to_global({0, corner & 1 ? fs.length : 0, corner & 2 ? w_hi : w_lo});
      box.lo.y = std::min(box.lo.y, g.y), box.hi.y = std::max(box.hi.y, g.y);
      box.lo.z = std::min(box.lo.z, g.z), box.hi.z = std::max(box.hi.z, g.z);
    }
    return box;
  }
  if (b.shape != "surface") return {b.lo, b.hi};
  const SurfaceFrame f(b);
  const double y_lo = surface_lowest(b.surface) - b.surface.thickness;
  const double y_hi = surface_highest(b.surface);
  Box3 box{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (int corner = 0; corner < 4; ++corner) {
    const Vec3 g = f.to_global({corner & 1 ? b.hi.x : b.lo.x, corner & 2 ? y_hi : y_lo, 0});
    box.lo.x = std::min(box.lo.x, g.x), box.hi.x = std::max(box.hi.x, g.x);
    box.lo.y = std::min(box.lo.y, g.y), box.hi.y = std::max(box.hi.y, g.y);
  }
  box.lo.z = b.lo.z, box.hi.z = b.hi.z;
  return box;
}

// The pairwise-force strengths a case gives ("fluid.s_ff, material.rock.s_sf"; s_ff when
// `s_ff_given`, each material's s_sf when non-zero or scheduled), for the warnings that they
// have no effect.
namespace {
string pairwise_strengths_given(const CaseConfig& c, bool s_ff_given) {
  string given = s_ff_given ? "fluid.s_ff" : "";
  for (const auto& m : c.materials)
    if (m.s_sf > 0 || !m.s_sf_schedule.empty()) given += (given.empty() ? "material." : ", material.") + m.name + ".s_sf";
  return given;
}
}  // namespace

void throw_initial_state_error(const CaseConfig& cfg) {
  if (!cfg.initial_state_error.empty()) throw CaseError(cfg.initial_state_error);
}

namespace {

// The case from the parsed file with the --set values applied; `warnings` are the overrides'.
CaseConfig read_case(toml::table& root, const string& path, std::vector<string> warnings) {
  CaseConfig c;
  c.warnings = std::move(warnings);
  c.file = path;
  const Table top(c.file, &root, "", 0,
                  {"case", "domain", "particles", "fluid", "material", "physics", "gravity",
                   "time", "run", "output", "stop", "body", "inflow", "outflow", "matrix_source"});
  top.check_keys();
  {
    Table t = top.sub("case", {"name", "description"});
    c.name = t.text("name", std::filesystem::path(path).stem().string());
    c.name_given = t.get("name") != nullptr;
    // The default output directory is out/<name>: a path in the name would put it elsewhere.
    const bool control = std::any_of(c.name.begin(), c.name.end(),
                                     [](char ch) { return (unsigned char)ch < 0x20; });
    if (control)  // (shown as ?: a NUL cut the message short, an ESC drove the terminal)
      t.fail("name", fmt::format("expected a name without control characters (tab, newline, NUL, ESC; the "
                                 "default output directory is out/<name>), got \"{}\" (shown with each as ?)",
                                 shown_text(c.name)));
    if (c.name.empty() || c.name == "." || c.name == ".." || c.name.find_first_of("/\\") != string::npos)
      t.fail("name", fmt::format("expected a plain name without '/' or '\\' (the default output "
                                 "directory is out/<name>), got \"{}\"", shown_text(c.name)));
    c.description = t.text("description", "");
  }
  read_domain(top, c);
  read_particles(top, c);
  check_domain_sites(top, c);
  check_periodic_lattice(top, c);
  read_physics(top, c);  // first: navier_stokes = false makes fluid.c optional
  read_fluid(top, c);
  std::vector<PorousKeyPlaces> porous_places;
  read_materials(top, c, porous_places);
  {
    Table t = top.sub("gravity", {"g"});
    c.g_given = t.get("g") != nullptr;
    if (const toml::node* n = t.get("g"); n && n->is_table()) {
      TimeSeries* series[3] = {&c.g_schedule[0], &c.g_schedule[1], &c.g_schedule[2]};
      t.read_points("g", Sign::any, "gx, gy, gz in m/s^2", series, 3);
      for (int a = 0; a < 3; ++a) c.g[a] = piecewise_linear(c.g_schedule[a], 0.0);
      // The Richards part takes the direction of gravity and rho g once, at the start.
      for (const auto& m : c.materials)
        if (m.porous)
          t.fail("g", fmt::format("a time-dependent g is not supported with a porous material "
                                  "(\"{}\"): the Richards part takes gravity once, at the start",
                                  m.name));
    } else {
      c.g = t.vec3("g", Vec3{0, -9.81, 0}, "gravitational acceleration, m/s^2");
      // (a saturated particle's storage is rho0 |g| S_s: without gravity it has none, and its
      // head no longer follows from its water, as with S_s = 0)
      for (const auto& m : c.materials)
        if (m.porous && !(norm(c.g) > 0))
          t.fail("g", fmt::format("expected a non-zero gravity with a porous material (\"{}\"): the storage "
                                  "of a saturated particle is rho0 |g| S_s (Eq. 6.1), which is 0 without it",
                                  m.name));
    }
    // A gravity in mm/s^2 or cm/s^2 ([0, -9810, 0]): |g| above 1000 m/s^2, about 100 g, is warned
    // of; a scaled gravity of a few g (the droplet-sliding study's 10 g = 98.1 m/s^2) is not.
    double g_most = norm(c.g);
    const bool scheduled = !c.g_schedule[0].empty();
    for (std::size_t k = 0; scheduled && k < c.g_schedule[0].size() && k < c.g_schedule[1].size() &&
                            k < c.g_schedule[2].size();
         ++k)
      g_most = std::max(g_most, norm(Vec3{c.g_schedule[0][k].second, c.g_schedule[1][k].second,
                                          c.g_schedule[2][k].second}));
    if (g_most > 1000)
      c.warnings.push_back(fmt::format(
          "{}: gravity.g: |g| = {:g} m/s^2{} is above 1000 m/s^2 (about 100 g; the Earth's is 9.81): gravity.g is in "
          "m/s^2, so a value in mm/s^2 or cm/s^2 is the likely slip (a scaled gravity of a few g, e.g. the "
          "droplet-sliding study's 10 g = 98.1 m/s^2, is fine)",
          t.where("g"), g_most, scheduled ? " (the largest point of its schedule)" : ""));
  }
  check_porous_ranges(c, porous_places);
  read_time(top, c);
  warn_fixed_dt(c);
  warn_viscous_auto(c);
  read_run(top, c);
  check_periodic_length(top, c);
  read_output(top, c);
  {
    Table t = top.sub("stop", {"max_compression", "max_mach"});
    c.max_compression =
        t.number("max_compression", 3.0, Sign::positive, "(rho - rho0)/rho0 compression limit");
    c.max_mach = t.number("max_mach", 10.0, Sign::positive, "largest fluid speed over the sound speed c");
  }
  // An adhesion far beyond the cohesion: the studies' s_sf/s_ff reach about 3.6 (the
  // validation cases; 0.63 in Table 4.1), where the water wets completely already. Twenty
  // times it is a slip (an angle or a sigma typed for a force), and such a run blows up.
  if (c.pairwise_force && c.navier_stokes) {
    double s_ff_max = c.s_ff;
    for (const auto& pt : c.s_ff_schedule) s_ff_max = std::max(s_ff_max, pt.second);
    for (const auto& m : c.materials) {
      double s_sf_max = m.s_sf;
      for (const auto& pt : m.s_sf_schedule) s_sf_max = std::max(s_sf_max, pt.second);
      if (s_ff_max > 0 && s_sf_max > 20 * s_ff_max)
        c.warnings.push_back(fmt::format(
            "{}: material.{}.s_sf reaches {:g} N, {:.3g} times fluid.s_ff ({:g} N): far beyond complete "
            "wetting (the studies use s_sf/s_ff up to about 3.6); a pairwise-force strength in N, not an angle "
            "or a surface tension, was meant?",
            c.file, m.name, s_sf_max, s_sf_max / s_ff_max, s_ff_max));
    }
  }
  // The Richards stage's settings without a porous material: nothing runs it.
  if (std::none_of(c.materials.begin(), c.materials.end(), [](const SolidMaterial& m) { return m.porous; })) {
    const Table t = top.sub("physics", kPhysicsKeys);
    for (const char* k : {"richards_every", "richards_dt_safety", "richards_pair_conductivity"})
      if (t.get(k))
        c.warnings.push_back(fmt::format("{}: physics.{} has no effect without a porous [[material]] (no "
                                         "Richards stage runs)",
                                         t.where(k), k));
  }
  // Richards-only mode: no fluid, no pair forces, the Richards stage at every step.
  if (!c.navier_stokes) {
    const Table t = top.sub("physics", kPhysicsKeys);
    for (const char* k :
         {"richards_every", "pairwise_force", "wall_treatment", "wall_omega", "wall_velocity", "wall_penetration"})
      if (t.get(k))
        c.warnings.push_back(fmt::format("{}: physics.{} has no effect with physics.navier_stokes = false "
                                         "(Richards-only mode{})",
                                         t.where(k), k,
                                         string(k) == "richards_every" ? ": the Richards stage is every step" : ""));
    if (const string given = pairwise_strengths_given(c, top.get("fluid.s_ff") != nullptr); !given.empty())
      c.warnings.push_back(fmt::format("{}: {} ha{} no effect with physics.navier_stokes = false (Richards-only "
                                       "mode: no fluid particles)",
                                       c.file, given, given.find(',') == string::npos ? "s" : "ve"));
  }
  if (!c.pairwise_force && c.navier_stokes) {
    if (const string given = pairwise_strengths_given(c, c.s_ff > 0 || !c.s_ff_schedule.empty()); !given.empty())
      c.warnings.push_back(fmt::format("{}: {} ha{} no effect with physics.pairwise_force = false", c.file,
                                       given, given.find(',') == string::npos ? "s" : "ve"));
  }
  if (c.navier_stokes && c.pairwise_force && c.s_ff == 0 && c.s_ff_schedule.empty())
    c.warnings.push_back(fmt::format(
        "{}: fluid.s_ff is 0{}: the pairwise force is on but gives the water no cohesion (no surface "
        "tension); give fluid.s_ff (spec §5: 3.5e-6 N with the Chapter 4 parameters), or set "
        "physics.pairwise_force = false",
        c.file, top.get("fluid.s_ff") ? "" : " (its default)"));
  std::vector<string> seen;
  for_each_entry(top, c.file, "body",
                 {"name", "kind", "shape", "material", "overlap", "lo", "hi", "center", "radius",
                  "axis", "length", "velocity", "surface", "fracture", "file", "format", "types",
                  "offset", "theta", "psi", "psi_gradient", "psi_origin", "fixed_head", "free_drainage"},
                 [&](Table t) { read_body(std::move(t), c, seen); });
  // Every held body is a group of its own, in file order: its psi schedule, if any, and its
  // share of water_boundary_in (series.csv's water_boundary_in.<body>) follow the group.
  int held_groups = 0;  // (Particles::head_fixed holds 2 + the group: a byte)
  for (auto& b : c.bodies)
    if (b.water.held()) {
      if (held_groups == 250)
        throw CaseError(fmt::format("{}:{}: body '{}': at most 250 bodies may be boundaries "
                                    "(fixed_head or free_drainage = true)", path, b.source_line, b.name));
      b.water.held_group = held_groups++;
    }
  if (c.bodies.empty())
    throw CaseError(fmt::format("{}: no [[body]] section: nothing to simulate", path));
  if (!c.navier_stokes) {  // Richards-only mode: a porous matrix and nothing that moves
    for (const auto& b : c.bodies)
      if (b.kind == "fluid")
        throw CaseError(fmt::format("{}:{}: body '{}': a fluid body needs the Navier-Stokes part, "
                                    "but physics.navier_stokes = false (Richards-only mode)",
                                    path, b.source_line, b.name));
    if (std::none_of(c.materials.begin(), c.materials.end(), [](const SolidMaterial& m) { return m.porous; }))
      throw CaseError(fmt::format("{}: physics.navier_stokes = false (Richards-only mode) needs a "
                                  "porous [[material]]",
                                  path));
  }
  std::vector<string> inflow_names, outflow_names;
  for_each_entry(top, c.file, "inflow",
                 {"name", "lo", "hi", "Q", "schedule", "start", "end", "velocity", "min_distance",
                  "spacing", "jitter", "fill", "batch", "mode", "within"},
                 [&](Table t) { read_inflow(std::move(t), c, inflow_names); });
  for_each_entry(top, c.file, "outflow",
                 {"name", "shape", "lo", "hi", "axis", "position", "side"},
                 [&](Table t) { read_outflow(std::move(t), c, outflow_names); });
  std::vector<string> matrix_source_names;
  for_each_entry(top, c.file, "matrix_source", {"name", "lo", "hi", "rate", "psi_min"},
                 [&](Table t) { read_matrix_source(std::move(t), c, matrix_source_names); });
  // (the Richards stage runs when some body is porous)
  // (a porous material no body uses: the built case finds no particle in the box, Simulation)
  if (!c.matrix_sources.empty() &&
      std::none_of(c.materials.begin(), c.materials.end(), [](const SolidMaterial& m) { return m.porous; }))
    throw CaseError(fmt::format("{}:{}: [[matrix_source]] '{}': gives water to the porous matrix, but the case has "
                                "no porous [[material]] (porous = true), so no Richards stage",
                                path, c.matrix_sources[0].source_line, c.matrix_sources[0].name));
  warn_schedules_after_end(c);
  warn_initial_heads(c);
  warn_k_s_jumps(c);
  if (!c.navier_stokes) {
    if (!c.inflows.empty() || !c.outflows.empty())
      throw CaseError(fmt::format("{}:{}: [[{}]] '{}': sources and sinks move fluid particles, which "
                                  "need the Navier-Stokes part, but physics.navier_stokes = false "
                                  "(Richards-only mode)",
                                  path, c.inflows.empty() ? c.outflows[0].source_line : c.inflows[0].source_line,
                                  c.inflows.empty() ? "outflow" : "inflow",
                                  c.inflows.empty() ? c.outflows[0].name : c.inflows[0].name));
  }
  return c;
}

}  // namespace

CaseConfig load_case(const string& path, const std::vector<string>& overrides, std::size_t warn_from) {
  toml::table root = parse_file(path);
  std::vector<string> replaced, override_warnings;  // (whole tables a --set replaced; those warned of)
  for (std::size_t k = 0; k < overrides.size(); ++k)
    if (string w = apply_override(root, path, overrides[k]); !w.empty()) {
      if (k >= warn_from) override_warnings.push_back(w);
      replaced.push_back(std::move(w));
    }
  try {
    return read_case(root, path, std::move(override_warnings));
  } catch (const CaseError& e) {
    // (a key a table --set dropped, now missing or of another value: the error names the
    // file's line, so the --set that caused it is said beside it)
    if (replaced.empty()) throw;
    string why = e.what();
    for (const string& w : replaced) why += " (note: " + w + ")";
    throw CaseError(why);
  }
}

std::vector<string> time_dependent_keys(const CaseConfig& c) {
  std::vector<string> out;
  for_each_schedule(c, [&](const string& key, const TimeSeries& s, std::size_t least) {
    if (s.size() >= least) out.push_back(fmt::format("{} ({} point{})", key, s.size(), s.size() == 1 ? "" : "s"));
  });
  return out;
}

nlohmann::json case_to_json(const CaseConfig& c) {
  using nlohmann::json;
  auto series_json = [](const TimeSeries& s) {
    json a = json::array();
    for (const auto& [t, v] : s) a.push_back(json::array({t, v}));
    return a;
  };
  auto v3 = [](Vec3 v) { return json::array({v.x, v.y, v.z}); };
  json j;
  j["case"] = {{"file", c.file}, {"name", c.name}, {"description", c.description}};
  j["domain"] = {{"lo", v3(c.lo)},
                 {"hi", v3(c.hi)},
                 {"periodic", json::array({c.periodic[0], c.periodic[1], c.periodic[2]})},
                 {"escape", c.escape}};
  j["particles"] = {{"dx", c.dx}, {"h", c.h}, {"rho0", c.rho0}};
  j["fluid"] = {{"c", c.c}, {"gamma", c.gamma}, {"mu", c.mu}, {"s_ff", c.s_ff}};
  if (c.pressure_floor > -1e300) j["fluid"]["pressure_floor"] = c.pressure_floor;
  if (!c.s_ff_schedule.empty()) j["fluid"]["s_ff_schedule"] = series_json(c.s_ff_schedule);
  if (!c.c_schedule.empty()) j["fluid"]["c_schedule"] = series_json(c.c_schedule);
  if (!c.mu_schedule.empty()) j["fluid"]["mu_schedule"] = series_json(c.mu_schedule);
  j["material"] = json::array();
  for (const auto& m : c.materials) {
    json jm = {{"name", m.name}, {"s_sf", m.s_sf}, {"porous", m.porous}};
    if (!m.s_sf_schedule.empty()) jm["s_sf_schedule"] = series_json(m.s_sf_schedule);
    if (!m.K_s_schedule.empty()) jm["K_s_schedule"] = series_json(m.K_s_schedule);
    if (m.porous)
      jm.update({{"theta_s", m.theta_s}, {"theta_r", m.theta_r},
                 {"K_s", json::array({m.K_s[0], m.K_s[1], m.K_s[2]})}, {"S_s", m.S_s},
                 {"vg_alpha", m.vg_alpha}, {"vg_n", m.vg_n}});
    j["material"].push_back(jm);
  }
  j["physics"] = {{"pairwise_force", c.pairwise_force},
                  {"wall_treatment", c.wall_treatment},
                  {"wall_omega", c.wall_omega},
                  {"wall_velocity", wall_velocity_name(c.wall_velocity)},
                  {"wall_penetration", wall_penetration_name(c.wall_penetration)},
                  {"navier_stokes", c.navier_stokes},
                  {"richards_dt_safety", c.richards_dt_safety},
                  {"richards_pair_conductivity", pair_conductivity_name(c.richards_pair_conductivity)},
                  {"richards_every", c.richards_every == CaseConfig::kRichardsEveryAuto
                                         ? json("auto") : json(c.richards_every)}};
  if (!c.wall_omega_schedule.empty()) j["physics"]["wall_omega_schedule"] = series_json(c.wall_omega_schedule);
  j["gravity"] = {{"g", v3(c.g)}};
  if (!c.g_schedule[0].empty()) {
    json gs = json::array();
    for (std::size_t k = 0; k < c.g_schedule[0].size(); ++k)
      gs.push_back(json::array({c.g_schedule[0][k].first,
                                json::array({c.g_schedule[0][k].second, c.g_schedule[1][k].second,
                                             c.g_schedule[2][k].second})}));
    j["gravity"]["g_schedule"] = gs;
  }
  j["time"] = {{"end", c.t_end},
               {"max_steps", c.max_steps},
               {"dt", c.dt_fixed ? json(*c.dt_fixed) : json("auto")},
               {"dt_safety", c.dt_safety},
               {"stop_when_no_fluid", c.stop_when_no_fluid}};
  if (!c.dt_schedule.empty()) j["time"]["dt_schedule"] = series_json(c.dt_schedule);
  j["run"] = {{"skin", c.skin_auto ? json("auto") : json(c.skin)},
              {"seed", c.seed},
              {"decomposition_axis", c.decomposition_axis < 0 ? "longest" : std::string(1, "xyz"[c.decomposition_axis])},
              {"damping", {{"until", c.damping.until}, {"rate", c.damping.rate}}}};
  j["output"] = {{"snapshot_every", c.snapshot_every},
                 {"series_every", c.series_every},
                 {"checkpoint_every", c.checkpoint_every},
                 {"solids_every_snapshot", c.write_solids_every_snapshot}};
  j["stop"] = {{"max_compression", c.max_compression}, {"max_mach", c.max_mach}};
  j["body"] = json::array();
  for (const auto& b : c.bodies) {
    json jb = {{"name", b.name},   {"kind", b.kind},       {"shape", b.shape},
               {"overlap", b.overlap}, {"source_line", b.source_line}};
    auto water_json = [&] {
      const BodyWater& w = b.water;
      if (w.theta_given) jb["theta"] = w.theta;
      else jb.update({{"psi", w.psi}, {"psi_gradient", v3(w.psi_gradient)}, {"psi_origin", v3(w.psi_origin)}});
      if (!w.psi_schedule.empty()) jb["psi_schedule"] = series_json(w.psi_schedule);
      jb["fixed_head"] = w.fixed_head;
      if (w.free_drainage) jb["free_drainage"] = true;  // (only then: older records compare equal)
    };
    if (b.kind == "solid") {
      jb["material"] = b.material;
      jb["material_index"] = b.material_index;
      if (c.materials[b.material_index].porous) water_json();
    } else {
      jb["velocity"] = v3(b.velocity);
      if (b.water.given) water_json();  // (a file body's porous particles)
    }
    if (b.shape == "sphere") {
      jb["center"] = v3(b.center);
      jb["radius"] = b.radius;
    } else if (b.shape == "cylinder") {
      jb["center"] = v3(b.center);
      jb["radius"] = b.radius;
      jb["length"] = b.length;
      jb["axis"] = std::string(1, "xyz"[b.axis]);
    } else if (b.shape == "fracture") {
      const FractureSpec& f = b.fracture;
      json jf = {{"origin", v3(f.origin)},
                 {"width", f.width},
                 {"length", f.length},
                 {"aperture", f.aperture},
                 {"thickness", f.thickness},
                 {"backing", f.backing},
                 {"inclination_deg", f.inclination_deg},
                 {"walls", f.walls},
                 {"roughness", f.roughness}};
      if (f.walls == "independent") jf["facing_roughness"] = f.facing_roughness;
      if (f.roughness == "self-affine" || f.facing_roughness == "self-affine") {
        jf.update({{"zeta", f.zeta}, {"delta", f.delta}, {"seed", f.seed}});
        if (f.walls == "independent") jf["facing_seed"] = f.facing_seed;
      }
      jb["fracture"] = jf;
    } else if (b.shape == "file") {
      json types = json::object();
      for (const auto& [label, what] : b.file.types) types[label] = what;
      jb.update({{"file", b.file.path},
                 {"resolved", b.file.resolved},
                 {"format", b.file.format},
                 {"types", types},
                 {"kind_given", b.file.kind_given},
                 {"offset", v3(b.file.offset)}});
    } else {
      jb["lo"] = v3(b.lo);
      jb["hi"] = v3(b.hi);
    }
    if (b.shape == "surface") {
      const SurfaceSpec& s = b.surface;
      json js = {{"type", s.type},
                 {"base", s.base},
                 {"thickness", s.thickness},
                 {"inclination_deg", s.inclination_deg}};
      if (s.type == "bars" || s.type == "blocks") js.update({{"H", s.H}, {"l", s.l}, {"d", s.d}});
      if (s.type == "bars") js["bars_along"] = s.bars_along;
      if (s.type == "sinusoidal" || s.type == "dual-sinusoidal") js.update({{"A", s.A}, {"T", s.T}});
      if (s.type == "self-affine")
        js.update({{"zeta", s.zeta}, {"delta", s.delta}, {"seed", s.seed}});
      jb["surface"] = js;
    }
    j["body"].push_back(jb);
  }
  j["inflow"] = json::array();
  for (const auto& f : c.inflows) {
    json sched = json::array();
    for (const auto& [t, q] : f.schedule) sched.push_back(json::array({t, q}));
    j["inflow"].push_back({{"name", f.name},
                           {"lo", v3(f.lo)},
                           {"hi", v3(f.hi)},
                           {"schedule", sched},
                           {"start", f.start},
                           {"end", f.end},
                           {"velocity", v3(f.velocity)},
                           {"min_distance", f.min_distance},
                           {"spacing", f.spacing},
                           {"jitter", f.jitter},
                           {"fill", f.fill},
                           {"batch", f.batch},
                           {"mode", f.mode},
                           {"within", f.within},
                           {"downstream", v3(f.downstream)},
                           {"source_line", f.source_line}});
  }
  j["outflow"] = json::array();
  for (const auto& o : c.outflows) {
    const RegionSpec& r = o.region;
    json jo = {{"name", o.name}, {"shape", r.shape}, {"source_line", o.source_line}};
    if (r.shape == "box") {
      jo["lo"] = v3(r.lo);
      jo["hi"] = v3(r.hi);
    } else {
      jo["axis"] = std::string(1, "xyz"[r.axis]);
      jo["position"] = r.position;
      jo["side"] = r.below ? "below" : "above";
    }
    j["outflow"].push_back(jo);
  }
  // (only in a case that has one: the records of older cases compare equal)
  for (const auto& m : c.matrix_sources) {
    json sched = json::array();
    for (const auto& [t, q] : m.rate_schedule) sched.push_back(json::array({t, q}));
    json jm = {{"name", m.name}, {"lo", v3(m.lo)}, {"hi", v3(m.hi)}, {"rate", m.rate},
               {"psi_min", m.psi_min}, {"source_line", m.source_line}};
    if (!sched.empty()) jm["rate_schedule"] = sched;
    j["matrix_source"].push_back(jm);
  }
  return j;
}

std::string no_water_warning(const CaseConfig& c) {
  // (a file body may hold fluid; Richards-only mode has none by design)
  if (!c.navier_stokes || !c.inflows.empty() ||
      std::any_of(c.bodies.begin(), c.bodies.end(), [](const BodySpec& b) { return b.kind == "fluid" || b.shape == "file"; }))
    return "";
  // (water in a porous matrix alone: the Richards part moves it, Richards-only mode is the way)
  const bool matrix = std::any_of(c.materials.begin(), c.materials.end(), [](const SolidMaterial& m) { return m.porous; });
  if (matrix)
    return fmt::format("{}: no fluid body and no [[inflow]]: the only water is the porous matrix's, which "
                       "physics.navier_stokes = false (Richards-only mode, its own much longer time step) runs "
                       "without the Navier-Stokes part",
                       c.file);
  return fmt::format("{}: no fluid body and no [[inflow]]: the run has no water to move (only its solids); a body "
                     "with kind = \"fluid\" (the default kind) was meant?",
                     c.file);
}

}  // namespace pfsph

// What the analyze commands write (outputs.hpp).
#include "analyze/outputs.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace pfsph::cli {

// JSON output text: invalid UTF-8 in a string (a path of other bytes) becomes U+FFFD
// instead of an exception.
std::string json_text(const nlohmann::json& j) {
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

bool is_stdout_name(const std::string& path) { return path == "-"; }

namespace {
FILE* summary_stream = stdout;
}  // namespace

void summary_to_stderr() { summary_stream = stderr; }

void say(const char* format, ...) {
  va_list args;
  va_start(args, format);
  std::vfprintf(summary_stream, format, args);
  va_end(args);
}

void write_output(const std::string& path, std::string_view text) {
  try {
    // (/dev/stdout is written through descriptor 1, stdio's buffer flushed first)
    write_file_atomic(is_stdout_name(path) ? "/dev/stdout" : path, text);
  } catch (const std::runtime_error& e) {
    throw OutputWriteError(is_stdout_name(path) ? std::string("- (standard output): ") + e.what() : e.what());
  }
}

// Refuses an output that is an input or another output (the last write would win). Paths
// that exist and are not regular files (/dev/stdout, a FIFO) may repeat; "-" may not.
void check_outputs(const std::vector<std::pair<std::string, std::string>>& outputs,
                   const std::vector<std::pair<std::string, std::string>>& inputs) {
  auto same = [](const std::string& a, const std::string& b) {
    std::error_code ec;
    if (is_stdout_name(a) || is_stdout_name(b)) return false;  // (standard output: checked apart)
    if (b.empty() || (fs::exists(a, ec) && !fs::is_regular_file(a, ec))) return false;
    const fs::path ca = fs::weakly_canonical(a, ec), cb = fs::weakly_canonical(b, ec);
    return !ca.empty() && ca == cb;
  };
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const auto& [opt, path] = outputs[k];
    if (path.empty()) continue;
    for (const auto& [what, in] : inputs)
      if (!is_stdout_name(path) && same(path, in))
        throw std::runtime_error(fmt::format("{} {}: the same file as the {} {}: it would be overwritten",
                                             opt, path, what, in));
    for (std::size_t m = 0; m < k; ++m)
      if (is_stdout_name(path) && is_stdout_name(outputs[m].second))
        throw std::runtime_error(fmt::format("{} - and {} -: both would write to standard output; give one of them - "
                                             "and the other a file",
                                             outputs[m].first, opt));
      else if (!outputs[m].second.empty() && same(path, outputs[m].second))
        throw std::runtime_error(fmt::format("{} {} and {} {} name the same file: give each output its own",
                                             outputs[m].first, outputs[m].second, opt, path));
  }
}

std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char ch : v) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

void write_outputs(const nlohmann::json& j, const std::string& json_path, const std::string& csv_path,
                   const std::vector<std::string>& columns) {
  if (!json_path.empty()) write_output(json_path, json_text(j));
  if (!csv_path.empty()) {
    std::vector<std::string> keys = columns;
    if (keys.empty())
      for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
    std::string head, row;
    for (const std::string& k : keys) {
      const nlohmann::json& v = j.at(k);
      if ((!v.is_number() && !v.is_string()) || k == "warning") continue;  // (the warning: JSON only)
      head += (head.empty() ? "" : ",") + k;
      // (in two steps: "," + a temporary string trips GCC 12's -Wrestrict, a false positive)
      row += row.empty() ? "" : ",";
      row += v.is_string() ? csv_field(v.get<std::string>()) : fmt::format("{}", v.get<double>());
    }
    write_output(csv_path, head + "\n" + row + "\n");
  }
}

void Warnings::add(std::string w) {
  if (w.empty()) return;
  std::fprintf(stderr, "pfsph: warning: %s\n", w.c_str());
  list_.push_back(std::move(w));
}

std::string Warnings::joined() const {
  std::string j;
  for (const std::string& w : list_) {
    j += j.empty() ? "" : "; ";
    j += w;
  }
  return j;
}

void Warnings::into(nlohmann::json& j) const {
  j["warnings"] = list_;
  if (!list_.empty()) j["warning"] = joined();
}

double lattice_zero(double v, double dx) { return std::abs(v) <= 1e-9 * std::abs(dx) ? 0.0 : v; }

std::string num(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "nan"; }
std::string num6(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : "nan"; }

std::string percent_text(double pct, double bound) {
  std::string t = fmt::format("{:.3g}", pct);
  for (int digits = 4; digits <= 12 && std::isfinite(pct) && pct != bound && (pct < bound) != (std::stod(t) < bound);
       ++digits)
    t = fmt::format("{:.{}g}", pct, digits);
  return t;
}

}  // namespace pfsph::cli

#pragma once
// What the analyze commands write: JSON text, a one-row CSV of a result, numbers as text,
// and the check that no output replaces an input or another output.
#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/atomic_file.hpp"

namespace pfsph::cli {

// JSON output text: invalid UTF-8 in a string (a path of other bytes) becomes U+FFFD
// instead of an exception.
std::string json_text(const nlohmann::json& j);

// An output option's value "-": standard output (`--json - | python3 ...`).
bool is_stdout_name(const std::string& path);

// The text summary of an analyze command: printf to stdout, or to stderr once
// summary_to_stderr() was called (an output is "-": stdout then holds only that output).
void say(const char* format, ...) __attribute__((format(printf, 1, 2)));
void summary_to_stderr();

// (an output that could not be written throws pfsph::OutputWriteError, io/atomic_file.hpp:
// exit 5, as `pfsph run`'s output failures, not 2 for bad input)

// text to path ("-": standard output, after the summary printed so far), atomically
// (write_file_atomic); a failure throws OutputWriteError naming the path.
void write_output(const std::string& path, std::string_view text);

// Refuses an output that is an input or another output (the last write would win). Paths
// that exist and are not regular files (/dev/stdout, a FIFO) may repeat; "-" (standard output)
// may not: two outputs there could not be told apart.
// (outputs: option and path; inputs: what it is and path)
void check_outputs(const std::vector<std::pair<std::string, std::string>>& outputs,
                   const std::vector<std::pair<std::string, std::string>>& inputs);

// A CSV field (RFC 4180): quoted, its quotes doubled, when it holds a comma, a quote or a line
// break (a snapshot path "a,b/snap.vtu", a reason's text).
std::string csv_field(const std::string& v);

// j to json_path as JSON and to csv_path as a CSV of one row (its numbers and strings but
// its warning, in `columns`' order where given, else the keys' alphabetical order, which
// nlohmann::json keeps); an empty path is not written.
void write_outputs(const nlohmann::json& j, const std::string& json_path, const std::string& csv_path,
                   const std::vector<std::string>& columns = {});

// An analyze command's warnings: each printed on stderr as it is added ("pfsph: warning:
// ..."), and in the JSON output as the list `warnings` (empty without one: a message may
// hold "; " itself) and, for older scripts, joined by "; " into `warning`, which is absent
// without one.
class Warnings {
 public:
  void add(std::string w);  // (an empty text is no warning)
  bool empty() const { return list_.empty(); }
  const std::vector<std::string>& list() const { return list_; }
  std::string joined() const;
  void into(nlohmann::json& j) const;  // j["warnings"] = list(); j["warning"] = joined(), if there is one

 private:
  std::vector<std::string> list_;
};

// A coordinate computed from lattice positions (a sum of offsets: 8.8e-20 where 0 is meant)
// as 0 when it lies within 1e-9 dx of 0; else v.
double lattice_zero(double v, double dx);

// v as the shortest text that reads back the same, "nan" when it is not finite.
std::string num(double v);
// A value for the text output: 6 significant digits ("nan" when not finite).
std::string num6(double v);
// A percentage for a message that compares it with a bound (the 90 % of a warning): 3
// significant digits, more where those would round it onto or across the bound (89.96 %
// is "89.96", not "90").
std::string percent_text(double pct, double bound);

}  // namespace pfsph::cli

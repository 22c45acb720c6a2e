#include "io/series_csv.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "io/atomic_file.hpp"

namespace pfsph {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s;
}

}  // namespace

SeriesWriter::SeriesWriter(std::string path, std::vector<std::string> columns,
                           bool append_after_step, std::uint64_t restart_step)
    : path_(std::move(path)), columns_(std::move(columns)) {
  if (columns_.empty()) throw std::runtime_error("SeriesWriter '" + path_ + "': no columns");
  for (const auto& c : columns_)
    if (c.empty() || c.find_first_of(",\n\r\"") != std::string::npos)
      throw std::runtime_error("SeriesWriter '" + path_ + "': bad column name '" + c + "'");
  const std::string header = join(columns_);

  std::string kept = header + "\n";
  if (append_after_step && std::filesystem::exists(path_)) {
    auto step_it = std::find(columns_.begin(), columns_.end(), "step");
    if (step_it == columns_.end())
      throw std::runtime_error("SeriesWriter '" + path_ + "': append mode needs a 'step' column");
    const std::size_t step_col = static_cast<std::size_t>(step_it - columns_.begin());
    const std::string text = read_file(path_);
    // (emptied: a disk that filled, or a hand; not an internal mismatch of headers)
    if (text.empty())
      throw std::runtime_error(path_ + " is empty (0 bytes, not even its header): the rows of the run so far are "
                               "gone; restore it from a copy, or delete it to go on with a series that begins "
                               "at the checkpoint's step");
    std::stringstream in(text);
    std::string line;
    std::getline(in, line);
    if (line != header) {
      // A run begun by an older pfsph, whose series had fewer columns (the requested ones
      // begin with its header): it goes on in its own columns, so its rows stay aligned.
      const auto old_columns = split(line);
      const bool prefix = !old_columns.empty() && old_columns.size() < columns_.size() &&
                          std::equal(old_columns.begin(), old_columns.end(), columns_.begin()) &&
                          std::find(old_columns.begin(), old_columns.end(), "step") != old_columns.end();
      if (!prefix)
        throw std::runtime_error("SeriesWriter '" + path_ + "': existing header '" + line +
                                 "' differs from '" + header + "'");
      columns_ = old_columns;
      legacy_ = true;
      kept = line + "\n";
    }
    std::string damaged;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // last line without '\n': cut off by a kill mid-write
      const auto cells = split(line);
      double step = 0;
      bool row = cells.size() == columns_.size();
      if (row) {
        const std::string& c = cells[step_col];
        auto [ptr, ec] = std::from_chars(c.data(), c.data() + c.size(), step);
        row = ec == std::errc() && ptr == c.data() + c.size();
      }
      if (!row) {  // damaged (an edit, a disk error): set aside, not lost
        damaged += line + "\n";
        ++damaged_rows_;
        continue;
      }
      if (step <= static_cast<double>(restart_step)) {
        kept += line + "\n";
        last_kept_step_ = static_cast<long long>(step);
      }
    }
    if (damaged_rows_ > 0) {  // (before the rewrite: a failure here leaves the file as it was)
      std::string before;
      if (std::filesystem::exists(damaged_path())) before = read_file(damaged_path());
      write_file_atomic(damaged_path(), before + damaged);
    }
  }
  write_file_atomic(path_, kept);
  file_.reset(std::fopen(path_.c_str(), "a"));
  if (!file_)
    throw std::runtime_error("SeriesWriter: cannot open '" + path_ + "': " + std::strerror(errno));
  // (unbuffered: a row that fails to go out whole is cut back below, and no part of it
  // waits in a buffer to be written later)
  std::setvbuf(file_.get(), nullptr, _IONBF, 0);
}

void SeriesWriter::row(const std::vector<double>& values) {
  if (values.size() < columns_.size() || (values.size() > columns_.size() && !legacy_))
    throw std::runtime_error(fmt::format("SeriesWriter '{}': row has {} values, header has {} columns",
                                         path_, values.size(), columns_.size()));
  // %.17g round-trips every double and prints integer values (steps, counts) without a point.
  std::string line;
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (i) line += ',';
    line += fmt::format("{:.17g}", values[i]);
  }
  line += '\n';
  const int fd = fileno(file_.get());
  struct stat st {};
  const bool sized = ::fstat(fd, &st) == 0;
  if (std::fwrite(line.data(), 1, line.size(), file_.get()) != line.size() ||
      std::fflush(file_.get()) != 0) {
    const int err = errno;
    // A full disk may take part of the row: cut it off, so the file ends with whole rows.
    if (sized && S_ISREG(st.st_mode) && ::ftruncate(fd, st.st_size) == 0) std::clearerr(file_.get());
    throw std::runtime_error("SeriesWriter: cannot write '" + path_ + "': " + std::strerror(err));
  }
}

void SeriesWriter::sync() {
  if (::fsync(fileno(file_.get())) != 0)
    throw std::runtime_error("SeriesWriter: cannot write '" + path_ + "' to the disk: " + std::strerror(errno));
}

int SeriesTable::column(const std::string& name) const {
  for (std::size_t k = 0; k < columns.size(); ++k)
    if (columns[k] == name) return int(k);
  return -1;
}

std::vector<double> SeriesTable::values(const std::string& name) const {
  const int k = column(name);
  if (k < 0) throw std::runtime_error(fmt::format("{}: no column '{}'", path, name));
  std::vector<double> v;
  v.reserve(rows.size());
  for (const auto& r : rows) v.push_back(r[std::size_t(k)]);
  return v;
}

SeriesTable read_series(const std::string& path) {
  // (before the open, which blocks on a FIFO; a directory is not an empty file)
  if (const std::string why = unreadable_file_reason(path); !why.empty())
    throw std::runtime_error(fmt::format("{}: cannot open ({})", path, why));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open ({})", path, std::strerror(errno)));
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  SeriesTable t;
  t.path = path;
  std::size_t pos = 0, line_no = 0;
  // A run writes its rows in time and step order, and a restart rewrites the file so (the rows
  // after its checkpoint dropped): a row whose time or step goes back, or a step written twice,
  // is a damaged or edited file, whose rates and curves would come out wrong without a word.
  int time_col = -1, step_col = -1;
  std::size_t prev_line = 0;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a last line without '\n': a row being written
    // (a CR before the '\n': the file saved by a spreadsheet or a Windows editor)
    const std::string line = text.substr(pos, end - pos - (end > pos && text[end - 1] == '\r' ? 1 : 0));
    pos = end + 1;
    ++line_no;
    if (line_no == 1) {
      t.columns = split(line);
      if (t.columns.empty() || t.columns[0].empty())
        throw std::runtime_error(fmt::format("{}:1: empty header (expected column names)", path));
      time_col = t.column("time");
      step_col = t.column("step");
      continue;
    }
    if (line.empty()) continue;
    const auto cells = split(line);
    if (cells.size() != t.columns.size())
      throw std::runtime_error(fmt::format("{}:{}: {} values, the header has {} columns", path, line_no,
                                           cells.size(), t.columns.size()));
    std::vector<double> row(cells.size());
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const std::string& c = cells[k];
      char* stop = nullptr;
      row[k] = std::strtod(c.c_str(), &stop);  // (accepts nan and inf, unlike from_chars' defaults)
      if (c.empty() || stop != c.c_str() + c.size())
        throw std::runtime_error(fmt::format("{}:{}: column '{}': '{}' is not a number", path, line_no,
                                             t.columns[k], c));
    }
    if (!t.rows.empty()) {
      const std::vector<double>& prev = t.rows.back();
      for (const int k : {time_col, step_col}) {
        if (k < 0) continue;
        const double a = prev[std::size_t(k)], b = row[std::size_t(k)];
        const bool step = k == step_col;
        // (a nan is left to the column's reader, which refuses it where it reads it)
        if (b < a || (step && b == a))
          throw std::runtime_error(fmt::format(
              "{}:{}: {} {}{} {} line {}'s {}{}: expected the rows in {} order, as a run writes them "
              "(a restart rewrites the file so): the rows are out of order, the file damaged or edited",
              path, line_no, t.columns[std::size_t(k)], b, step ? "" : " s", b == a ? "repeats" : "is before", prev_line,
              a, step ? "" : " s", step ? "step" : "time"));
      }
    }
    prev_line = line_no;
    t.rows.push_back(std::move(row));
  }
  if (t.columns.empty()) throw std::runtime_error(fmt::format("{}: empty file (expected a header line)", path));
  return t;
}

}  // namespace pfsph

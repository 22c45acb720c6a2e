#pragma once
// Time series output (series.csv): one row of numbers per sampled step, flushed per row so a
// killed run keeps what it wrote. On restart the rows after the restart step are dropped, so
// the file reads as if the run had never been interrupted.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace pfsph {

class SeriesWriter {
 public:
  // Creates `path` with a header line, or (append_after_step) keeps the existing rows whose
  // `step` column is <= restart_step, rewrites the file atomically and appends after them.
  // Append mode needs a "step" column and an existing header equal to `columns`; a missing
  // file is created anew. An existing header that is a leading part of `columns` (a run
  // begun by an older version) is kept: rows then carry only its columns (legacy()).
  SeriesWriter(std::string path, std::vector<std::string> columns, bool append_after_step = false,
               std::uint64_t restart_step = 0);
  // One line, %.17g per value (integer values print as integers); flushed. Throws if
  // values.size() differs from the column count (in legacy mode: is below it; the extra
  // trailing values are dropped).
  void row(const std::vector<double>& values);

  const std::string& path() const { return path_; }
  // Step of the last row kept from an existing file in append mode; -1 if none.
  long long last_kept_step() const { return last_kept_step_; }
  const std::vector<std::string>& columns() const { return columns_; }
  bool legacy() const { return legacy_; }
  // Append mode: the lines of the existing file that were no row (a wrong number of cells,
  // no step): left out of the rewritten file and kept in `damaged_path()` (appended), where
  // the caller says so. 0 when there were none.
  std::size_t damaged_rows() const { return damaged_rows_; }
  std::string damaged_path() const { return path_ + ".damaged"; }
  // Flushes the rows to the disk (fsync): a checkpoint written after it has its rows there.
  void sync();

 private:
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::string path_;
  std::vector<std::string> columns_;
  std::unique_ptr<std::FILE, Closer> file_;
  long long last_kept_step_ = -1;
  bool legacy_ = false;
  std::size_t damaged_rows_ = 0;
};

// A series.csv read back (analysis tools): the header's column names and one row of numbers
// per line ("nan" and "inf" allowed).
struct SeriesTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  // Index of a column, or -1 when the file has none of that name.
  int column(const std::string& name) const;
  // The values of one column; throws naming `path` and the column when it is missing.
  std::vector<double> values(const std::string& name) const;
  std::string path;
};

// Reads a file written by SeriesWriter; throws std::runtime_error naming the file and line
// (a missing file, an empty header, a row with the wrong number of cells or a non-number, a
// row whose `time` or `step` goes back or whose step repeats the row before: out of order).
SeriesTable read_series(const std::string& path);

}  // namespace pfsph

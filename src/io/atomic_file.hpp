#pragma once
// Crash-safe file output: a reader (or a restart after a kill) sees either the old file or the
// complete new one, never a partial write.
#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

namespace pfsph {

// An output that could not be written (disk full, permissions, no such directory, a closed
// stdout): the commands that write files (analyze, export, check --json) exit 5 for it, as
// `pfsph run`'s output failures, not 2 (bad input). The writers below throw a plain
// std::runtime_error; a command turns it into this where it writes its output.
struct OutputWriteError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Write `bytes` to path + ".tmp.<pid>" (a shorter name where that one would exceed NAME_MAX), fsync it, rename it over `path`, fsync the directory.
// If `keep_previous_as` is non-empty and `path` exists, `path` is first renamed to it (the
// checkpoint keeps its predecessor this way). Throws std::runtime_error naming the path and
// the errno text on failure; the temp file is removed. A symbolic link is followed (the file
// it points at is replaced); an existing FIFO or device (/dev/stdout, also when it is a pipe or
// a socket) is written in place. A name of one of this process's descriptors (/dev/stdout,
// /dev/stderr, /dev/fd/N, /proc/self/fd/N) is written through that descriptor at its offset
// (stdio's buffer flushed first), so `> file` gets what was printed and the bytes in order.
void write_file_atomic(const std::string& path, std::string_view bytes,
                       const std::string& keep_previous_as = "");
// The same for a file made of several parts, written one after the other (a large payload
// needs no copy joined to its header).
void write_file_atomic(const std::string& path, std::initializer_list<std::string_view> parts,
                       const std::string& keep_previous_as = "");

// The same for a file written piece by piece (a snapshot or checkpoint streamed from several
// ranks): appended (and, for a header known last, overwritten) in path + ".tmp.<pid>", which
// commit() syncs and renames over `path` as above. Destroyed without commit(), or after an
// error (std::runtime_error naming the path), the temp file is removed and `path` untouched.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::string path, std::string keep_previous_as = "");
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void append(std::string_view bytes);
  void write_at(std::uint64_t offset, std::string_view bytes);  // over bytes already written
  std::uint64_t size() const { return size_; }
  void commit();

 private:
  [[noreturn]] void abort_with(const std::string& what, const std::string& p, int err);
  // direct_: an existing non-regular file or a stream (/dev/stdout), written in place (set
  // while path_ is resolved, so declared before it)
  bool committed_ = false, direct_ = false;
  std::string path_, keep_, tmp_;
  int fd_ = -1;
  std::uint64_t size_ = 0, written_ = 0;  // written_: the bytes in order from the start
  std::uint64_t base_ = 0;  // in place: the stream's offset when opened (byte 0 of ours)
};

// Whether `path` (or a symbolic link on the way) names a stream, a name under /dev or /proc
// (/dev/stdout, /proc/self/fd/1), which the writers above write in place.
bool is_stream_path(const std::string& path);

// Why `path` (its symbolic links followed) cannot be read as a file: "" for a regular file;
// else the reason, from stat() alone, without opening it: open() of a FIFO waits for a writer
// (for ever, deaf to SIGTERM's stop flag), and a device such as /dev/zero never ends. E.g.
// "not a regular file (a FIFO: reading one waits for a writer)", "it is a directory, not a
// file", or the errno text ("No such file or directory", "Too many levels of symbolic links").
std::string unreadable_file_reason(const std::string& path);
// Throws std::runtime_error "<what> '<path>': <reason>" unless unreadable_file_reason is "".
// Every reader of an input file calls it (or the reason) before its open().
void require_regular_file(const std::string& path, const std::string& what = "cannot open");

// Whole file contents; throws std::runtime_error naming the path on failure (also for a path
// that is not a regular file: require_regular_file, checked before the file is opened).
std::string read_file(const std::string& path);

}  // namespace pfsph

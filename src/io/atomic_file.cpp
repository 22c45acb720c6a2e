#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace pfsph {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(what + " '" + path + "': " + std::strerror(err));
}

// fsync the directory holding `path` so the rename itself survives a power loss.
void fsync_parent_dir(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail("cannot open directory", dir, errno);
  int rc = ::fsync(fd);
  int err = errno;
  ::close(fd);
  // Some file systems refuse fsync on directories (EINVAL); the data is already synced.
  if (rc != 0 && err != EINVAL) fail("cannot fsync directory", dir, err);
}

// A name of one of this process's descriptors: /dev/stdout, /dev/stderr, /dev/fd/N,
// /proc/self/fd/N (or /proc/thread-self/fd/N, /proc/<our pid>/fd/N): an open stream, written
// in place, not a file to replace. Other names under /dev or /proc are what they lead to (a
// regular file in /dev/shm, or behind /proc/self/cwd, is replaced like any other; a FIFO or
// a device is written in place, as everywhere).
bool is_stream_name(const std::filesystem::path& p) {
  const std::string s = p.lexically_normal().string();
  if (s == "/dev/stdout" || s == "/dev/stderr") return true;
  for (const std::string& prefix : {std::string("/dev/fd/"), std::string("/proc/self/fd/"),
                                   std::string("/proc/thread-self/fd/"),
                                   "/proc/" + std::to_string(::getpid()) + "/fd/"})
    if (s.starts_with(prefix) && s.size() > prefix.size() &&
        s.find_first_not_of("0123456789", prefix.size()) == std::string::npos)
      return true;
  return false;
}

// `path` with its symbolic links followed (each link's target, relative to the link's folder),
// so the rename replaces the file the link points at, not the link. `stream`: the path or a
// link on the way names a stream (is_stream_name).
std::string resolve_links(const std::string& path, bool& stream) {
  namespace fs = std::filesystem;
  fs::path p = path;
  stream = is_stream_name(p);
  for (int hops = 0; hops < 40; ++hops) {  // (the kernel's own limit on a chain of links)
    std::error_code ec;
    // A stream's name (/dev/stdout, /dev/fd/1, /proc/self/fd/1) is written in place, through
    // its links as given: their "target" of a pipe or socket ("pipe:[N]") is no path, but
    // open() follows them to the stream itself.
    if (stream) return p.string();
    if (!fs::is_symlink(p, ec)) return p.string();
    const fs::path t = fs::read_symlink(p, ec);
    if (ec) fail("cannot read the link", p.string(), ec.value());
    p = t.is_absolute() ? t : p.parent_path() / t;
    stream = stream || is_stream_name(p);
  }
  fail("cannot follow the links of", path, ELOOP);
}

// The temp file beside `path`: path + ".tmp.<pid>", or, where that name would be longer than
// a file name may be (NAME_MAX, 255 bytes), the name cut short and a hash of the whole name.
std::string temp_name_for(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  const fs::path p = path;
  const std::string base = p.filename().string();
  constexpr std::size_t kNameMax = 255;
  if (base.size() + suffix.size() <= kNameMax) return path + suffix;
  char hash[24];
  std::snprintf(hash, sizeof hash, ".%016zx", std::hash<std::string>{}(base));
  const std::string shorter = base.substr(0, kNameMax - suffix.size() - std::strlen(hash)) + hash + suffix;
  return (p.parent_path() / shorter).string();
}

// The descriptor a stream's name stands for in this process: /dev/stdout 1, /dev/stderr 2,
// /dev/fd/N and /proc/self/fd/N (or /proc/<our pid>/fd/N) N; -1 for other names or a
// descriptor that is not open.
int own_descriptor(const std::string& path) {
  const std::string s = std::filesystem::path(path).lexically_normal().string();
  int fd = -1;
  if (s == "/dev/stdout") fd = 1;
  else if (s == "/dev/stderr") fd = 2;
  else {
    std::string digits;
    for (const std::string& prefix : {std::string("/dev/fd/"), std::string("/proc/self/fd/"),
                                     std::string("/proc/thread-self/fd/"),
                                     "/proc/" + std::to_string(::getpid()) + "/fd/"})
      if (s.starts_with(prefix)) digits = s.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
      return -1;
    fd = std::stoi(digits);
  }
  return ::fcntl(fd, F_GETFD) == -1 ? -1 : fd;
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::string path, std::string keep_previous_as)
    : path_(resolve_links(path, direct_)), keep_(std::move(keep_previous_as)),
      tmp_(temp_name_for(path_)) {
  // An existing FIFO, device or stream (/dev/stdout) is written in place: a rename would
  // replace it by a regular file.
  // (a stream name whose descriptor is closed, `>&-`: an error, not a file made in its place)
  if (direct_ && own_descriptor(path_) < 0)
    throw std::runtime_error("cannot write to '" + path_ + "': this process has no such open descriptor "
                             "(closed, as by >&-)");
  struct stat st {};
  if (::stat(path_.c_str(), &st) == 0 && (direct_ || !S_ISREG(st.st_mode))) {
    if (S_ISDIR(st.st_mode)) fail("cannot write", path_, EISDIR);
    direct_ = true;
    // One of this process's own descriptors (/dev/stdout, /dev/fd/N) is written through it,
    // at its offset: opened anew, a regular file stdout is redirected to (`> out.xyz`) would
    // be written from its start, and what this process printed before (or after) overwritten.
    if (const int own = own_descriptor(path_); own >= 0) {
      if (own == 1) std::fflush(stdout);
      if (own == 2) std::fflush(stderr);
      fd_ = ::fcntl(own, F_DUPFD_CLOEXEC, 0);
      if (fd_ < 0) fail("cannot write to", path_, errno);
      const off_t at = ::lseek(fd_, 0, SEEK_CUR);
      base_ = at > 0 ? std::uint64_t(at) : 0;
      return;
    }
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) fail("cannot open", path_, errno);
    return;
  }
  direct_ = false;
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) fail("cannot create a temp file for", path_, errno);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !direct_) ::unlink(tmp_.c_str());
}

void AtomicFileWriter::abort_with(const std::string& what, const std::string& p, int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!direct_) ::unlink(tmp_.c_str());
  fail(what, p, err);
}

void AtomicFileWriter::write_at(std::uint64_t offset, std::string_view bytes) {
  if (fd_ < 0) throw std::logic_error("AtomicFileWriter: write after commit or failure");
  const char* data = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    // (in place, a FIFO cannot seek: what follows the bytes written goes on with write)
    const ssize_t w = direct_ && offset == written_ ? ::write(fd_, data, left)
                                                    : ::pwrite(fd_, data, left, off_t(base_ + offset));
    if (w < 0) {
      if (errno == EINTR) continue;
      abort_with("cannot write", path_, errno);
    }
    if (offset == written_) written_ += std::uint64_t(w);
    data += w;
    offset += std::uint64_t(w);
    left -= static_cast<std::size_t>(w);
  }
}

void AtomicFileWriter::append(std::string_view bytes) {
  write_at(size_, bytes);
  size_ += bytes.size();
}

void AtomicFileWriter::commit() {
  if (fd_ < 0) throw std::logic_error("AtomicFileWriter: commit twice or after a failure");
  // (a FIFO or terminal cannot be synced: EINVAL there is no error)
  if (::fsync(fd_) != 0 && !(direct_ && (errno == EINVAL || errno == EROFS)))
    abort_with("cannot fsync", path_, errno);
  const int rc = ::close(fd_);
  fd_ = -1;
  if (rc != 0) abort_with("cannot close", path_, errno);
  if (direct_) {
    committed_ = true;
    return;
  }
  if (!keep_.empty() && ::access(path_.c_str(), F_OK) == 0 && ::rename(path_.c_str(), keep_.c_str()) != 0)
    abort_with("cannot rename to '" + keep_ + "'", path_, errno);
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) abort_with("cannot rename temp file over", path_, errno);
  committed_ = true;
  fsync_parent_dir(path_);
}

void write_file_atomic(const std::string& path, std::string_view bytes,
                       const std::string& keep_previous_as) {
  write_file_atomic(path, std::initializer_list<std::string_view>{bytes}, keep_previous_as);
}

void write_file_atomic(const std::string& path, std::initializer_list<std::string_view> parts,
                       const std::string& keep_previous_as) {
  AtomicFileWriter w(path, keep_previous_as);
  for (const std::string_view bytes : parts) w.append(bytes);
  w.commit();
}

bool is_stream_path(const std::string& path) {
  bool stream = false;
  try {
    resolve_links(path, stream);
  } catch (const std::runtime_error&) {
    return false;  // (a link that cannot be followed: the writer reports it)
  }
  return stream;
}

std::string unreadable_file_reason(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::strerror(errno);
  const mode_t m = st.st_mode;
  if (S_ISREG(m)) return {};
  if (S_ISDIR(m)) return "it is a directory, not a file";
  if (S_ISFIFO(m)) return "not a regular file (a FIFO: reading one waits for a writer)";
  if (S_ISCHR(m)) return "not a regular file (a character device)";
  if (S_ISBLK(m)) return "not a regular file (a block device)";
  if (S_ISSOCK(m)) return "not a regular file (a socket)";
  return "not a regular file";
}

void require_regular_file(const std::string& path, const std::string& what) {
  if (const std::string why = unreadable_file_reason(path); !why.empty())
    throw std::runtime_error(what + " '" + path + "': " + why);
}

std::string read_file(const std::string& path) {
  require_regular_file(path);  // (before the open, which blocks on a FIFO)
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open", path, errno);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail("cannot read", path, errno);
  return std::move(ss).str();
}

}  // namespace pfsph

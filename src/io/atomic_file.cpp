#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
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

}  // namespace

void write_file_atomic(const std::string& path, std::string_view bytes,
                       const std::string& keep_previous_as) {
  write_file_atomic(path, std::initializer_list<std::string_view>{bytes}, keep_previous_as);
}

void write_file_atomic(const std::string& path, std::initializer_list<std::string_view> parts,
                       const std::string& keep_previous_as) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create", tmp, errno);
  auto abort_with = [&](const std::string& what, const std::string& p, int err) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    fail(what, p, err);
  };
  for (const std::string_view bytes : parts) {
    const char* data = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      ssize_t w = ::write(fd, data, left);
      if (w < 0) {
        if (errno == EINTR) continue;
        abort_with("cannot write", tmp, errno);
      }
      data += w;
      left -= static_cast<std::size_t>(w);
    }
  }
  if (::fsync(fd) != 0) abort_with("cannot fsync", tmp, errno);
  int rc = ::close(fd);
  fd = -1;
  if (rc != 0) abort_with("cannot close", tmp, errno);
  if (!keep_previous_as.empty() && ::access(path.c_str(), F_OK) == 0 &&
      ::rename(path.c_str(), keep_previous_as.c_str()) != 0)
    abort_with("cannot rename to '" + keep_previous_as + "'", path, errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0) abort_with("cannot rename temp file over", path, errno);
  fsync_parent_dir(path);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open", path, errno);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail("cannot read", path, errno);
  return std::move(ss).str();
}

}  // namespace pfsph

#include "io/checkpoint.hpp"

#include <bit>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <cerrno>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>
#include <optional>
#include <type_traits>

#include <fmt/format.h>

#include "io/atomic_file.hpp"
#include "core/warning_log.hpp"

namespace pfsph {
namespace {

static_assert(std::endian::native == std::endian::little, "checkpoint format is little-endian");

constexpr char kMagic[8] = {'P', 'F', 'S', 'P', 'H', 'C', 'K', 'P'};
// 2: + engine_state blob; 3: + Richards arrays, state; 4: + the proximity ratio (a snapshot
// written at the restart step, of output that failed there, shows the step's own)
constexpr std::uint32_t kVersion = 4;
constexpr std::uint32_t kOldestVersion = 2;  // still loadable (Richards fields get defaults)
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8 + 8;
constexpr std::size_t kBytesPerParticle = 10 * 8 + 1 + 2 + 8;  // 10 doubles, kind, material, id

// FNV-1a 64: the checksum of the payload, continued block by block when read in parts.
constexpr std::uint64_t kFnvBasis = 0xcbf29ce484222325ull;
std::uint64_t fnv1a64_update(std::uint64_t h, const char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

struct Writer {
  std::string buf;
  template <class T>
  void put(const T& v) { buf.append(reinterpret_cast<const char*>(&v), sizeof v); }
  template <class T>
  void put_n(const std::vector<T>& v, std::size_t n) {
    buf.append(reinterpret_cast<const char*>(v.data()), n * sizeof(T));
  }
};

struct Reader {
  std::string_view s;
  std::size_t pos = 0;
  void raw(void* dst, std::size_t n) {
    if (n > s.size() - pos) throw std::runtime_error("payload ends early");
    if (n) std::memcpy(dst, s.data() + pos, n);
    pos += n;
  }
  template <class T>
  T get() {
    T v;
    raw(&v, sizeof v);
    return v;
  }
  template <class T>
  void get_n(std::vector<T>& v, std::size_t n) {
    if (n > (s.size() - pos) / sizeof(T)) throw std::runtime_error("payload ends early");
    v.resize(n);
    raw(v.data(), n * sizeof(T));
  }
};

}  // namespace

void save_checkpoint(const std::string& dir, const Particles& p, const CheckpointMeta& m,
                     const Communicator& comm) {
  const std::size_t n = p.n_local;
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &p.rho})
    if (v->size() < n) throw std::runtime_error("save_checkpoint: a state array is shorter than n_local");
  if (p.kind.size() < n || p.material.size() < n || p.id.size() < n || p.theta.size() < n ||
      p.psi.size() < n || p.head_fixed.size() < n || p.proximity_ratio.size() < n)
    throw std::runtime_error("save_checkpoint: kind/material/id/theta/psi/head_fixed/proximity_ratio shorter "
                             "than n_local");
  const std::uint64_t n_all = comm.sum(std::uint64_t(n));  // (every rank's, in rank order)

  std::optional<AtomicFileWriter> file;
  std::uint64_t hash = kFnvBasis;
  auto put = [&](std::string_view bytes) {
    file->append(bytes);
    hash = fnv1a64_update(hash, bytes.data(), bytes.size());
  };
  if (comm.root()) {
    std::filesystem::create_directories(dir);
    const std::string main = (std::filesystem::path(dir) / "checkpoint.bin").string();
    const std::string prev = (std::filesystem::path(dir) / "checkpoint.prev.bin").string();
    // Temp file synced first; then old main -> prev, temp -> main (AtomicFileWriter). A kill
    // between the two renames leaves only prev, which load_checkpoint falls back to.
    file.emplace(main, prev);
    file->append(std::string(kHeaderBytes, '\0'));  // (written last: it holds the checksum)
    put(std::string_view(reinterpret_cast<const char*>(&n_all), 8));
  }
  auto array = [&](const auto& v) {
    using T = std::decay_t<decltype(v[0])>;
    comm.gather_each(std::string_view(reinterpret_cast<const char*>(v.data()), n * sizeof(T)),
                     [&put](int, std::string_view b) { put(b); });
  };
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &p.rho}) array(*v);
  array(p.kind);  // Kind is a uint8_t enum
  array(p.material);
  array(p.id);
  array(p.theta);
  array(p.psi);
  array(p.head_fixed);
  array(p.proximity_ratio);
  if (!file) return;
  Writer w;
  w.put(m.time);
  w.put(m.dt);
  w.put(m.step);
  w.put(m.next_id);
  w.put(static_cast<std::uint64_t>(m.rng_state.size()));
  w.put_n(m.rng_state, m.rng_state.size());
  w.put(static_cast<std::uint64_t>(m.extra_json.size()));
  w.buf += m.extra_json;
  w.put(static_cast<std::uint64_t>(m.engine_state.size()));
  w.buf += m.engine_state;
  w.put(static_cast<std::uint64_t>(m.richards_state.size()));
  w.buf += m.richards_state;
  put(w.buf);

  Writer h;
  h.buf.append(kMagic, 8);
  h.put(kVersion);
  h.put(std::uint32_t{0});
  h.put(static_cast<std::uint64_t>(file->size() - kHeaderBytes));
  h.put(hash);
  file->write_at(0, h.buf);
  file->commit();
}

namespace {
struct Fd {  // a file descriptor closed on scope exit
  int fd = -1;
  ~Fd() { if (fd >= 0) ::close(fd); }
};

// Reads exactly n bytes at offset off; throws naming the file.
void pread_exact(int fd, const std::string& path, void* dst, std::size_t n, std::uint64_t off) {
  char* d = static_cast<char*>(dst);
  while (n > 0) {
    const ssize_t r = ::pread(fd, d, n, off_t(off));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) throw std::runtime_error("'" + path + "': cannot read (" + (r < 0 ? std::strerror(errno) : "ends early") + ")");
    d += r;
    n -= std::size_t(r);
    off += std::uint64_t(r);
  }
}
}  // namespace

CheckpointFile::CheckpointFile(const std::string& path, bool verify) : path_(path) {
  require_regular_file(path, "cannot read");  // (before the open, which blocks on a FIFO)
  Fd f;
  f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (f.fd < 0) throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
  const std::uint64_t file_bytes = std::uint64_t(st.st_size);
  char head[kHeaderBytes];
  if (file_bytes < kHeaderBytes) throw std::runtime_error("'" + path + "' is not a pfsph checkpoint (bad magic or too short)");
  pread_exact(f.fd, path, head, kHeaderBytes, 0);
  if (std::memcmp(head, kMagic, 8) != 0)
    throw std::runtime_error("'" + path + "' is not a pfsph checkpoint (bad magic or too short)");
  Reader h{std::string_view(head, kHeaderBytes)};
  h.pos = 8;
  version_ = h.get<std::uint32_t>();
  h.get<std::uint32_t>();
  const auto payload_bytes = h.get<std::uint64_t>();
  const auto checksum = h.get<std::uint64_t>();
  if (version_ < kOldestVersion || version_ > kVersion)
    throw std::runtime_error(fmt::format("'{}': checkpoint format version {}, this build reads {} to {}",
                                         path, version_, kOldestVersion, kVersion));
  if (file_bytes - kHeaderBytes != payload_bytes)
    throw std::runtime_error(fmt::format("'{}': truncated or oversized checkpoint ({} payload bytes, header says {})",
                                         path, file_bytes - kHeaderBytes, payload_bytes));
  if (verify) {  // (streamed: the file is never held whole)
    std::vector<char> block(std::size_t(1) << 24);
    std::uint64_t hash = kFnvBasis;
    for (std::uint64_t off = 0; off < payload_bytes;) {
      const std::size_t len = std::size_t(std::min<std::uint64_t>(block.size(), payload_bytes - off));
      pread_exact(f.fd, path, block.data(), len, kHeaderBytes + off);
      hash = fnv1a64_update(hash, block.data(), len);
      off += len;
    }
    if (hash != checksum) throw std::runtime_error("'" + path + "': checkpoint checksum mismatch (file corrupt)");
  }
  try {
    if (payload_bytes < 8) throw std::runtime_error("payload ends early");
    pread_exact(f.fd, path, &n_, 8, kHeaderBytes);
    // Reject absurd counts before reading further.
    if (n_ > payload_bytes / kBytesPerParticle) throw std::runtime_error("particle count exceeds the payload");
    const std::uint64_t per = kBytesPerParticle + (version_ >= 3 ? 8 + 8 + 1 : 0) + (version_ >= 4 ? 4 : 0);
    if (8 + n_ * per > payload_bytes) throw std::runtime_error("payload ends early");
    const std::uint64_t tail_at = 8 + n_ * per;
    std::string tail(std::size_t(payload_bytes - tail_at), '\0');
    pread_exact(f.fd, path, tail.data(), tail.size(), kHeaderBytes + tail_at);
    Reader r{tail};
    meta_.time = r.get<double>();
    meta_.dt = r.get<double>();
    meta_.step = r.get<std::uint64_t>();
    meta_.next_id = r.get<std::uint64_t>();
    const auto k = r.get<std::uint64_t>();
    r.get_n(meta_.rng_state, k);
    auto blob = [&r, &tail](std::string& to) {
      const auto len = r.get<std::uint64_t>();
      if (len > tail.size() - r.pos) throw std::runtime_error("payload ends early");
      to.assign(tail, r.pos, len);
      r.pos += len;
    };
    blob(meta_.extra_json);
    blob(meta_.engine_state);
    if (version_ >= 3) blob(meta_.richards_state);
    if (r.pos != tail.size()) throw std::runtime_error("trailing bytes after the payload");
  } catch (const std::exception& e) {
    if (std::string_view(e.what()).starts_with("'")) throw;
    throw std::runtime_error("'" + path + "': " + e.what());
  }
}

CheckpointFile CheckpointFile::open(const std::string& dir, bool warn) {
  const std::string main = (std::filesystem::path(dir) / "checkpoint.bin").string();
  const std::string prev = (std::filesystem::path(dir) / "checkpoint.prev.bin").string();
  std::string main_error;
  try {
    return CheckpointFile(main);
  } catch (const std::exception& e) {
    main_error = e.what();
  }
  if (!std::filesystem::exists(prev))
    throw std::runtime_error("cannot load checkpoint: " + main_error);
  if (warn) pfsph::warn(main_error + "; falling back to '" + prev + "'");
  try {
    return CheckpointFile(prev);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot load checkpoint: " + main_error + "; fallback failed: " + e.what());
  }
}

// Offset (from the file's start) and element size of state array a, in file order: x y z vx
// vy vz ax ay az rho (0-9), kind (10), material (11), id (12), theta psi head_fixed (13-15),
// proximity_ratio (16).
std::pair<std::uint64_t, std::size_t> CheckpointFile::array_at(int a) const {
  static constexpr std::size_t kSize[17] = {8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 1, 2, 8, 8, 8, 1, 4};
  std::uint64_t off = kHeaderBytes + 8;
  for (int b = 0; b < a; ++b) off += n_ * kSize[b];
  return {off, kSize[a]};
}

void CheckpointFile::read_array(int a, void* dst, const std::vector<std::uint64_t>* which) const {
  Fd f;
  require_regular_file(path_, "cannot read");  // (replaced since it was checked: not by a FIFO)
  f.fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (f.fd < 0) throw std::runtime_error("cannot read '" + path_ + "': " + std::strerror(errno));
  const auto [off, size] = array_at(a);
  char* out = static_cast<char*>(dst);
  if (!which) {
    pread_exact(f.fd, path_, out, std::size_t(n_) * size, off);
    return;
  }
  // The chosen elements, window by window: windows holding none of them are not read.
  constexpr std::uint64_t kWindow = std::uint64_t(1) << 17;  // elements
  std::vector<char> buf;
  for (std::size_t k = 0; k < which->size();) {
    const std::uint64_t w0 = (*which)[k] / kWindow * kWindow, w1 = std::min(n_, w0 + kWindow);
    buf.resize(std::size_t(w1 - w0) * size);
    pread_exact(f.fd, path_, buf.data(), buf.size(), off + w0 * size);
    for (; k < which->size() && (*which)[k] < w1; ++k)
      std::memcpy(out + k * size, buf.data() + ((*which)[k] - w0) * size, size);
  }
}

void CheckpointFile::check_kinds(const std::vector<Kind>& k) const {
  for (const Kind c : k)
    if (std::uint8_t(c) > 1) throw std::runtime_error(fmt::format("'{}': bad particle kind {}", path_, int(c)));
}

std::vector<Kind> CheckpointFile::kinds() const {
  std::vector<Kind> k(n_);
  read_array(10, k.data(), nullptr);
  check_kinds(k);
  return k;
}

std::vector<std::uint16_t> CheckpointFile::materials() const {
  std::vector<std::uint16_t> m(n_);
  read_array(11, m.data(), nullptr);
  return m;
}

std::vector<double> CheckpointFile::coordinate(int axis) const {
  std::vector<double> c(n_);
  read_array(axis, c.data(), nullptr);
  return c;
}

void CheckpointFile::read(Particles& p, const std::vector<std::uint64_t>* which) const {
  if (which)
    for (std::size_t k = 0; k < which->size(); ++k)
      if ((*which)[k] >= n_ || (k > 0 && (*which)[k] <= (*which)[k - 1]))
        throw std::runtime_error("CheckpointFile::read: indices must increase and lie below the count");
  const std::size_t n = which ? which->size() : std::size_t(n_);
  Particles q;  // read into a scratch object so `p` is untouched on error
  q.resize(n);
  q.n_local = n;
  int a = 0;
  for (auto* v : {&q.x, &q.y, &q.z, &q.vx, &q.vy, &q.vz, &q.ax, &q.ay, &q.az, &q.rho})
    read_array(a++, v->data(), which);
  read_array(10, q.kind.data(), which);
  check_kinds(q.kind);
  read_array(11, q.material.data(), which);
  read_array(12, q.id.data(), which);
  if (version_ >= 3) {
    read_array(13, q.theta.data(), which);
    read_array(14, q.psi.data(), which);
    read_array(15, q.head_fixed.data(), which);
  } else {  // before the Richards part: fluid Theta_f = 1, psi_f = 0; solids 0
    for (std::size_t i = 0; i < n; ++i) q.theta[i] = q.kind[i] == Kind::fluid ? 1.0 : 0.0;
    std::fill(q.psi.begin(), q.psi.end(), 0.0);
    std::fill(q.head_fixed.begin(), q.head_fixed.end(), std::uint8_t(0));
  }
  // Derived arrays are recomputed each step; zero them so nothing stale survives.
  std::fill(q.p.begin(), q.p.end(), 0.0);
  std::fill(q.vbx.begin(), q.vbx.end(), 0.0f);
  std::fill(q.vby.begin(), q.vby.end(), 0.0f);
  std::fill(q.vbz.begin(), q.vbz.end(), 0.0f);
  // (the step's proximity ratio, for output written at the restart step; before version 4 the
  // solids' 1 and the fluid's 0 until the first step computes it)
  if (version_ >= 4)
    read_array(16, q.proximity_ratio.data(), which);
  else
    std::fill(q.proximity_ratio.begin(), q.proximity_ratio.end(), 0.0f);
  p = std::move(q);
}

CheckpointMeta load_checkpoint(const std::string& dir, Particles& p) {
  const CheckpointFile f = CheckpointFile::open(dir);
  f.read(p);
  return f.meta();
}

static_assert(kVersion == 4, "checkpoint_file_bytes counts version 4's arrays");
std::uint64_t checkpoint_file_bytes(std::uint64_t particles, std::uint64_t metadata_bytes) {
  constexpr std::uint64_t per = kBytesPerParticle + 8 + 8 + 1 + 4;  // (version 4: + theta, psi, head_fixed, proximity)
  return kHeaderBytes + 8 + particles * per + 8 * 4 + metadata_bytes;
}

}  // namespace pfsph

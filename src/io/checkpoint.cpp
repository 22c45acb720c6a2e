#include "io/checkpoint.hpp"

#include <bit>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include <fmt/format.h>

#include "io/atomic_file.hpp"

namespace pfsph {
namespace {

static_assert(std::endian::native == std::endian::little, "checkpoint format is little-endian");

constexpr char kMagic[8] = {'P', 'F', 'S', 'P', 'H', 'C', 'K', 'P'};
constexpr std::uint32_t kVersion = 3;  // 2: + engine_state blob; 3: + Richards arrays, state
constexpr std::uint32_t kOldestVersion = 2;  // still loadable (Richards fields get defaults)
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8 + 8;
constexpr std::size_t kBytesPerParticle = 10 * 8 + 1 + 2 + 8;  // 10 doubles, kind, material, id

std::uint64_t fnv1a64(std::string_view s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) {
    h ^= c;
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

// Parses one checkpoint file into p and returns its meta; throws with the reason.
CheckpointMeta load_file(const std::string& path, Particles& p) {
  const std::string file = read_file(path);
  if (file.size() < kHeaderBytes || std::memcmp(file.data(), kMagic, 8) != 0)
    throw std::runtime_error("'" + path + "' is not a pfsph checkpoint (bad magic or too short)");
  Reader h{file};
  h.pos = 8;
  const auto version = h.get<std::uint32_t>();
  h.get<std::uint32_t>();
  const auto payload_bytes = h.get<std::uint64_t>();
  const auto checksum = h.get<std::uint64_t>();
  if (version < kOldestVersion || version > kVersion)
    throw std::runtime_error(fmt::format("'{}': checkpoint format version {}, this build reads {} to {}",
                                         path, version, kOldestVersion, kVersion));
  if (file.size() - kHeaderBytes != payload_bytes)
    throw std::runtime_error(fmt::format("'{}': truncated or oversized checkpoint ({} payload bytes, header says {})",
                                         path, file.size() - kHeaderBytes, payload_bytes));
  const std::string_view payload = std::string_view(file).substr(kHeaderBytes);
  if (fnv1a64(payload) != checksum)
    throw std::runtime_error("'" + path + "': checkpoint checksum mismatch (file corrupt)");

  try {
    Reader r{payload};
    const auto n = r.get<std::uint64_t>();
    // Reject absurd counts before allocating.
    if (n > payload.size() / kBytesPerParticle) throw std::runtime_error("particle count exceeds the payload");
    Particles q;  // parse into a scratch object so `p` is untouched on error
    for (auto* v : {&q.x, &q.y, &q.z, &q.vx, &q.vy, &q.vz, &q.ax, &q.ay, &q.az, &q.rho})
      r.get_n(*v, n);
    std::vector<std::uint8_t> kind;
    r.get_n(kind, n);
    r.get_n(q.material, n);
    r.get_n(q.id, n);
    if (version >= 3) {
      r.get_n(q.theta, n);
      r.get_n(q.psi, n);
      r.get_n(q.head_fixed, n);
    } else {  // before the Richards part: fluid Theta_f = 1, psi_f = 0; solids 0
      q.theta.assign(n, 0.0);
      for (std::size_t i = 0; i < n; ++i) q.theta[i] = kind[i] == 0 ? 1.0 : 0.0;
      q.psi.assign(n, 0.0);
      q.head_fixed.assign(n, 0);
    }
    CheckpointMeta m;
    m.time = r.get<double>();
    m.dt = r.get<double>();
    m.step = r.get<std::uint64_t>();
    m.next_id = r.get<std::uint64_t>();
    const auto k = r.get<std::uint64_t>();
    r.get_n(m.rng_state, k);
    const auto len = r.get<std::uint64_t>();
    if (len > payload.size() - r.pos) throw std::runtime_error("payload ends early");
    m.extra_json.assign(payload.substr(r.pos, len));
    r.pos += len;
    const auto elen = r.get<std::uint64_t>();
    if (elen > payload.size() - r.pos) throw std::runtime_error("payload ends early");
    m.engine_state.assign(payload.substr(r.pos, elen));
    r.pos += elen;
    if (version >= 3) {
      const auto rlen = r.get<std::uint64_t>();
      if (rlen > payload.size() - r.pos) throw std::runtime_error("payload ends early");
      m.richards_state.assign(payload.substr(r.pos, rlen));
      r.pos += rlen;
    }
    if (r.pos != payload.size()) throw std::runtime_error("trailing bytes after the payload");
    for (auto c : kind)
      if (c > 1) throw std::runtime_error("bad particle kind " + std::to_string(c));

    p.resize(n);
    p.n_local = n;
    p.ghost_source.clear();
    p.x = std::move(q.x); p.y = std::move(q.y); p.z = std::move(q.z);
    p.vx = std::move(q.vx); p.vy = std::move(q.vy); p.vz = std::move(q.vz);
    p.ax = std::move(q.ax); p.ay = std::move(q.ay); p.az = std::move(q.az);
    p.rho = std::move(q.rho);
    p.material = std::move(q.material);
    p.id = std::move(q.id);
    p.theta = std::move(q.theta);
    p.psi = std::move(q.psi);
    p.head_fixed = std::move(q.head_fixed);
    for (std::size_t i = 0; i < n; ++i) p.kind[i] = static_cast<Kind>(kind[i]);
    // Derived arrays are recomputed each step; zero them so nothing stale survives.
    std::fill(p.p.begin(), p.p.end(), 0.0);
    std::fill(p.vbx.begin(), p.vbx.end(), 0.0f);
    std::fill(p.vby.begin(), p.vby.end(), 0.0f);
    std::fill(p.vbz.begin(), p.vbz.end(), 0.0f);
    std::fill(p.proximity_ratio.begin(), p.proximity_ratio.end(), 0.0f);
    return m;
  } catch (const std::exception& e) {
    throw std::runtime_error("'" + path + "': " + e.what());
  }
}

}  // namespace

void save_checkpoint(const std::string& dir, const Particles& p, const CheckpointMeta& m) {
  const std::size_t n = p.n_local;
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &p.rho})
    if (v->size() < n) throw std::runtime_error("save_checkpoint: a state array is shorter than n_local");
  if (p.kind.size() < n || p.material.size() < n || p.id.size() < n || p.theta.size() < n ||
      p.psi.size() < n || p.head_fixed.size() < n)
    throw std::runtime_error("save_checkpoint: kind/material/id/theta/psi/head_fixed shorter than n_local");

  Writer w;
  w.buf.reserve(n * kBytesPerParticle + 256 + m.extra_json.size() + m.engine_state.size());
  w.put(static_cast<std::uint64_t>(n));
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &p.rho})
    w.put_n(*v, n);
  w.put_n(p.kind, n);  // Kind is a uint8_t enum
  w.put_n(p.material, n);
  w.put_n(p.id, n);
  w.put_n(p.theta, n);
  w.put_n(p.psi, n);
  w.put_n(p.head_fixed, n);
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

  Writer h;
  h.buf.append(kMagic, 8);
  h.put(kVersion);
  h.put(std::uint32_t{0});
  h.put(static_cast<std::uint64_t>(w.buf.size()));
  h.put(fnv1a64(w.buf));
  h.buf += w.buf;

  std::filesystem::create_directories(dir);
  const std::string main = (std::filesystem::path(dir) / "checkpoint.bin").string();
  const std::string prev = (std::filesystem::path(dir) / "checkpoint.prev.bin").string();
  // Temp file synced first; then old main -> prev, temp -> main. A kill between the two
  // renames leaves only prev, which load_checkpoint falls back to.
  write_file_atomic(main, h.buf, prev);
}

CheckpointMeta load_checkpoint(const std::string& dir, Particles& p) {
  const std::string main = (std::filesystem::path(dir) / "checkpoint.bin").string();
  const std::string prev = (std::filesystem::path(dir) / "checkpoint.prev.bin").string();
  std::string main_error;
  try {
    return load_file(main, p);
  } catch (const std::exception& e) {
    main_error = e.what();
  }
  if (!std::filesystem::exists(prev))
    throw std::runtime_error("cannot load checkpoint: " + main_error);
  std::cerr << "warning: " << main_error << "; falling back to '" << prev << "'\n";
  try {
    return load_file(prev, p);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot load checkpoint: " + main_error + "; fallback failed: " + e.what());
  }
}

}  // namespace pfsph

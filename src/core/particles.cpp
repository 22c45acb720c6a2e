#include "core/particles.hpp"

#include <algorithm>
#include <cassert>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace pfsph {

namespace {
// Apply f to every per-particle vector, so resize/permute cannot forget one.
template <class P, class F>
void for_each_array(P& p, F&& f) {
  f(p.x); f(p.y); f(p.z);
  f(p.vx); f(p.vy); f(p.vz);
  f(p.ax); f(p.ay); f(p.az);
  f(p.rho); f(p.kind); f(p.material); f(p.id);
  f(p.theta); f(p.psi); f(p.head_fixed);
  f(p.p); f(p.vbx); f(p.vby); f(p.vbz); f(p.proximity_ratio);
}

// Reorders v[first, n) by order (order[i] = i below `first`), through `scratch` (bytes,
// reused for every array). Only the moved part is copied and v keeps its capacity, so a
// rebuild that moves only the fluid tail neither copies nor reallocates the (static) solid
// part. The gather and the copy back run in parallel: a pure copy, the same whatever the
// threads.
template <class T>
void permute_vector(std::vector<T>& v, const std::vector<std::uint32_t>& order, std::size_t first,
                    std::vector<unsigned char>& scratch) {
  const long n = long(order.size() - first);
  if (scratch.size() < std::size_t(n) * sizeof(T)) scratch.resize(std::size_t(n) * sizeof(T));
  T* moved = reinterpret_cast<T*>(scratch.data());  // (operator new's alignment suits any T here)
  T* out = v.data() + first;
  const T* in = v.data();
  const std::uint32_t* from = order.data() + first;
#pragma omp parallel if (n > 16384)
  {
#pragma omp for schedule(static)
    for (long k = 0; k < n; ++k) moved[k] = in[from[k]];
#pragma omp for schedule(static)
    for (long k = 0; k < n; ++k) out[k] = moved[k];
  }
}
}  // namespace

void Particles::resize(std::size_t n) {
  for_each_array(*this, [n](auto& v) { v.resize(n); });
  n_local = n;
  ghost_source.clear();
}

std::size_t Particles::add(Kind k, double px, double py, double pz, std::uint16_t mat,
                           double v0x, double v0y, double v0z) {
  assert(n_ghost() == 0);
  const std::size_t i = size();
  x.push_back(px); y.push_back(py); z.push_back(pz);
  vx.push_back(v0x); vy.push_back(v0y); vz.push_back(v0z);
  ax.push_back(0); ay.push_back(0); az.push_back(0);
  rho.push_back(0); kind.push_back(k); material.push_back(mat); id.push_back(i);
  theta.push_back(k == Kind::fluid ? 1.0 : 0.0); psi.push_back(0.0); head_fixed.push_back(0);
  p.push_back(0);
  vbx.push_back(float(v0x)); vby.push_back(float(v0y)); vbz.push_back(float(v0z));
  proximity_ratio.push_back(1.0f);
  n_local = size();
  return i;
}

void Particles::drop_ghosts() {
  for_each_array(*this, [this](auto& v) { v.resize(n_local); });
  ghost_source.clear();
}

void Particles::remove_locals(const std::vector<std::uint32_t>& sorted_indices) {
  drop_ghosts();
  if (sorted_indices.empty()) return;
  for (std::size_t k = 0; k < sorted_indices.size(); ++k)
    if (sorted_indices[k] >= n_local || (k > 0 && sorted_indices[k] <= sorted_indices[k - 1]))
      throw std::invalid_argument("Particles::remove_locals: indices must be strictly increasing "
                                  "local indices");
  const std::size_t n = n_local;
  for_each_array(*this, [&](auto& v) {
    // Stable in-place compaction: copy each survivor down over the gaps.
    std::size_t out = sorted_indices[0], k = 0;
    for (std::size_t i = sorted_indices[0]; i < n; ++i) {
      if (k < sorted_indices.size() && sorted_indices[k] == i) { ++k; continue; }
      v[out++] = v[i];
    }
    v.resize(out);
  });
  n_local = n - sorted_indices.size();
}

void Particles::permute(const std::vector<std::uint32_t>& order) {
  assert(n_ghost() == 0 && order.size() == n_local);
  std::size_t first = 0;  // the unchanged prefix (the solid segment, after the first sort)
  while (first < order.size() && order[first] == first) ++first;
  if (first == order.size()) return;
  std::vector<unsigned char> scratch;
  for_each_array(*this, [&order, first, &scratch](auto& v) { permute_vector(v, order, first, scratch); });
}

std::string Particles::pack(const std::vector<std::uint32_t>& which) const {
  std::string b;
  const std::uint64_t n = which.size();
  b.append(reinterpret_cast<const char*>(&n), sizeof n);
  for_each_array(*this, [&](const auto& v) {
    using T = std::decay_t<decltype(v[0])>;
    const std::size_t at = b.size();
    b.resize(at + which.size() * sizeof(T));
    T* out = reinterpret_cast<T*>(b.data() + at);  // (memcpy below: b's bytes need no alignment)
    for (std::size_t k = 0; k < which.size(); ++k) std::memcpy(out + k, &v[which[k]], sizeof(T));
  });
  return b;
}

void Particles::append_packed(const std::string& b) {
  if (n_ghost() != 0) throw std::logic_error("Particles::append_packed with ghosts");
  if (b.empty()) return;
  std::uint64_t n = 0;
  std::memcpy(&n, b.data(), sizeof n);
  std::size_t pos = sizeof n;
  const std::size_t first = n_local;
  for_each_array(*this, [&](auto& v) {
    using T = std::decay_t<decltype(v[0])>;
    if (pos + n * sizeof(T) > b.size()) throw std::runtime_error("packed particles end early");
    v.resize(first + n);
    std::memcpy(v.data() + first, b.data() + pos, n * sizeof(T));
    pos += n * sizeof(T);
  });
  if (pos != b.size()) throw std::runtime_error("packed particles: trailing bytes");
  n_local = first + n;
}

std::size_t Particles::count(Kind k) const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < n_local; ++i) n += kind[i] == k;
  return n;
}

std::size_t Particles::bytes_allocated() const {
  std::size_t b = 0;
  for_each_array(*this, [&b](const auto& v) { b += v.capacity() * sizeof(v[0]); });
  b += ghost_source.capacity() * sizeof(std::uint32_t);
  return b;
}

}  // namespace pfsph

// Checkpoint format version 3 (Richards arrays and state) round trip, and version-2 files
// (written before the Richards part) still load with Theta_f = 1, psi = 0.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "io/checkpoint.hpp"

using namespace pfsph;

namespace {
std::string temp_dir(const char* name) {
  const auto d = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

Particles three() {
  Particles p;
  p.add(Kind::fluid, 0.1, 0.2, 0.3);
  p.add(Kind::solid, 0.4, 0.5, 0.6, 1);
  p.add(Kind::solid, 0.7, 0.8, 0.9, 1);
  p.theta = {0.97, -0.25, 0.125};
  p.psi = {0.0, -1.75, -0.5};
  p.head_fixed = {0, 0, 1};
  return p;
}

template <class T> void put(std::string& s, const T& v) { s.append(reinterpret_cast<const char*>(&v), sizeof v); }
}  // namespace

TEST(CheckpointRichards, Version3RoundTrip) {
  const std::string dir = temp_dir("pfsph_ckp_richards_v3");
  CheckpointMeta m;
  m.time = 12.5;
  m.richards_state = std::string("\x01\x02\x03\x00\x05", 5);
  save_checkpoint(dir, three(), m);
  Particles q;
  const CheckpointMeta r = load_checkpoint(dir, q);
  const Particles p = three();
  ASSERT_EQ(q.n_local, 3u);
  EXPECT_EQ(q.theta, p.theta);
  EXPECT_EQ(q.psi, p.psi);
  EXPECT_EQ(q.head_fixed, p.head_fixed);
  EXPECT_EQ(r.richards_state, m.richards_state);
  EXPECT_EQ(r.time, 12.5);
  std::filesystem::remove_all(dir);
}

TEST(CheckpointRichards, Version2FilesStillLoad) {
  // A version-2 file by hand (checkpoint.hpp): no theta, psi, head_fixed, richards_state.
  const Particles p = three();
  std::string payload;
  put(payload, std::uint64_t(3));
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &p.rho})
    payload.append(reinterpret_cast<const char*>(v->data()), 3 * sizeof(double));
  payload.append(reinterpret_cast<const char*>(p.kind.data()), 3);
  payload.append(reinterpret_cast<const char*>(p.material.data()), 3 * sizeof(std::uint16_t));
  payload.append(reinterpret_cast<const char*>(p.id.data()), 3 * sizeof(std::uint64_t));
  put(payload, 1.5);              // time
  put(payload, 1e-3);             // dt
  put(payload, std::uint64_t(7)); // step
  put(payload, std::uint64_t(3)); // next id
  put(payload, std::uint64_t(0)); // rng words
  put(payload, std::uint64_t(0)); // extra json
  put(payload, std::uint64_t(0)); // engine state
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : payload) { h ^= c; h *= 0x100000001b3ull; }
  std::string file("PFSPHCKP", 8);
  put(file, std::uint32_t(2));
  put(file, std::uint32_t(0));
  put(file, std::uint64_t(payload.size()));
  put(file, h);
  file += payload;
  const std::string dir = temp_dir("pfsph_ckp_richards_v2");
  std::ofstream(dir + "/checkpoint.bin", std::ios::binary) << file;
  Particles q;
  const CheckpointMeta r = load_checkpoint(dir, q);
  ASSERT_EQ(q.n_local, 3u);
  EXPECT_EQ(r.step, 7u);
  EXPECT_EQ(q.x, p.x);
  EXPECT_EQ(q.theta, (std::vector<double>{1.0, 0.0, 0.0}));
  EXPECT_EQ(q.psi, (std::vector<double>{0.0, 0.0, 0.0}));
  EXPECT_EQ(q.head_fixed, (std::vector<std::uint8_t>{0, 0, 0}));
  EXPECT_TRUE(r.richards_state.empty());
  std::filesystem::remove_all(dir);
}

TEST(CheckpointRichards, Version4KeepsTheProximityRatio) {
  // (a snapshot the restart writes at its step, of output that failed there, shows the step's)
  const std::string dir = temp_dir("pfsph_ckp_v4");
  Particles p = three();
  p.proximity_ratio = {0.25f, 1.0f, 0.75f};
  save_checkpoint(dir, p, CheckpointMeta{});
  Particles q;
  load_checkpoint(dir, q);
  EXPECT_EQ(q.proximity_ratio, p.proximity_ratio);
  std::filesystem::remove_all(dir);
}

TEST(CheckpointRichards, Version3FilesStillLoad) {
  // A version-3 file by hand: the Richards arrays, no proximity ratio (read as 0).
  const Particles p = three();
  std::string payload;
  put(payload, std::uint64_t(3));
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &p.rho})
    payload.append(reinterpret_cast<const char*>(v->data()), 3 * sizeof(double));
  payload.append(reinterpret_cast<const char*>(p.kind.data()), 3);
  payload.append(reinterpret_cast<const char*>(p.material.data()), 3 * sizeof(std::uint16_t));
  payload.append(reinterpret_cast<const char*>(p.id.data()), 3 * sizeof(std::uint64_t));
  payload.append(reinterpret_cast<const char*>(p.theta.data()), 3 * sizeof(double));
  payload.append(reinterpret_cast<const char*>(p.psi.data()), 3 * sizeof(double));
  payload.append(reinterpret_cast<const char*>(p.head_fixed.data()), 3);
  put(payload, 2.5);              // time
  put(payload, 1e-3);             // dt
  put(payload, std::uint64_t(9)); // step
  put(payload, std::uint64_t(3)); // next id
  put(payload, std::uint64_t(0)); // rng words
  put(payload, std::uint64_t(0)); // extra json
  put(payload, std::uint64_t(0)); // engine state
  put(payload, std::uint64_t(0)); // richards state
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : payload) { h ^= c; h *= 0x100000001b3ull; }
  std::string file("PFSPHCKP", 8);
  put(file, std::uint32_t(3));
  put(file, std::uint32_t(0));
  put(file, std::uint64_t(payload.size()));
  put(file, h);
  file += payload;
  const std::string dir = temp_dir("pfsph_ckp_v3");
  std::ofstream(dir + "/checkpoint.bin", std::ios::binary) << file;
  Particles q;
  const CheckpointMeta r = load_checkpoint(dir, q);
  ASSERT_EQ(q.n_local, 3u);
  EXPECT_EQ(r.step, 9u);
  EXPECT_EQ(q.theta, p.theta);
  EXPECT_EQ(q.head_fixed, p.head_fixed);
  EXPECT_EQ(q.proximity_ratio, (std::vector<float>{0.0f, 0.0f, 0.0f}));
  std::filesystem::remove_all(dir);
}

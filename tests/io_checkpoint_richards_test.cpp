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

// A checkpoint file of an older format version (2 or 3) by hand (checkpoint.hpp): version 2
// lacks theta, psi, head_fixed and the Richards state; 3 lacks the proximity ratio.
std::string hand_made(std::uint32_t version, const Particles& p, double time, std::uint64_t step) {
  const std::size_t n = p.n_local;
  std::string payload;
  put(payload, std::uint64_t(n));
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az, &p.rho})
    payload.append(reinterpret_cast<const char*>(v->data()), n * sizeof(double));
  payload.append(reinterpret_cast<const char*>(p.kind.data()), n);
  payload.append(reinterpret_cast<const char*>(p.material.data()), n * sizeof(std::uint16_t));
  payload.append(reinterpret_cast<const char*>(p.id.data()), n * sizeof(std::uint64_t));
  if (version >= 3) {
    payload.append(reinterpret_cast<const char*>(p.theta.data()), n * sizeof(double));
    payload.append(reinterpret_cast<const char*>(p.psi.data()), n * sizeof(double));
    payload.append(reinterpret_cast<const char*>(p.head_fixed.data()), n);
  }
  put(payload, time);
  put(payload, 1e-3);                  // dt
  put(payload, step);
  put(payload, std::uint64_t(n));      // next id
  put(payload, std::uint64_t(0));      // rng words
  put(payload, std::uint64_t(0));      // extra json
  put(payload, std::uint64_t(0));      // engine state
  if (version >= 3) put(payload, std::uint64_t(0));  // richards state
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : payload) { h ^= c; h *= 0x100000001b3ull; }
  std::string file("PFSPHCKP", 8);
  put(file, version);
  put(file, std::uint32_t(0));
  put(file, std::uint64_t(payload.size()));
  put(file, h);
  return file + payload;
}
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
  const Particles p = three();
  const std::string file = hand_made(2, p, 1.5, 7);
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
  // The Richards arrays, no proximity ratio (read as 0).
  const Particles p = three();
  const std::string file = hand_made(3, p, 2.5, 9);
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

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"

namespace fs = std::filesystem;
using namespace pfsph;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = fs::path("/tmp") / ("pfsph_io_ckpt_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

Particles sample(int n, double shift) {
  Particles p;
  for (int i = 0; i < n; ++i) {
    p.add(i % 3 ? Kind::fluid : Kind::solid, 0.1 * i + shift, 1.0 / (i + 3), -std::sqrt(i + 0.5),
          static_cast<std::uint16_t>(i % 3 ? 0 : 1 + i % 5), 1e-17 * i, -3.3 * i, 7.0 / 9.0);
    p.ax[i] = std::nextafter(1.0, 2.0) * i;
    p.ay[i] = -9.81;
    p.az[i] = std::numeric_limits<double>::denorm_min();
    p.rho[i] = 1000.0 + 1e-13 * i;
    p.id[i] = 1000000000000ull + 7 * i;
  }
  return p;
}

CheckpointMeta meta(double t) {
  CheckpointMeta m;
  m.time = t;
  m.dt = 1.2345678901234567e-5;
  m.step = 123456789;
  m.next_id = 99;
  m.rng_state = {1, 2, 0xffffffffffffffffull, 4};
  m.extra_json = R"({"case":"dam break"})";
  return m;
}

template <class T>
bool bits_equal(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_same(const Particles& a, const Particles& b) {
  EXPECT_EQ(a.n_local, b.n_local);
  EXPECT_TRUE(bits_equal(a.x, b.x));
  EXPECT_TRUE(bits_equal(a.y, b.y));
  EXPECT_TRUE(bits_equal(a.z, b.z));
  EXPECT_TRUE(bits_equal(a.vx, b.vx));
  EXPECT_TRUE(bits_equal(a.vy, b.vy));
  EXPECT_TRUE(bits_equal(a.vz, b.vz));
  EXPECT_TRUE(bits_equal(a.ax, b.ax));
  EXPECT_TRUE(bits_equal(a.ay, b.ay));
  EXPECT_TRUE(bits_equal(a.az, b.az));
  EXPECT_TRUE(bits_equal(a.rho, b.rho));
  EXPECT_TRUE(bits_equal(a.kind, b.kind));
  EXPECT_TRUE(bits_equal(a.material, b.material));
  EXPECT_TRUE(bits_equal(a.id, b.id));
}

}  // namespace

TEST(IoCheckpoint, RoundTripBitExact) {
  TempDir d;
  Particles p = sample(50, 0.0);
  save_checkpoint(d.path.string(), p, meta(0.5));
  Particles q = sample(7, 3.0);  // stale content must be replaced
  CheckpointMeta m = load_checkpoint(d.path.string(), q);
  expect_same(p, q);
  EXPECT_EQ(q.size(), 50u);
  EXPECT_TRUE(q.ghost_source.empty());
  EXPECT_EQ(q.p.size(), 50u);
  const CheckpointMeta e = meta(0.5);
  EXPECT_EQ(m.time, e.time);
  EXPECT_EQ(m.dt, e.dt);
  EXPECT_EQ(m.step, e.step);
  EXPECT_EQ(m.next_id, e.next_id);
  EXPECT_EQ(m.rng_state, e.rng_state);
  EXPECT_EQ(m.extra_json, e.extra_json);
}

TEST(IoCheckpoint, OnlyLocalParticlesSaved) {
  TempDir d;
  Particles p = sample(10, 0.0);
  p.n_local = 6;  // the last four stand for ghosts
  save_checkpoint(d.path.string(), p, meta(0));
  Particles q;
  load_checkpoint(d.path.string(), q);
  EXPECT_EQ(q.size(), 6u);
  EXPECT_EQ(q.n_local, 6u);
  EXPECT_EQ(q.id[5], p.id[5]);
}

TEST(IoCheckpoint, CorruptMainFallsBackToPrev) {
  TempDir d;
  const std::string dir = d.path.string();
  Particles p1 = sample(20, 0.0), p2 = sample(20, 1.0);
  save_checkpoint(dir, p1, meta(1.0));
  save_checkpoint(dir, p2, meta(2.0));
  ASSERT_TRUE(fs::exists(d.path / "checkpoint.prev.bin"));
  {
    Particles q;
    EXPECT_EQ(load_checkpoint(dir, q).time, 2.0);
    expect_same(p2, q);
  }
  // Flip one byte in the payload of the main file.
  const std::string main = (d.path / "checkpoint.bin").string();
  std::string bytes = read_file(main);
  bytes[bytes.size() / 2] ^= 0x01;
  write_file_atomic(main, bytes);
  testing::internal::CaptureStderr();
  Particles q;
  EXPECT_EQ(load_checkpoint(dir, q).time, 1.0);
  const std::string err = testing::internal::GetCapturedStderr();
  expect_same(p1, q);
  EXPECT_NE(err.find("warning"), std::string::npos) << err;
  EXPECT_NE(err.find("checksum"), std::string::npos) << err;

  // Main missing (a kill between the two renames): prev is used too.
  fs::remove(main);
  testing::internal::CaptureStderr();
  EXPECT_EQ(load_checkpoint(dir, q).time, 1.0);
  testing::internal::GetCapturedStderr();
}

TEST(IoCheckpoint, TruncatedFileErrorNamesPath) {
  TempDir d;
  const std::string dir = d.path.string();
  save_checkpoint(dir, sample(20, 0.0), meta(1.0));
  const std::string main = (d.path / "checkpoint.bin").string();
  const std::string bytes = read_file(main);
  write_file_atomic(main, bytes.substr(0, bytes.size() - 17));
  Particles q;
  try {
    load_checkpoint(dir, q);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(main), std::string::npos) << what;
    EXPECT_NE(what.find("truncated"), std::string::npos) << what;
  }
  EXPECT_EQ(q.size(), 0u);  // untouched on error

  write_file_atomic(main, "not a checkpoint at all, just text....");
  EXPECT_THROW(load_checkpoint(dir, q), std::runtime_error);
}

TEST(IoCheckpoint, MissingDirectoryIsAnError) {
  Particles q;
  EXPECT_THROW(load_checkpoint("/tmp/pfsph_io_ckpt_does_not_exist_" + std::to_string(::getpid()), q),
               std::runtime_error);
}

// A rank of several reads only its share: the particles at chosen indices, read window by
// window (2^17 elements; 300 000 particles span three windows), equal those of a whole load.
TEST(IoCheckpoint, ReadsChosenParticlesOnly) {
  TempDir d;
  Particles p = sample(300000, 0.0);
  for (std::size_t i = 0; i < p.n_local; ++i) {
    p.theta[i] = 0.25 + 1e-7 * double(i);
    p.psi[i] = -double(i);
    p.head_fixed[i] = std::uint8_t(i % 4);
  }
  save_checkpoint(d.path.string(), p, meta(2.0));
  const CheckpointFile f = CheckpointFile::open(d.path.string());
  ASSERT_EQ(f.size(), 300000u);
  EXPECT_EQ(f.meta().time, 2.0);
  EXPECT_EQ(f.meta().rng_state, meta(2.0).rng_state);
  EXPECT_TRUE(bits_equal(f.coordinate(1), p.y));
  EXPECT_TRUE(bits_equal(f.kinds(), p.kind));
  // A contiguous share across a window edge, scattered ones, the first and last particle.
  std::vector<std::uint64_t> which;
  for (std::uint64_t i = 131000; i < 132000; ++i) which.push_back(i);
  for (std::uint64_t i = 140001; i < 299999; i += 977) which.push_back(i);
  which.push_back(299999);
  which.insert(which.begin(), 0);
  Particles q = sample(3, 1.0);  // stale content must be replaced
  f.read(q, &which);
  ASSERT_EQ(q.n_local, which.size());
  ASSERT_EQ(q.size(), which.size());
  for (std::size_t k = 0; k < which.size(); ++k) {
    const std::size_t i = which[k];
    ASSERT_EQ(std::memcmp(&q.x[k], &p.x[i], 8), 0) << k;
    ASSERT_EQ(std::memcmp(&q.az[k], &p.az[i], 8), 0) << k;
    ASSERT_EQ(q.id[k], p.id[i]);
    ASSERT_EQ(q.kind[k], p.kind[i]);
    ASSERT_EQ(q.material[k], p.material[i]);
    ASSERT_EQ(q.theta[k], p.theta[i]);
    ASSERT_EQ(q.psi[k], p.psi[i]);
    ASSERT_EQ(q.head_fixed[k], p.head_fixed[i]);
  }
  Particles all;
  f.read(all);
  expect_same(p, all);
  // Indices out of order or past the end are refused.
  std::vector<std::uint64_t> bad = {5, 3};
  EXPECT_THROW(f.read(q, &bad), std::runtime_error);
  bad = {300000};
  EXPECT_THROW(f.read(q, &bad), std::runtime_error);
}

// The root verifies; the other ranks open the file it named without reading it whole again.
TEST(IoCheckpoint, VerifyFalseSkipsOnlyTheChecksum) {
  TempDir d;
  const std::string dir = d.path.string();
  save_checkpoint(dir, sample(40, 0.0), meta(1.0));
  const std::string path = dir + "/checkpoint.bin";
  std::string bytes = read_file(path);
  bytes[32 + 8 + 5] ^= 0x01;  // a bit of x[0]: the checksum no longer matches
  write_file_atomic(path, bytes);
  EXPECT_THROW(CheckpointFile(path, /*verify=*/true), std::runtime_error);
  const CheckpointFile f(path, /*verify=*/false);
  EXPECT_EQ(f.size(), 40u);
  EXPECT_EQ(f.meta().time, 1.0);
  bytes.resize(bytes.size() - 1);  // a truncated file is refused either way
  write_file_atomic(path, bytes);
  EXPECT_THROW(CheckpointFile(path, /*verify=*/false), std::runtime_error);
}

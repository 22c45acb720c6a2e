#include <gtest/gtest.h>

#include <limits>
#include <unistd.h>

#include <filesystem>

#include "io/atomic_file.hpp"
#include "io/vtk.hpp"

namespace fs = std::filesystem;
using namespace pfsph;

namespace {

// A fresh directory per test under /tmp.
struct TempDir {
  fs::path path;
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = fs::path("/tmp") / ("pfsph_io_vtk_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

Particles sample() {
  Particles p;
  p.add(Kind::fluid, 0.1, 0.2, 0.3, 0, 1.5, -2.5, 3.25);
  p.add(Kind::solid, 1e-3, -4.0, 7.0 / 3.0, 2);
  p.add(Kind::fluid, -1.0, 0.0, 1e10, 0, 0.0, 0.125, -1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.rho[i] = 1000.0 + static_cast<double>(i);
    p.p[i] = 10.0 * static_cast<double>(i) - 5.0;
    p.proximity_ratio[i] = 0.25f * static_cast<float>(i);
    p.id[i] = (std::uint64_t{1} << 40) + i;  // beyond float precision on purpose
  }
  return p;
}

}  // namespace

TEST(IoVtk, RoundTripAllFields) {
  TempDir d;
  Particles p = sample();
  SnapshotField extra{"force", 3, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
  write_vtu(d / "a.vtu", p, 0.125, 42, {extra});
  Snapshot s = read_vtu(d / "a.vtu");
  EXPECT_EQ(s.time, 0.125);
  EXPECT_EQ(s.step, 42u);
  ASSERT_EQ(s.position.size(), 3u);
  ASSERT_EQ(s.type.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(s.position[i].x, p.x[i]);
    EXPECT_EQ(s.position[i].y, p.y[i]);
    EXPECT_EQ(s.position[i].z, p.z[i]);
    EXPECT_EQ(s.type[i], static_cast<std::uint8_t>(p.kind[i]));
    EXPECT_EQ(s.id[i], p.id[i]);
    EXPECT_EQ(s.material[i], p.material[i]);
    EXPECT_EQ(s.fields.at("velocity").values[3 * i], static_cast<float>(p.vx[i]));
    EXPECT_EQ(s.fields.at("velocity").values[3 * i + 1], static_cast<float>(p.vy[i]));
    EXPECT_EQ(s.fields.at("velocity").values[3 * i + 2], static_cast<float>(p.vz[i]));
    EXPECT_EQ(s.fields.at("density").values[i], static_cast<float>(p.rho[i]));
    EXPECT_EQ(s.fields.at("pressure").values[i], static_cast<float>(p.p[i]));
    EXPECT_EQ(s.fields.at("proximity_ratio").values[i], p.proximity_ratio[i]);
  }
  EXPECT_EQ(s.fields.at("velocity").components, 3);
  EXPECT_EQ(s.fields.at("force").components, 3);
  EXPECT_EQ(s.fields.at("force").values, extra.values);
}

// The labels (where a snapshot came from) are FieldData String arrays after TIME and STEP,
// VTK's binary form (the value's bytes and a NUL), read back by name; the arrays after them
// read as before, and a file without labels has none.
TEST(IoVtk, LabelsRoundTrip) {
  TempDir d;
  const std::vector<SnapshotLabel> labels = {{"PFSPH_VERSION", "9.8.7"}, {"CASE_NAME", "drop, wet <&>"},
                                             {"EMPTY", ""}};
  write_vtu(d / "a.vtu", sample(), 0.5, 3, {}, {}, Communicator::serial(), labels);
  const Snapshot s = read_vtu(d / "a.vtu");
  EXPECT_EQ(s.labels.size(), 3u);
  EXPECT_EQ(s.labels.at("PFSPH_VERSION"), "9.8.7");
  EXPECT_EQ(s.labels.at("CASE_NAME"), "drop, wet <&>");
  EXPECT_EQ(s.labels.at("EMPTY"), "");
  EXPECT_EQ(s.time, 0.5);
  EXPECT_EQ(s.step, 3u);
  write_vtu(d / "b.vtu", sample(), 0.5, 3);
  const Snapshot plain = read_vtu(d / "b.vtu");
  EXPECT_EQ(s.id, plain.id);
  EXPECT_EQ(s.fields.at("density").values, plain.fields.at("density").values);
  EXPECT_TRUE(plain.labels.empty());
  const std::string text = read_file(d / "a.vtu");
  EXPECT_NE(text.find("<DataArray type=\"String\" Name=\"PFSPH_VERSION\" NumberOfTuples=\"1\" format=\"appended\" "
                      "offset=\"32\"/>"),
            std::string::npos);
  EXPECT_NE(text.find(std::string("\x06\0\0\0\0\0\0\0" "9.8.7\0", 14)), std::string::npos);
  // (a name the XML or a reader could not take, TIME or STEP again, a NUL in the text)
  for (const SnapshotLabel& bad : std::vector<SnapshotLabel>{
           {"", "x"}, {"A B", "x"}, {"A\"", "x"}, {"TIME", "x"}, {"STEP", "x"}, {"A", std::string("a\0b", 3)}})
    EXPECT_THROW(write_vtu(d / "c.vtu", sample(), 0, 0, {}, {}, Communicator::serial(), {bad}), std::runtime_error)
        << bad.name;
  EXPECT_FALSE(fs::exists(d / "c.vtu"));
}

TEST(IoVtk, OnlyLocalAndOptionallyNoSolids) {
  TempDir d;
  Particles p = sample();
  p.n_local = 2;  // pretend index 2 is a ghost
  write_vtu(d / "a.vtu", p, 1.0, 1);
  EXPECT_EQ(read_vtu(d / "a.vtu").position.size(), 2u);

  p.n_local = 3;
  write_vtu(d / "b.vtu", p, 1.0, 1, {{"f", 1, {10, 20, 30}}}, SolidSelection{false, {}});
  Snapshot s = read_vtu(d / "b.vtu");
  ASSERT_EQ(s.position.size(), 2u);
  EXPECT_EQ(s.id[0], p.id[0]);
  EXPECT_EQ(s.id[1], p.id[2]);
  EXPECT_EQ(s.fields.at("f").values, (std::vector<float>{10, 30}));
  EXPECT_EQ(s.type, (std::vector<std::uint8_t>{0, 0}));
}

TEST(IoVtk, SolidsSelectedByMaterial) {
  TempDir d;
  Particles p = sample();  // the solid has material 2
  p.add(Kind::solid, 0.5, 0.5, 0.5, 1);
  write_vtu(d / "a.vtu", p, 1.0, 1, {}, SolidSelection{false, {0, 0, 1}});
  Snapshot s = read_vtu(d / "a.vtu");
  ASSERT_EQ(s.position.size(), 3u);  // both fluids and the material-2 solid, not material 1
  EXPECT_EQ(s.material, (std::vector<std::uint16_t>{0, 2, 0}));
  write_vtu(d / "b.vtu", p, 1.0, 1, {}, SolidSelection{false, {0, 1}});
  EXPECT_EQ(read_vtu(d / "b.vtu").material, (std::vector<std::uint16_t>{0, 0, 1}));
}

TEST(IoVtk, EmptyParticleSet) {
  TempDir d;
  Particles p;
  write_vtu(d / "e.vtu", p, 2.5, 7);
  Snapshot s = read_vtu(d / "e.vtu");
  EXPECT_EQ(s.position.size(), 0u);
  EXPECT_EQ(s.time, 2.5);
  EXPECT_EQ(s.step, 7u);
}

TEST(IoVtk, HeaderStrings) {
  TempDir d;
  write_vtu(d / "a.vtu", sample(), 0.5, 3);
  const std::string f = read_file(d / "a.vtu");
  EXPECT_EQ(f.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"", 0), 0u);
  for (const char* s : {"byte_order=\"LittleEndian\"", "header_type=\"UInt64\"",
                        "<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">",
                        "<DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\"",
                        "Name=\"STEP\"", "<AppendedData encoding=\"raw\">",
                        "Name=\"connectivity\"", "Name=\"offsets\"", "Name=\"types\"",
                        "</PointData>", "</Points>", "</Cells>", "</Piece>", "</UnstructuredGrid>"})
    EXPECT_NE(f.find(s), std::string::npos) << s;
  const std::string tail = "</AppendedData>\n</VTKFile>\n";
  EXPECT_EQ(f.substr(f.size() - tail.size()), tail);
  EXPECT_FALSE(fs::exists(d / ("a.vtu.tmp." + std::to_string(::getpid()))));
}

TEST(IoVtk, BadFilesNameThePath) {
  TempDir d;
  write_file_atomic(d / "bad.vtu", "hello");
  try {
    read_vtu(d / "bad.vtu");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(d / "bad.vtu"), std::string::npos) << e.what();
  }
  // Truncated binary data.
  write_vtu(d / "t.vtu", sample(), 0, 0);
  std::string f = read_file(d / "t.vtu");
  write_file_atomic(d / "t.vtu", f.substr(0, f.size() - 100));
  EXPECT_THROW(read_vtu(d / "t.vtu"), std::runtime_error);
  EXPECT_THROW(read_vtu(d / "missing.vtu"), std::runtime_error);
}

// A snapshot whose points are not finite (a run's unstable_state.vtu may be one) or whose
// NumberOfPoints is beyond what the file holds: errors, not NaN results or a bad_alloc.
TEST(IoVtk, NonFiniteOrOversizedPointsRefused) {
  TempDir d;
  Particles p = sample();
  p.x[1] = std::numeric_limits<double>::quiet_NaN();
  write_vtu(d / "nan.vtu", p, 0, 0);
  try {
    read_vtu(d / "nan.vtu");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("1 of its 3 points have a non-finite position"), std::string::npos) << e.what();
  }
  write_vtu(d / "ok.vtu", sample(), 0, 0);
  std::string f = read_file(d / "ok.vtu");
  const std::string key = "NumberOfPoints=\"3\"";
  ASSERT_NE(f.find(key), std::string::npos);
  f.replace(f.find(key), key.size(), "NumberOfPoints=\"99999999999\"");
  write_file_atomic(d / "big.vtu", f);
  try {
    read_vtu(d / "big.vtu");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("NumberOfPoints = 99999999999 is more than"), std::string::npos) << e.what();
  }
}

TEST(IoVtk, ExtraFieldSizeChecked) {
  TempDir d;
  EXPECT_THROW(write_vtu(d / "a.vtu", sample(), 0, 0, {{"f", 1, {1, 2}}}), std::runtime_error);
  EXPECT_THROW(write_vtu(d / "a.vtu", sample(), 0, 0, {{"density", 1, {1, 2, 3}}}), std::runtime_error);
}

TEST(IoPvd, AddTruncateLoad) {
  TempDir d;
  const std::string pvd = d / "run.pvd";
  PvdCollection c(pvd);
  c.add(0.0, "snap_0000.vtu");
  c.add(0.1, "snap_0001.vtu");
  c.add(0.30000000000000004, "snap & \"2\".vtu");
  const std::string text = read_file(pvd);
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(text.find("<DataSet timestep=\"0.1\" group=\"\" part=\"0\" file=\"snap_0001.vtu\"/>"),
            std::string::npos) << text;

  PvdCollection l = PvdCollection::load(pvd);
  ASSERT_EQ(l.entries().size(), 3u);
  EXPECT_EQ(l.entries()[2].first, 0.30000000000000004);
  EXPECT_EQ(l.entries()[2].second, "snap & \"2\".vtu");

  l.truncate_after(0.1);
  ASSERT_EQ(l.entries().size(), 2u);
  EXPECT_EQ(PvdCollection::load(pvd).entries().size(), 3u);  // truncate is in memory only
  l.add(0.2, "snap_0002.vtu");
  PvdCollection r = PvdCollection::load(pvd);
  ASSERT_EQ(r.entries().size(), 3u);
  EXPECT_EQ(r.entries()[2].first, 0.2);
  EXPECT_EQ(r.entries()[2].second, "snap_0002.vtu");

  r.add(0.25, "snap_0002.vtu");  // same file again replaces the entry
  EXPECT_EQ(PvdCollection::load(pvd).entries().size(), 3u);

  EXPECT_THROW(PvdCollection::load(d / "none.pvd"), std::runtime_error);
  write_file_atomic(d / "x.pvd", "<?xml version=\"1.0\"?><VTKFile type=\"UnstructuredGrid\"></VTKFile>");
  EXPECT_THROW(PvdCollection::load(d / "x.pvd"), std::runtime_error);
}

// Bad input that every check let through (the bad-input probe's findings, /tmp/h3-report.md):
// a FIFO or device given as an input file (refused before the open, which blocked for ever on
// a FIFO), snapshot type bytes other than 0/1, duplicate LAMMPS Atom Type Labels, a header
// box of nan, a van Genuchten n so large that m = 1 - 1/n rounds to 1, an S_s, vg_alpha or
// K_s whose storage, capacity or conductivity overflows, a box or sphere longer than a
// periodic axis, and control bytes quoted in messages (a particle file's velocity beyond
// stop.max_mach: geometry_file_body_test). Each error names the file (and line or key) and
// what was expected.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>

#include "case_test_util.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/checkpoint.hpp"
#include "io/particle_files.hpp"
#include "io/run_overrides.hpp"
#include "io/series_csv.hpp"
#include "io/vtk.hpp"

namespace fs = std::filesystem;
using namespace pfsph;
using case_test::error_of;
using case_test::line_of;
using case_test::replaced;
using case_test::write_case;

namespace {

const fs::path kDir = fs::path(PFSPH_BINARY_DIR) / "test-tmp" / "io_bad_input";

std::string write_file(const std::string& name, const std::string& text) {
  fs::create_directories(kDir);
  std::ofstream(kDir / name) << text;
  return (kDir / name).string();
}

// A FIFO at kDir/name (made afresh).
std::string make_fifo(const std::string& name) {
  fs::create_directories(kDir);
  const std::string p = (kDir / name).string();
  fs::remove(p);
  EXPECT_EQ(::mkfifo(p.c_str(), 0644), 0) << std::strerror(errno);
  return p;
}

// The message `read` throws for the FIFO `fifo`: read in another thread, which a reader that
// opens the FIFO blocks (for ever, without a writer): after 10 s a writer opens and closes it,
// which ends the wait, and the test fails.
std::string error_without_blocking(const std::string& fifo, const std::function<void()>& read) {
  auto f = std::async(std::launch::async, [&]() -> std::string {
    try {
      read();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "(no error)";
  });
  if (f.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << fifo << ": the reader blocked in open() (a FIFO waits for a writer)";
    for (int k = 0; k < 100 && f.wait_for(std::chrono::milliseconds(10)) != std::future_status::ready; ++k) {
      const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // (unblocks the reader's open)
      if (fd >= 0) ::close(fd);
    }
  }
  return f.get();
}

const std::string kPorous = R"([case]
name = "porous"
[domain]
lo = [-1.0e-3, -1.0e-3, -1.0e-3]
hi = [1.0e-3, 1.6e-3, 1.0e-3]
[particles]
dx = 2.0e-4
h = 6.84e-4
[fluid]
c = 2.5
s_ff = 1.4e-5
[[material]]
name = "rock"
s_sf = 2.0e-6
porous = true
theta_s = 0.186
theta_r = 0.0
K_s = 6.39e-6
S_s = 3.09e-6
vg_alpha = 1.0
vg_n = 2.0
[time]
max_steps = 5
[[body]]
name = "stone"
kind = "solid"
material = "rock"
lo = [-1.0e-3, -1.0e-3, -1.0e-3]
hi = [1.0e-3, 0.0, 1.0e-3]
psi = -3.8
[[body]]
name = "drop"
kind = "fluid"
shape = "sphere"
center = [0.0, 6.0e-4, 0.0]
radius = 4.0e-4
)";

// Periodic in x (6e-3 m) and z (1.6e-3 m).
const std::string kPeriodic = R"([domain]
lo = [0.0, -8.0e-4, 0.0]
hi = [6.0e-3, 4.0e-3, 1.6e-3]
periodic = [true, false, true]
[particles]
dx = 2.0e-4
h = 6.84e-4
[fluid]
c = 2.5
[time]
max_steps = 3
[[body]]
name = "water"
lo = [0.0, 0.0, 0.0]
hi = [6.0e-3, 1.2e-3, 1.6e-3]
)";

}  // namespace

// D3: each reader of an input file checks its type before opening it.
TEST(BadInput, FifoAndDeviceInputsRefusedBeforeTheOpen) {
  const std::string data = make_fifo("w.fifo.data");
  const std::string msg = error_without_blocking(data, [&] { read_particle_file(data, "auto"); });
  EXPECT_HAS(msg, data + ": cannot open the particle file: not a regular file (a FIFO");
  EXPECT_HAS(error_without_blocking(data, [&] { read_particle_file("/dev/zero", "csv"); }),
             "/dev/zero: cannot open the particle file: not a regular file (a character device)");

  const std::string vtu = make_fifo("s.fifo.vtu");
  EXPECT_HAS(error_without_blocking(vtu, [&] { read_vtu(vtu); }), "cannot open '" + vtu + "': not a regular file (a FIFO");
  const std::string pvd = make_fifo("snapshots.pvd");
  EXPECT_HAS(error_without_blocking(pvd, [&] { PvdCollection::load(pvd); }), pvd + "': not a regular file (a FIFO");
  const std::string json = make_fifo("run.json");  // (run.json is read with read_file)
  EXPECT_HAS(error_without_blocking(json, [&] { read_file(json); }), "cannot open '" + json + "': not a regular file");
  const std::string series = make_fifo("series.csv");
  EXPECT_HAS(error_without_blocking(series, [&] { read_series(series); }),
             series + ": cannot open (not a regular file (a FIFO");
  // (a directory is not "an empty file")
  fs::create_directories(kDir / "series-dir.csv");
  EXPECT_HAS(error_without_blocking(series, [&] { read_series((kDir / "series-dir.csv").string()); }),
             "series-dir.csv: cannot open (it is a directory, not a file)");
  const std::string overrides = make_fifo("overrides.txt");
  EXPECT_HAS(error_without_blocking(overrides, [&] { read_override_segments(overrides, true); }),
             overrides + ": missing or unreadable");
  // A checkpoint directory whose checkpoint.bin is a FIFO (no checkpoint.prev.bin).
  fs::create_directories(kDir / "ckpt");
  const std::string ckpt = make_fifo("ckpt/checkpoint.bin");
  const std::string ck = error_without_blocking(ckpt, [&] { CheckpointFile::open((kDir / "ckpt").string(), false); });
  EXPECT_HAS(ck, "cannot read '" + ckpt + "': not a regular file (a FIFO");
  // The case file: the reason said (it was "cannot open the case file" alone).
  const std::string toml = make_fifo("case.fifo.toml");
  EXPECT_HAS(error_without_blocking(toml, [&] { load_case(toml); }),
             toml + ": cannot open the case file: not a regular file (a FIFO");
  // A symbolic-link loop gives the system's reason, naming the file.
  fs::remove(kDir / "loop1.data");
  fs::remove(kDir / "loop2.data");
  fs::create_symlink("loop2.data", kDir / "loop1.data");
  fs::create_symlink("loop1.data", kDir / "loop2.data");
  EXPECT_HAS(error_without_blocking(data, [&] { read_particle_file((kDir / "loop1.data").string(), "auto"); }),
             "loop1.data: cannot open the particle file: Too many levels of symbolic links");
}

// D4: a snapshot's type byte is 0 (fluid) or 1 (solid); 7 made its fluid solid.
TEST(BadInput, SnapshotTypeOtherThanFluidOrSolidRefused) {
  Particles p;
  p.add(Kind::fluid, 0.1, 0.2, 0.3, 0);
  p.add(Kind::solid, 0.4, 0.5, 0.6, 0);
  p.add(Kind::fluid, 0.7, 0.8, 0.9, 0);
  fs::create_directories(kDir);
  const std::string path = (kDir / "type7.vtu").string();
  write_vtu(path, p, 0.0, 0);
  ASSERT_EQ(read_vtu(path).type.size(), 3u);
  // The type array is the first UInt8 point array: its bytes follow its 8-byte length 3.
  std::string f = read_file(path);
  const std::string three_bytes = std::string("\x03\0\0\0\0\0\0\0", 8) + std::string("\x00\x01\x00", 3);
  const std::size_t at = f.find(three_bytes);
  ASSERT_NE(at, std::string::npos);
  f[at + 8 + 2] = 7;
  write_file_atomic(path, f);
  try {
    read_vtu(path);
    ADD_FAILURE() << "type 7 accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(std::string(e.what()), path);
    EXPECT_HAS(std::string(e.what()), "array 'type' holds 7 at particle 2: expected 0 (fluid) or 1 (solid)");
  }
}

// D5: Atom Type Labels give each type one label and each label one type.
TEST(BadInput, DuplicateAtomTypeLabelsRefused) {
  const std::string head = R"(labels

2 atoms
2 atom types
0 1e-3 xlo xhi
0 1e-3 ylo yhi
0 1e-3 zlo zhi

Atom Type Labels

)";
  const std::string atoms = "\nAtoms # atomic\n\n1 1 1e-4 1e-4 1e-4\n2 2 3e-4 1e-4 1e-4\n";
  auto error = [](const std::string& path) -> std::string {
    try {
      read_particle_file(path, "auto");
    } catch (const CaseError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_HAS(error(write_file("dup-type.data", head + "1 fluid\n1 wall\n" + atoms)),
             "dup-type.data:12: Atom Type Labels: type 1 is already labelled 'fluid' (line 11), got 'wall'");
  EXPECT_HAS(error(write_file("dup-label.data", head + "1 wall\n2 wall\n" + atoms)),
             "dup-label.data:12: Atom Type Labels: the label 'wall' is already type 1's (line 11)");
  // (distinct labels still read)
  const ParticleFileData d = read_particle_file(write_file("labels-ok.data", head + "1 fluid\n2 wall\n" + atoms), "auto");
  EXPECT_EQ(d.names[0], "fluid");
  EXPECT_EQ(d.names[1], "wall");
}

// D13: a LAMMPS header box of nan (or inf) is said to be one, not "expected a section name".
TEST(BadInput, NonFiniteLammpsBoxBoundsNamed) {
  auto error = [](const std::string& path) -> std::string {
    try {
      read_particle_file(path, "auto");
    } catch (const CaseError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const std::string rest = "0 1e-3 ylo yhi\n0 1e-3 zlo zhi\n\nAtoms # atomic\n\n1 1 1e-4 1e-4 1e-4\n";
  const std::string nan = error(write_file("nanbox.data", "t\n\n1 atoms\n1 atom types\nnan nan xlo xhi\n" + rest));
  EXPECT_HAS(nan, "nanbox.data:5: expected finite numbers in the header line, got 'nan nan xlo xhi' (the box's "
                  "bounds lo < hi before xlo xhi)");
  EXPECT_EQ(nan.find("section name"), std::string::npos) << nan;
  EXPECT_HAS(error(write_file("infbox.data", "t\n\n1 atoms\n1 atom types\n0 inf xlo xhi\n" + rest)),
             "infbox.data:5: expected two finite numbers lo < hi before xlo xhi, got '0' 'inf'");
}

// D2: vg_n above 100 (m = 1 - 1/n is 1 from about 1e16 on: a run lost half its droplet and
// gave a negative water_carried, exit 0).
TEST(BadInput, VanGenuchtenNBeyondSoilsRefused) {
  const std::string ok = write_case("io_bad_input", "porous", kPorous);
  EXPECT_NO_THROW(load_case(ok, {"material.rock.vg_n=100"}));
  for (const char* n : {"1e17", "1e300", "101"}) {
    const std::string msg = error_of(ok, {std::string("material.rock.vg_n=") + n});
    EXPECT_HAS(msg, "key 'material.rock.vg_n'");
    EXPECT_HAS(msg, "expected a van Genuchten n from 1 to 100");
  }
  const std::string text = replaced(kPorous, "vg_n = 2.0", "vg_n = 1e17");
  EXPECT_HAS(error_of(write_case("io_bad_input", "vgn", text)),
             fmt::format("vgn.toml:{}: key 'material.rock.vg_n'", line_of(text, "vg_n = 1e17")));
}

// D9: S_s, vg_alpha and K_s whose derived storage, capacity or pair conductivity overflow
// (S_s = 1e308 wrote water_matrix = -inf at step 0).
TEST(BadInput, PorousParametersWhoseStorageOrConductivityOverflowsRefused) {
  const std::string ok = write_case("io_bad_input", "porous", kPorous);
  EXPECT_NO_THROW(load_case(ok, {"material.rock.S_s=1e-3"}));
  const std::string text = replaced(kPorous, "S_s = 3.09e-6", "S_s = 1e308");
  const std::string msg = error_of(write_case("io_bad_input", "ss", text));
  EXPECT_HAS(msg, fmt::format("ss.toml:{}: key 'material.rock.S_s'", line_of(text, "S_s = 1e308")));
  EXPECT_HAS(msg, "Float32");
  EXPECT_HAS(msg, "expected a specific storage per pascal");
  EXPECT_HAS(error_of(ok, {"material.rock.S_s=1e30"}), "key 'material.rock.S_s'");
  EXPECT_HAS(error_of(ok, {"material.rock.vg_alpha=1e300"}), "key 'material.rock.vg_alpha'");
  const std::string k = error_of(ok, {"material.rock.K_s=1e300"});
  EXPECT_HAS(k, "key 'material.rock.K_s'");
  EXPECT_HAS(k, "pair conductivity");
  EXPECT_HAS(error_of(ok, {"material.rock.K_s=[1e300, 1e300, 1e300]"}), "key 'material.rock.K_s'");
}

// D7: a box, sphere or cylinder longer than a periodic axis folds onto itself (a box twice
// the period made as many particles as one of a period, a sphere wider than it a slab).
TEST(BadInput, BodyLongerThanAPeriodRefused) {
  const std::string path = write_case("io_bad_input", "periodic", kPeriodic);
  EXPECT_NO_THROW(load_case(path));  // (exactly one period: fine)
  const std::string box = error_of(path, {"body.water.hi=[1.2e-2, 1.2e-3, 1.6e-3]"});
  EXPECT_HAS(box, fmt::format("periodic.toml:{}: body 'water': the box spans 0.012 m along x (from 0 to 0.012), "
                              "more than the periodic length 0.006 m",
                              line_of(kPeriodic, "[[body]]")));
  EXPECT_HAS(box, "fold onto the others");
  EXPECT_HAS(box, "expected at most the period, or a closed x axis");
  const std::string body = "lo = [0.0, 0.0, 0.0]\nhi = [6.0e-3, 1.2e-3, 1.6e-3]\n";
  const std::string sphere = error_of(write_case(
      "io_bad_input", "sphere",
      replaced(kPeriodic, body, "shape = \"sphere\"\ncenter = [3e-3, 2e-3, 8e-4]\nradius = 1.5e-3\n")));
  EXPECT_HAS(sphere, "body 'water': the sphere spans 0.003 m along z");
  EXPECT_HAS(sphere, "more than the periodic length 0.0016 m");
  EXPECT_HAS(sphere, "a slab");
  const std::string cyl = error_of(write_case(
      "io_bad_input", "cylinder",
      replaced(kPeriodic, body,
               "shape = \"cylinder\"\ncenter = [3e-3, 2e-3, 8e-4]\nradius = 4e-4\naxis = \"x\"\nlength = 7e-3\n")));
  EXPECT_HAS(cyl, "body 'water': the cylinder spans 0.007 m along x");
  // (a sphere within the period, and a cylinder of the period's length, are fine)
  EXPECT_NO_THROW(load_case(write_case(
      "io_bad_input", "cylinder-ok",
      replaced(kPeriodic, body,
               "shape = \"cylinder\"\ncenter = [3e-3, 2e-3, 8e-4]\nradius = 4e-4\naxis = \"x\"\nlength = 6e-3\n"))));
}

// D10: control bytes and non-UTF-8 bytes of user text are shown as ?, not sent raw.
TEST(BadInput, ControlBytesInMessagesShownAsQuestionMarks) {
  EXPECT_EQ(shown_text(std::string("a\0b\x1b[31mRED\xff", 12)), "a?b?[31mRED?");
  const std::string name = write_case("io_bad_input", "name-esc", "[case]\nname = \"a\\u001b[31mRED\"\n" + kPeriodic);
  const std::string msg = error_of(name);
  EXPECT_HAS(msg, "key 'case.name': expected a name without control characters");
  EXPECT_HAS(msg, "got \"a?[31mRED\"");
  EXPECT_EQ(msg.find('\x1b'), std::string::npos);
  const std::string nul = error_of(write_case("io_bad_input", "name-nul", "[case]\nname = \"a\\u0000b\"\n" + kPeriodic));
  EXPECT_HAS(nul, "got \"a?b\" (shown with each as ?)");
  // A binary particle file's bytes are not echoed.
  std::string binary = "x,y,z\n\x01\x02\xfe\xff,1,2\n";
  const std::string bin = write_file("binary.csv", binary);
  try {
    read_particle_file(bin, "auto");
    ADD_FAILURE();
  } catch (const CaseError& e) {
    EXPECT_HAS(std::string(e.what()), "binary.csv:2: column 'x': expected a number, got '?\?\?\?'");
  }
}

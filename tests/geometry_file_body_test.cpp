// [[body]] shape = "file": particles imported from LAMMPS/CSV/XYZ files into a case, and the
// export -> import round trip of a generated fracture.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "case_test_util.hpp"
#include "geometry/bodies.hpp"
#include "io/case_file.hpp"
#include "io/particle_files.hpp"

using namespace pfsph;
using case_test::replaced;
using case_test::write_case;

namespace {

const std::string kDir = std::string(PFSPH_BINARY_DIR) + "/test-tmp/geometry_file_body";

std::string write_file(const std::string& name, const std::string& text) {
  std::filesystem::create_directories(kDir);
  std::ofstream(kDir + "/" + name) << text;
  return kDir + "/" + name;
}

const char* kHead = R"(
[domain]
lo = [0.0, 0.0, 0.0]
hi = [2.0e-3, 2.0e-3, 2.0e-3]
[particles]
dx = 2.0e-4
h = 6.84e-4
[fluid]
c = 2.5
[time]
end = 1e-3
[[material]]
name = "rock"
[[material]]
name = "glass"
)";

std::string build_error(const std::string& name, const std::string& text) {
  const CaseConfig c = load_case(write_case("geometry_file_body", name, text));
  Particles p;
  try {
    build_bodies(c, p);
  } catch (const CaseError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no CaseError";
  return "";
}

// 3 particles on lattice sites (0.5 dx, 1.5 dx, ...), LAMMPS types 1 and 2.
const char* kData = R"(three atoms

3 atoms
2 atom types
0 2e-3 xlo xhi
0 2e-3 ylo yhi
0 2e-3 zlo zhi

Atoms

1 1 1e-4 1e-4 1e-4
2 2 3e-4 1e-4 1e-4
3 2 5e-4 1e-4 1e-4
)";

}  // namespace

TEST(FileBody, LammpsTypesMappedByTheCase) {
  write_file("three.data", kData);
  const std::string text = std::string(kHead) + R"(
[[body]]
name = "imported"
shape = "file"
file = "three.data"
types = { 1 = "fluid", 2 = "glass" }
velocity = [0.0, -0.5, 0.0]
)";
  // The file path is relative to the case file's folder.
  std::ofstream(kDir + "/case.toml") << text;
  const CaseConfig c = load_case(kDir + "/case.toml");
  Particles p;
  build_bodies(c, p);
  ASSERT_EQ(p.n_local, 3u);
  EXPECT_EQ(p.kind[0], Kind::fluid);
  EXPECT_EQ(p.kind[1], Kind::solid);
  EXPECT_EQ(p.material[2], 1);  // glass
  EXPECT_DOUBLE_EQ(p.x[2], 5e-4);
  EXPECT_DOUBLE_EQ(p.vy[0], -0.5);
  EXPECT_DOUBLE_EQ(p.vy[1], 0.0);  // solids are fixed
}

TEST(FileBody, ErrorsNameTheParticleFileLine) {
  write_file("three.data", kData);
  const std::string base = std::string(kHead) + R"(
[[body]]
name = "imported"
shape = "file"
file = "three.data"
types = { 1 = "fluid", 2 = "rock" }
)";
  const std::string path = write_case("geometry_file_body", "base", base);
  (void)path;
  // Unmapped type.
  EXPECT_HAS(build_error("unmapped", replaced(base, "types = { 1 = \"fluid\", 2 = \"rock\" }", "types = { 1 = \"fluid\" }")),
             "three.data:12: type '2' is not in the body's types table");
  // A key that matches no type of the file (a misspelt name, a type the file lacks).
  EXPECT_HAS(build_error("unused", replaced(base, "types = { 1 = \"fluid\", 2 = \"rock\" }",
                                            "types = { 1 = \"fluid\", 2 = \"rock\", 7 = \"rock\" }")),
             "body 'imported': types key '7' matches no type of ");
  // No types table: LAMMPS numbers are neither "fluid" nor material names.
  EXPECT_HAS(build_error("nomap", replaced(base, "types = { 1 = \"fluid\", 2 = \"rock\" }\n", "")),
             "three.data:11: type '1' is neither \"fluid\" nor a [[material]] name");
  // On a periodic axis a position a million periods away (1e300 m) is refused: the wrap
  // would lose its digits (it made -inf or x = 0).
  EXPECT_HAS(build_error("far", replaced(replaced(base, "[domain]\n", "[domain]\nperiodic = [true, false, false]\n"),
                                         "types = {", "offset = [1e300, 0.0, 0.0]\ntypes = {")),
             "lies more than 1e6 periods outside the periodic domain along x");
  // A file that cannot be opened says why.
  EXPECT_HAS(build_error("missing", replaced(base, "file = \"three.data\"", "file = \"nothere.data\"")),
             "nothere.data: cannot open the particle file: no such file");
  std::filesystem::create_directories(kDir + "/adir.data");
  EXPECT_HAS(build_error("adir", replaced(base, "file = \"three.data\"", "file = \"adir.data\"")),
             "adir.data: cannot open the particle file: it is a directory, not a file");
  // A file in mm for a case in m: outside the domain, with the file's span named (and on a
  // periodic axis, where it would wrap onto itself, refused as such).
  write_file("mm.csv", "x,y,z,type\n0.1,0.1,0.1,fluid\n1.9,0.3,0.1,fluid\n");
  const std::string mm = replaced(replaced(base, "file = \"three.data\"", "file = \"mm.csv\""),
                                  "types = { 1 = \"fluid\", 2 = \"rock\" }", "");
  EXPECT_HAS(build_error("mm", mm), "the file's particles span 1.8 m along x, 900 times the domain's length: a file "
                                    "in other units (the case is in m)?");
  EXPECT_HAS(build_error("mm-periodic", replaced(mm, "[domain]\n", "[domain]\nperiodic = [true, false, false]\n")),
             "the file's particles span 1.8 m along x, 900 times the periodic domain's length 0.002 m");
  // Outside the domain after the offset.
  EXPECT_HAS(build_error("outside", base + "offset = [1.6e-3, 0.0, 0.0]\n"),
             "three.data:13: particle at (0.0021, 0.0001, 0.0001) (after the offset) lies outside the domain along x");
  // Moved far off by their image flags along a periodic axis (whole lengths of the header's
  // box): the message names them.
  std::string far_images = replaced(kData, "Atoms\n", "Atoms # atomic\n");
  for (const char* atom : {"1 1 1e-4 1e-4 1e-4", "2 2 3e-4 1e-4 1e-4", "3 2 5e-4 1e-4 1e-4"})
    far_images = replaced(far_images, atom, std::string(atom) + " 0 1000000000 0");
  write_file("imaged.data", far_images);
  EXPECT_HAS(build_error("imaged", replaced(replaced(base, "file = \"three.data\"", "file = \"imaged.data\""),
                                            "[domain]\n", "[domain]\nperiodic = [false, true, false]\n")),
             "imaged.data:11: particle at (0.0001, 2000000, 0.0001) (unwrapped by the line's image flags 0 1000000000 0, "
             "whole lengths of the header's box 0.002 x 0.002 x 0.002 m) lies more than 1e6 periods outside the "
             "periodic domain along y");
  // Overlap with an earlier lattice body, and its skip.
  const std::string block = std::string(kHead) + R"(
[[body]]
name = "block"
lo = [0.0, 0.0, 0.0]
hi = [4.0e-4, 2.0e-4, 2.0e-4]
)" + base.substr(std::string(kHead).size());
  EXPECT_HAS(build_error("overlap", block), "three.data:11: ");
  EXPECT_HAS(build_error("overlap", block), "body 'imported' overlaps body 'block'");
  const CaseConfig c = load_case(write_case("geometry_file_body", "skip", block + "overlap = \"skip\"\n"));
  Particles p;
  build_bodies(c, p);
  EXPECT_EQ(p.n_local, 2u + 1u);  // the block's 2 sites and the third particle
  // Two particles of one file in one lattice cell.
  write_file("dup.csv", "x,y,z\n1e-4,1e-4,1e-4\n1.5e-4,1e-4,1e-4\n");
  EXPECT_HAS(build_error("dup", std::string(kHead) + "[[body]]\nname = \"d\"\nshape = \"file\"\nfile = \"dup.csv\"\n"),
             "dup.csv:3: two particles of body 'd'");
  // overlap = "keep": an off-lattice file keeps both particles of the shared cell (an FCC
  // wall, a packing), but still may not overlap another body, and only files may say it.
  {
    const std::string keep = std::string(kHead) +
                             "[[body]]\nname = \"d\"\nshape = \"file\"\nfile = \"dup.csv\"\n"
                             "overlap = \"keep\"\n";
    Particles kept;
    build_bodies(load_case(write_case("geometry_file_body", "keep", keep)), kept);
    ASSERT_EQ(kept.n_local, 2u);
    EXPECT_EQ(kept.x[0], 1e-4);
    EXPECT_EQ(kept.x[1], 1.5e-4);
    const std::string after_block = std::string(kHead) +
                                    "[[body]]\nname = \"block\"\nlo = [0.0, 0.0, 0.0]\n"
                                    "hi = [2.0e-4, 2.0e-4, 2.0e-4]\n" + keep.substr(std::string(kHead).size());
    EXPECT_HAS(build_error("keep_overlap", after_block), "body 'd' overlaps body 'block'");
    EXPECT_HAS(case_test::error_of(write_case(
                   "geometry_file_body", "keep_box",
                   std::string(kHead) + "[[body]]\nname = \"b\"\noverlap = \"keep\"\n")),
               "key 'body.b.overlap': \"keep\" is for shape = \"file\" bodies only");
  }
  // A missing file, at build time (load_case does not open it).
  EXPECT_HAS(build_error("missing", replaced(base, "three.data", "nothere.data")),
             "body 'imported': ");
  // kind and types together.
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "both", base + "kind = \"fluid\"\n")),
             "give either kind (and material) for every particle, or types");
  // (at the line of the types table, not the body's header)
  const std::string badtype = replaced(base, "2 = \"rock\"", "2 = \"rok\"");
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "badtype", badtype)),
             fmt::format("badtype.toml:{}: key 'body.imported.types.2': expected \"fluid\" or a [[material]] name",
                         case_test::line_of(badtype, "types = {")));
  // An empty types table, an empty path.
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "notypes",
                                            replaced(base, "types = { 1 = \"fluid\", 2 = \"rock\" }", "types = {}"))),
             "key 'body.imported.types': expected at least one entry");
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "nopath", replaced(base, "\"three.data\"", "\"\""))),
             "key 'body.imported.file': expected the path of a particle file, got \"\"");
}

TEST(FileBody, ImageFlagsAlongAClosedAxisAreIgnoredWithAWarning) {
  // As LAMMPS read_data: a flag along an axis the domain does not make periodic is reset to
  // 0 (the atom stays where its line puts it, once warned of); along a periodic axis it
  // unwraps by the header's box length as before, here 1e-3 of a 2e-3 domain (so the wrap
  // does not undo it).
  write_file("closed_images.data",
             replaced(replaced(replaced(replaced(kData, "Atoms\n", "Atoms # atomic\n"), "0 2e-3 xlo xhi", "0 1e-3 xlo xhi"),
                               "2 2 3e-4 1e-4 1e-4", "2 2 3e-4 1e-4 1e-4 1 1 0"),
                      "3 2 5e-4 1e-4 1e-4", "3 2 5e-4 1e-4 1e-4 0 0 -2"));
  const std::string text = std::string(kHead) + R"(
[[body]]
name = "imported"
shape = "file"
file = "closed_images.data"
types = { 1 = "fluid", 2 = "rock" }
)";
  const std::string open_x = replaced(text, "[domain]\n", "[domain]\nperiodic = [true, false, false]\n");
  const std::string path = write_case("geometry_file_body", "closed_images", open_x);
  Particles p;
  testing::internal::CaptureStderr();
  build_bodies(load_case(path), p);
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(p.n_local, 3u);
  EXPECT_EQ(p.x[1], 3e-4 + 1e-3);  // unwrapped along the periodic x
  EXPECT_EQ(p.y[1], 1e-4);         // kept along the closed y
  EXPECT_EQ(p.z[2], 1e-4);         // and z
  EXPECT_HAS(err, "warning: " + kDir + "/closed_images.data:12: 2 atoms have non-zero image flags along y, z "
                  "(the first on this line), which the case does not make periodic (key 'domain.periodic' of " +
                  path + "): those flags are ignored, as LAMMPS read_data resets them to 0");
  EXPECT_HAS(err, "(body 'imported', " + path + ":");
  EXPECT_EQ(err.find("image flags", err.find("image flags") + 1), std::string::npos) << "one warning: " << err;
  // Every axis periodic: no warning (and the flags along z unwrap, then wrap back).
  Particles q;
  testing::internal::CaptureStderr();
  build_bodies(load_case(write_case("geometry_file_body", "open_images",
                                    replaced(text, "[domain]\n", "[domain]\nperiodic = [true, true, true]\n"))),
               q);
  EXPECT_EQ(testing::internal::GetCapturedStderr().find("image flags"), std::string::npos);
  ASSERT_EQ(q.n_local, 3u);
  EXPECT_EQ(q.x[1], p.x[1]);
}

TEST(FileBody, IdsFollowTheFileOrderNotItsAtomIds) {
  // (docs/case-format.md, "Ids") The file's atom ids only match Velocities lines to atoms:
  // particles are numbered in the order of the Atoms lines.
  write_file("ids.data", R"(shuffled ids

3 atoms
1 atom types
0 2e-3 xlo xhi
0 2e-3 ylo yhi
0 2e-3 zlo zhi

Atoms # atomic

9 1 1e-4 1e-4 1e-4
4 1 3e-4 1e-4 1e-4
6 1 5e-4 1e-4 1e-4

Velocities

4 0 0.4 0
6 0 0.6 0
9 0 0.9 0
)");
  const CaseConfig c = load_case(write_case("geometry_file_body", "ids", std::string(kHead) + R"(
[[body]]
name = "imported"
shape = "file"
file = "ids.data"
kind = "fluid"
)"));
  Particles p;
  build_bodies(c, p);
  ASSERT_EQ(p.n_local, 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(p.id[i], i);
  EXPECT_EQ(p.x[1], 3e-4);
  EXPECT_EQ(p.vy[0], 0.9);
  EXPECT_EQ(p.vy[1], 0.4);
}

TEST(FileBody, ExportImportRoundTripOfARoughFracture) {
  // A rough fracture and a fluid block, exported in each format and imported as one file
  // body: the same particles, positions bit for bit, kinds and materials kept.
  const std::string gen = std::string(kHead) + R"(
[[body]]
name = "frac"
kind = "solid"
shape = "fracture"
material = "glass"
[body.fracture]
origin = [0.0, 0.0, 1.2e-3]
width = 2.0e-3
length = 2.0e-3
aperture = 8.0e-4
roughness = "self-affine"
zeta = 0.75
delta = 2.0e-4
seed = 9
[[body]]
name = "water"
overlap = "skip"
lo = [0.0, 0.0, 1.0e-3]
hi = [2.0e-3, 2.0e-3, 2.2e-3]
velocity = [0.0, -0.25, 0.0]
)";
  auto periodic_tall = [](const std::string& t) {
    return replaced(replaced(t, "[domain]\n", "[domain]\nperiodic = [true, false, false]\n"),
                    "hi = [2.0e-3, 2.0e-3, 2.0e-3]", "hi = [2.0e-3, 2.0e-3, 4.0e-3]");
  };
  const std::string gen_path = write_case("geometry_file_body", "gen", periodic_tall(gen));
  const CaseConfig cg = load_case(gen_path);
  Particles pg;
  std::vector<std::size_t> end;
  build_bodies(cg, pg, &end);
  ASSERT_EQ(end.size(), 2u);
  ASSERT_GT(end[1], end[0]);
  for (const std::string f : {"lammps", "csv", "xyz"}) {
    const std::string out = std::filesystem::path(gen_path).parent_path() / ("gen." + f);
    write_particle_file(out, f, pg, 0, pg.n_local, cg, "round trip");
    const std::string imp = std::string(kHead) + "[[body]]\nname = \"all\"\nshape = \"file\"\nfile = \"gen." + f + "\"\n";
    const CaseConfig ci = load_case(write_case("geometry_file_body", "imp-" + f, periodic_tall(imp)));
    Particles pi;
    build_bodies(ci, pi);
    ASSERT_EQ(pi.n_local, pg.n_local) << f;
    for (std::size_t i = 0; i < pg.n_local; ++i) {
      ASSERT_EQ(pi.x[i], pg.x[i]) << f << " particle " << i;
      ASSERT_EQ(pi.y[i], pg.y[i]) << f;
      ASSERT_EQ(pi.z[i], pg.z[i]) << f;
      ASSERT_EQ(pi.kind[i], pg.kind[i]) << f;
      ASSERT_EQ(pi.material[i], pg.material[i]) << f;
      ASSERT_EQ(pi.id[i], pg.id[i]) << f;  // (the same order: the same ids)
      if (f != "xyz") { ASSERT_EQ(pi.vy[i], pg.vy[i]) << f; }
    }
  }
}

TEST(FileBody, AMaterialMayNotBeNamedFluid) {
  // "fluid" is the label of fluid particles: a material of that name made an export read back
  // all fluid.
  const std::string text = replaced(std::string(kHead), "name = \"glass\"", "name = \"fluid\"") +
                           "[[body]]\nname = \"b\"\nkind = \"solid\"\nmaterial = \"fluid\"\n";
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "fluidname", text)),
             "key 'material[2].name': \"fluid\" is reserved: particle files and types tables use it");
}

TEST(FileBody, TheSuggestedTypesKeyIsQuotedWhereItMustBe) {
  // A label with a comma (a quoted CSV field) is suggested as a quoted TOML key.
  write_file("comma.csv", "x,y,z,type\n1e-4,1e-4,1e-4,\"fluid, water\"\n");
  EXPECT_HAS(build_error("comma", std::string(kHead) + "[[body]]\nname = \"imp\"\nshape = \"file\"\nfile = \"comma.csv\"\n"),
             "e.g. types = { \"fluid, water\" = \"fluid\" }");
}

TEST(FileBody, TypesNeedATypedFile) {
  write_file("notype.csv", "x,y,z\n1e-4,1e-4,1e-4\n");
  EXPECT_HAS(build_error("notype", std::string(kHead) + "[[body]]\nname = \"imp\"\nshape = \"file\"\n"
                                                         "file = \"notype.csv\"\ntypes = { fluid = \"rock\" }\n"),
             "body 'imp': types is given, but " + kDir + "/notype.csv has no types (no 'type' column)");
}

TEST(FileBody, PorousParticlesOfAMixedFileTakeTheBodysWater) {
  const std::string head = std::string(kHead) + R"(
[gravity]
g = [0.0, -9.81, 0.0]
[[material]]
name = "sand"
porous = true
theta_s = 0.4
theta_r = 0.05
K_s = 1.0e-5
S_s = 1.0e-4
vg_alpha = 3.0
vg_n = 2.0
)";
  write_file("mixed.csv", "x,y,z,type\n1e-4,1e-4,1e-4,fluid\n3e-4,1e-4,1e-4,sand\n5e-4,1e-4,1e-4,rock\n");
  const std::string body = "[[body]]\nname = \"imp\"\nshape = \"file\"\nfile = \"mixed.csv\"\n";
  // Without psi or theta its porous particle would start saturated: an error that says so.
  EXPECT_HAS(build_error("mixed_nowater", head + body),
             "mixed.csv:3: a particle of porous material 'sand' needs its initial water: give body 'imp'");
  // psi (and a gradient) on the body: the sand particle takes it, the others have none.
  {
    const CaseConfig c = load_case(write_case("geometry_file_body", "mixed_psi",
                                              head + body + "psi = -2.0\npsi_gradient = [0.0, -1.0, 0.0]\n"));
    Particles p;
    build_bodies(c, p);
    ASSERT_EQ(p.n_local, 3u);
    EXPECT_EQ(p.kind[1], Kind::solid);
    EXPECT_DOUBLE_EQ(p.psi[1], -2.0 - 1e-4);
  }
  // theta, checked against the porous material's range at load.
  {
    const CaseConfig c = load_case(write_case("geometry_file_body", "mixed_theta", head + body + "theta = 0.2\n"));
    Particles p;
    build_bodies(c, p);
    EXPECT_DOUBLE_EQ(p.theta[1], 0.2);
  }
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "mixed_badtheta", head + body + "theta = 0.5\n")),
             "key 'body.imp.theta': expected theta_r < theta <= theta_s of material \"sand\" (0.05 < theta <= 0.4), got 0.5");
  // Water keys where no porous particle can be, or where the file holds none.
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "nonporous", std::string(kHead) + body + "psi = -1.0\n")),
             "key 'body.imp.psi': only used for porous particles, and no [[material]] is porous");
  write_file("dry.csv", "x,y,z,type\n1e-4,1e-4,1e-4,fluid\n");
  EXPECT_HAS(build_error("dry", head + replaced(body, "mixed.csv", "dry.csv") + "psi = -1.0\n"),
             "body 'imp': psi or theta is given, but " + kDir + "/dry.csv holds no particle of a porous material");
  // An explicit fluid kind still refuses them.
  EXPECT_HAS(case_test::error_of(write_case("geometry_file_body", "fluidkind", head + body + "kind = \"fluid\"\npsi = -1.0\n")),
             "key 'body.imp.psi': only used with kind = \"solid\"");
}

TEST(FileBody, APartialCellAtAClosedHiIsACellOfItsOwn) {
  // hi.x = 5.25 dx: the sites' cubes end at 5 dx; a particle at 5 dx lies in the domain, in the
  // partial cell beyond the last site's, and is no duplicate of the particle at 4.05 dx.
  write_file("edge.csv", "x,y,z\n8.1e-4,1e-4,1e-4\n1.0e-3,1e-4,1e-4\n");
  const std::string text = replaced(std::string(kHead), "hi = [2.0e-3, 2.0e-3, 2.0e-3]", "hi = [1.05e-3, 2.0e-3, 2.0e-3]") +
                           "[[body]]\nname = \"imp\"\nshape = \"file\"\nfile = \"edge.csv\"\n";
  const CaseConfig c = load_case(write_case("geometry_file_body", "edge", text));
  Particles p;
  build_bodies(c, p);
  ASSERT_EQ(p.n_local, 2u);
  EXPECT_EQ(p.x[1], 1.0e-3);
  // Two particles in that partial cell are still a duplicate.
  write_file("edge2.csv", "x,y,z\n1.0e-3,1e-4,1e-4\n1.04e-3,1e-4,1e-4\n");
  EXPECT_HAS(build_error("edge2", replaced(text, "edge.csv", "edge2.csv")), "edge2.csv:3: two particles of body 'imp'");
}

TEST(FileBody, ATypeMappedTwiceWaysIsAnError) {
  // A LAMMPS type named in Masses ("# wall") and mapped both by its number and by its name to
  // different roles: the last key had won, silently.
  write_file("named.data", R"(named types

2 atoms
2 atom types
0 2e-3 xlo xhi
0 2e-3 ylo yhi
0 2e-3 zlo zhi

Masses

1 8e-9 # fluid
2 8e-9 # wall

Atoms

1 1 1e-4 1e-4 1e-4
2 2 3e-4 1e-4 1e-4
)");
  const std::string body = "[[body]]\nname = \"imp\"\nshape = \"file\"\nfile = \"named.data\"\n";
  EXPECT_HAS(build_error("twice", std::string(kHead) + body + "types = { 1 = \"fluid\", 2 = \"glass\", wall = \"rock\" }\n"),
             "types maps the file's type 2 twice, as 'glass' by the key '2' and as 'rock' by the key 'wall'");
  // The same role by both keys is no conflict.
  const CaseConfig c = load_case(write_case("geometry_file_body", "same", std::string(kHead) + body +
                                            "types = { 1 = \"fluid\", 2 = \"rock\", wall = \"rock\" }\n"));
  Particles p;
  build_bodies(c, p);
  ASSERT_EQ(p.n_local, 2u);
  EXPECT_EQ(p.kind[1], Kind::solid);
  EXPECT_EQ(p.material[1], 0);  // rock

  // Materials named by digits, as in a file pfsph exported ("# 2", "# 1" in Masses): a key
  // that is a type's number means that type, not the type whose name it is.
  write_file("digits.data", R"(digit names

3 atoms
3 atom types
0 2e-3 xlo xhi
0 2e-3 ylo yhi
0 2e-3 zlo zhi

Masses

1 8e-9 # fluid
2 8e-9 # 2
3 8e-9 # 1

Atoms

1 1 1e-4 1e-4 1e-4
2 2 3e-4 1e-4 1e-4
3 3 5e-4 1e-4 1e-4
)");
  const std::string digits_head = replaced(replaced(kHead, "name = \"rock\"", "name = \"2\""), "name = \"glass\"",
                                           "name = \"1\"");
  const CaseConfig dc = load_case(write_case("geometry_file_body", "digits", digits_head +
                                             "[[body]]\nname = \"imp\"\nshape = \"file\"\nfile = \"digits.data\"\n"
                                             "types = { 1 = \"fluid\", 2 = \"2\", 3 = \"1\" }\n"));
  Particles dp;
  build_bodies(dc, dp);
  ASSERT_EQ(dp.n_local, 3u);
  for (std::size_t i = 0; i < 3; ++i) {  // (by position: the build may order them otherwise)
    const int type = int(std::lround((dp.x[i] / 1e-4 - 1) / 2)) + 1;  // x = 1, 3, 5 (x 1e-4): types 1, 2, 3
    const bool want_fluid = type == 1;
    const int want_material = type == 2 ? 0 : 1;  // (materials "2", "1" in that order)
    EXPECT_EQ(dp.kind[i], want_fluid ? Kind::fluid : Kind::solid) << "type " << type;
    if (!want_fluid) {
      EXPECT_EQ(dp.material[i], want_material) << "type " << type;
    }
  }

  // With Atom Type Labels the Masses comment's name still maps ("wall" below, labelled
  // "solid"); and a label that names no role defers to it when the body has no types table.
  write_file("labelled.data", R"(labelled types

2 atoms
2 atom types
0 2e-3 xlo xhi
0 2e-3 ylo yhi
0 2e-3 zlo zhi

Atom Type Labels

1 water
2 solid

Masses

1 8e-9 # fluid
2 8e-9 # glass

Atoms

1 1 1e-4 1e-4 1e-4
2 2 3e-4 1e-4 1e-4
)");
  const std::string labelled = "[[body]]\nname = \"imp\"\nshape = \"file\"\nfile = \"labelled.data\"\n";
  for (const std::string& types : {std::string("types = { water = \"fluid\", glass = \"rock\" }\n"), std::string()}) {
    const CaseConfig cl = load_case(write_case("geometry_file_body", "labelled", std::string(kHead) + labelled + types));
    Particles q;
    build_bodies(cl, q);
    ASSERT_EQ(q.n_local, 2u) << types;
    EXPECT_EQ(q.kind[0], Kind::fluid) << types;
    EXPECT_EQ(q.kind[1], Kind::solid) << types;
    EXPECT_EQ(q.material[1], types.empty() ? 1 : 0) << types;  // the Masses name glass; the table's rock
  }
}

// D13: a particle file's velocities are held to stop.max_mach as a body's velocity is.
TEST(FileBody, ParticleFileVelocityBeyondMaxMachRefused) {
  write_file("fast.csv", "x,y,z,type,vx,vy,vz\n1e-4,1e-4,1e-4,fluid,0,0,0\n3e-4,1e-4,1e-4,fluid,1e300,0,0\n");
  const std::string text = std::string(R"([domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 1.0e-3, 1.0e-3]
[particles]
dx = 2.0e-4
h = 6.84e-4
[fluid]
c = 2.5
[time]
max_steps = 1
[[body]]
name = "w"
shape = "file"
file = "fast.csv"
)");
  std::ofstream(kDir + "/fast.toml") << text;
  const CaseConfig c = load_case(kDir + "/fast.toml");
  Particles p;
  try {
    build_bodies(c, p);
    ADD_FAILURE() << "a velocity of 1e300 m/s built";
  } catch (const CaseError& e) {
    EXPECT_HAS(std::string(e.what()), "fast.csv:3: the file's velocity (1e+300, 0, 0) m/s (body 'w'");
    EXPECT_HAS(std::string(e.what()), "more than stop.max_mach = 10 times the sound speed");
  }
}

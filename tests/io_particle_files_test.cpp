// Particle files (io/particle_files.hpp): a hand-written LAMMPS data file with known values,
// CSV and XYZ, malformed files (errors name file and line), and write -> read round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "case_test_util.hpp"
#include "io/particle_files.hpp"

using namespace pfsph;

namespace {

std::string write_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(PFSPH_BINARY_DIR) / "test-tmp" / "io_particle_files";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

std::string error_reading(const std::string& path, const std::string& format = "auto") {
  try {
    read_particle_file(path, format);
  } catch (const CaseError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no CaseError for " << path;
  return "";
}

const char* kLammps = R"(LAMMPS data file from a hand-written test (title line)

4 atoms
2 atom types

0.0 1.0e-3 xlo xhi
-5.0e-4 5.0e-4 ylo yhi
0.0 2.0e-3 zlo zhi

Masses

1 8e-9 # fluid
2 8e-9   # rock wall

Atoms # atomic

1 1 1.0e-4 2.0e-4 3.0e-4
2 2 5.0e-4 -1.0e-4 1.5e-3 0 0 0
7 2 9.0e-4 4.0e-4 1.0e-4 -1 0 1
3 1 2.5e-4 0.0 5.0e-4   # a comment

Velocities

7 0 0 0
1 0.1 -0.2 0.3
2 0.0 0.0 0.0
3 0.0 0.0 0.0
)";

}  // namespace

TEST(LammpsData, HandWrittenFileKnownValues) {
  const std::string path = write_file("known.data", kLammps);
  const ParticleFileData d = read_particle_file(path);
  EXPECT_EQ(d.format, "lammps");
  ASSERT_EQ(d.size(), 4u);
  EXPECT_DOUBLE_EQ(d.x[0], 1.0e-4);
  EXPECT_DOUBLE_EQ(d.y[0], 2.0e-4);
  EXPECT_DOUBLE_EQ(d.z[0], 3.0e-4);
  EXPECT_DOUBLE_EQ(d.z[1], 1.5e-3);
  // Image flags (-1, 0, 1) unwrap by the box lengths 1e-3 and 2e-3.
  EXPECT_DOUBLE_EQ(d.x[2], 9.0e-4 - 1.0e-3);
  EXPECT_DOUBLE_EQ(d.y[2], 4.0e-4);
  EXPECT_DOUBLE_EQ(d.z[2], 1.0e-4 + 2.0e-3);
  EXPECT_EQ(d.line[0], 17u);
  EXPECT_EQ(d.line[3], 20u);
  ASSERT_TRUE(d.has_types());
  EXPECT_EQ(d.labels[d.type[0]], "1");
  EXPECT_EQ(d.labels[d.type[2]], "2");
  EXPECT_EQ(d.names[0], "fluid");  // from the Masses comments
  EXPECT_EQ(d.names[1], "rock");
  ASSERT_TRUE(d.has_box);
  EXPECT_DOUBLE_EQ(d.box_lo.y, -5e-4);
  EXPECT_DOUBLE_EQ(d.box_hi.z, 2e-3);
  EXPECT_DOUBLE_EQ(d.masses[1], 8e-9);
  EXPECT_EQ(d.mass_line[1], 13u);
  ASSERT_TRUE(d.has_velocities());
  EXPECT_DOUBLE_EQ(d.vx[0], 0.1);
  EXPECT_DOUBLE_EQ(d.vz[0], 0.3);
  EXPECT_DOUBLE_EQ(d.vx[1], 0.0);
  EXPECT_EQ(d.mass_names[1], "rock");
}

TEST(LammpsData, ImageFlagsUnwrapOnlyAlongThePeriodicAxes) {
  // kLammps' atom 7 (line 19) has flags -1 0 1; atom 2 (line 18) 0 0 0. With only x periodic
  // the z flag is ignored and counted, x unwraps by the box length 1e-3 as before.
  const std::string path = write_file("periodic_x.data", kLammps);
  const ParticleFileData d = read_particle_file(path, "auto", kFormatKeyHint, {true, false, false});
  EXPECT_DOUBLE_EQ(d.x[2], 9.0e-4 - 1.0e-3);
  EXPECT_EQ(d.z[2], 1.0e-4);
  EXPECT_EQ(d.ignored_images, 1u);
  EXPECT_EQ(d.ignored_image_line, 19u);
  EXPECT_EQ(d.ignored_image_axes, (std::array<bool, 3>{false, false, true}));
  ASSERT_TRUE(d.image_of(2).has_value());
  EXPECT_EQ(*d.image_of(2), (std::array<std::int64_t, 3>{-1, 0, 0}));  // the flags applied
  // Nothing periodic: no flag applied; and a flag along a closed axis needs no box line there.
  const ParticleFileData c = read_particle_file(path, "auto", kFormatKeyHint, {false, false, false});
  EXPECT_EQ(c.x[2], 9.0e-4);
  EXPECT_FALSE(c.image_of(2).has_value());
  EXPECT_EQ(c.ignored_image_axes, (std::array<bool, 3>{true, false, true}));
  std::string nobox = kLammps;
  nobox.erase(nobox.find("0.0 2.0e-3 zlo zhi"), std::string("0.0 2.0e-3 zlo zhi").size());
  const std::string nobox_path = write_file("nobox_z.data", nobox);
  EXPECT_EQ(read_particle_file(nobox_path, "auto", kFormatKeyHint, {true, true, false}).z[2], 1.0e-4);
  EXPECT_HAS(error_reading(nobox_path), "image flag 1 along z needs the header's zlo zhi box line");
}

TEST(LammpsData, OtherAtomStylesAndTypeLabels) {
  const std::string path = write_file("full.lmp", R"(title

2 atoms
3 atom types
1 bonds
1 bond types
0 1 xlo xhi
0 1 ylo yhi
0 1 zlo zhi

Atom Type Labels

1 fluid
3 rock

Atoms # full

1 1 3 0.0 0.1 0.2 0.3
2 1 1 0.5 0.4 0.5 0.6

Bonds

1 1 1 2
)");
  const ParticleFileData d = read_particle_file(path);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_DOUBLE_EQ(d.x[0], 0.1);
  EXPECT_DOUBLE_EQ(d.z[1], 0.6);
  EXPECT_EQ(d.names[d.type[0]], "rock");
  EXPECT_EQ(d.names[d.type[1]], "fluid");
}

TEST(LammpsData, MesoIsTheSphColumnsUnderTheirOlderName) {
  // The thesis's LAMMPS named the SPH atom style meso: 'id type rho e cv x y z', as sph. Its
  // rho, e and cv (here 998, 3.5, 2) are not positions; with image flags x unwraps by 1e-3.
  const std::string text = R"(LAMMPS data file via write_data, version 5 Jun 2019, timestep = 0

2 atoms
2 atom types
0 1e-3 xlo xhi
0 1e-3 ylo yhi
0 1e-3 zlo zhi

Atoms # meso

1 2 998 3.5 2 1e-4 2e-4 3e-4 1 0 0
2 1 998 3.5 2 5e-4 6e-4 7e-4 0 0 0
)";
  for (const char* style : {"meso", "sph"}) {
    const ParticleFileData d =
        read_particle_file(write_file(std::string(style) + ".data", case_test::replaced(text, "# meso", std::string("# ") + style)));
    ASSERT_EQ(d.size(), 2u) << style;
    EXPECT_DOUBLE_EQ(d.x[0], 1e-4 + 1e-3) << style;
    EXPECT_DOUBLE_EQ(d.y[0], 2e-4) << style;
    EXPECT_DOUBLE_EQ(d.z[1], 7e-4) << style;
    EXPECT_EQ(d.labels[d.type[0]], "2") << style;
  }
  // Five columns are no meso line.
  EXPECT_HAS(error_reading(write_file("meso_short.data", case_test::replaced(text, "1 2 998 3.5 2 1e-4 2e-4 3e-4 1 0 0",
                                                                             "1 2 1e-4 2e-4 3e-4"))),
             "meso_short.data:11: Atoms (meso): expected 8 columns, or 11 with image flags, got 5");
}

TEST(ParticleFiles, CompressedFilesAreNamedAsSuch) {
  // A gzip file (LAMMPS read_data takes fracture.data.gz) by its extension, and by its first
  // bytes under any name; an xz one by its bytes. Read as text they failed on the header.
  const std::string gz = write_file("walls.data.gz", std::string("\x1f\x8b\x08\x00rest", 8));
  EXPECT_HAS(error_reading(gz), "walls.data.gz: compressed with gzip: particle files are read as text; "
                                "decompress it first (gzip -dk " + gz + ")");
  EXPECT_HAS(error_reading(gz, "lammps"), "walls.data.gz: compressed with gzip");
  EXPECT_HAS(error_reading(write_file("gz_inside.data", std::string("\x1f\x8b\x08\x00rest", 8))),
             "gz_inside.data: compressed with gzip");
  EXPECT_HAS(error_reading(write_file("xz_inside.csv", std::string("\xfd" "7zXZ\0", 6))),
             "xz_inside.csv: compressed with xz: particle files are read as text; decompress it first (xz -dk ");
  // (a file of fewer bytes than a magic number is text as before)
  EXPECT_HAS(error_reading(write_file("short.xyz", "1")), "short.xyz:1: the file ends after the count");
  // bzip2 by its whole header, "BZh", the block size 1-9 and a block's (or the end's) magic:
  // a LAMMPS title line (free text) that begins with "BZh" is a data file like any other
  EXPECT_HAS(error_reading(write_file("bz_inside.data", std::string("BZh91AY&SYrest"))),
             "bz_inside.data: compressed with bzip2");
  const ParticleFileData d = read_particle_file(
      write_file("bzh_title.data", case_test::replaced(kLammps, "LAMMPS data file from", "BZh-scan data file from")),
      "lammps");
  EXPECT_EQ(d.size(), 4u);
}

TEST(LammpsData, MalformedFilesNameTheLine) {
  auto with = [](const std::string& from, const std::string& to) {
    return case_test::replaced(kLammps, from, to);
  };
  EXPECT_HAS(error_reading(write_file("cols.data", with("1 1 1.0e-4 2.0e-4 3.0e-4", "1 1 1.0e-4 2.0e-4"))),
             "cols.data:17: Atoms (atomic): expected 5 columns, or 8 with image flags, got 4");
  EXPECT_HAS(error_reading(write_file("num.data", with("5.0e-4 -1.0e-4 1.5e-3", "5.0e-4 abc 1.5e-3"))),
             "num.data:18: Atoms: expected a number for y, got 'abc'");
  EXPECT_HAS(error_reading(write_file("type.data", with("3 1 2.5e-4", "3 5 2.5e-4"))),
             "type.data:20: Atoms: expected an atom type from 1 to 2 (header line 4), got '5'");
  EXPECT_HAS(error_reading(write_file("count.data", with("4 atoms", "5 atoms"))),
             "count.data:3: the header says 5 atoms, but the Atoms section has 4");
  EXPECT_HAS(error_reading(write_file("noatoms.data", with("4 atoms\n", ""))),
             "the header has no '<N> atoms' line");
  EXPECT_HAS(error_reading(write_file("dup.data", with("7 2 9.0e-4", "1 2 9.0e-4"))),
             "dup.data:19: Atoms: atom id 1 appears twice");
  EXPECT_HAS(error_reading(write_file("style.data", with("Atoms # atomic", "Atoms # ellipsoid"))),
             "style.data:15: atom style 'ellipsoid' is not supported");
  EXPECT_HAS(error_reading(write_file("section.data", with("Velocities", "Velocitys"))),
             "section.data:22: expected a section name (Atoms, Velocities, Masses, ...), got 'Velocitys'");
  EXPECT_HAS(error_reading(write_file("tilt.data", with("0.0 2.0e-3 zlo zhi", "0.0 2.0e-3 zlo zhi\n0.1 0 0 xy xz yz"))),
             "tilt.data:9: a triclinic box");
  EXPECT_HAS(error_reading(write_file("vel.data", with("1 0.1 -0.2 0.3", "9 0.1 -0.2 0.3"))),
             "vel.data:25: Velocities: atom id 9 is not in the Atoms section");
  // Velocities: one line per atom, as LAMMPS reads them (an atom left out started at rest)
  EXPECT_HAS(error_reading(write_file("veltwice.data", with("3 0.0 0.0 0.0", "1 0.0 0.0 0.0"))),
             "veltwice.data:27: Velocities: atom id 1 appears twice (also line 25)");
  EXPECT_HAS(error_reading(write_file("velshort.data", with("3 0.0 0.0 0.0\n", ""))),
             "velshort.data:24: the Velocities section has 3 lines for the 4 atoms: atom id 3 (line 20) has "
             "none; expected one line 'id vx vy vz' per atom");
  // A general triclinic box (LAMMPS's avec/bvec/cvec header) is refused, not read as orthogonal.
  EXPECT_HAS(error_reading(write_file("general.data", with("0.0 2.0e-3 zlo zhi", "0.0 2.0e-3 zlo zhi\n1 0 0 avec"))),
             "general.data:9: a general triclinic box (header line '... avec') is not supported");
  EXPECT_HAS(error_reading(write_file("origin.data", with("0.0 2.0e-3 zlo zhi", "0.0 2.0e-3 zlo zhi\n0 0 0 abc origin"))),
             "origin.data:9: a general triclinic box (header line '... abc origin') is not supported");
  EXPECT_HAS(error_reading(write_file("missing.data", "x")), "missing.data:1");
  EXPECT_HAS(error_reading("/nonexistent/p.data"), "/nonexistent/p.data: cannot open the particle file");
  EXPECT_HAS(error_reading(write_file("p.txt", "1\n")), "p.txt: cannot tell the particle file format");
}

TEST(CsvAndXyz, ParseAndMalformed) {
  const ParticleFileData c = read_particle_file(write_file("a.csv", R"(# comment
y, X ,type,z,id
2e-4,1e-4,rock,3e-4,1

5e-4,4e-4,fluid,6e-4,2
)"));
  ASSERT_EQ(c.size(), 2u);
  EXPECT_DOUBLE_EQ(c.x[0], 1e-4);
  EXPECT_DOUBLE_EQ(c.y[0], 2e-4);
  EXPECT_DOUBLE_EQ(c.z[1], 6e-4);
  EXPECT_EQ(c.labels[c.type[0]], "rock");
  EXPECT_EQ(c.labels[c.type[1]], "fluid");
  EXPECT_EQ(c.line[1], 5u);
  EXPECT_FALSE(c.has_velocities());
  EXPECT_HAS(error_reading(write_file("h.csv", "a,b,c\n1,2,3\n")),
             "h.csv:1: expected a header naming the columns x, y, z");
  // CR-only line ends: one line, its CRs shown as ? and named.
  EXPECT_HAS(error_reading(write_file("cr.csv", "x,y,z\r1,2,3\r4,5,6\r")),
             "cr.csv:1: expected a header naming the columns x, y, z (and optionally type, vx, vy, vz), got "
             "'x,y,z?1,2,3?4,5,6' (carriage returns inside a line: a file with CR-only line ends?");
  EXPECT_HAS(error_reading(write_file("n.csv", "x,y,z\n1,2,3\n1,2\n")),
             "n.csv:3: expected 3 comma-separated values (as in the header), got 2");
  EXPECT_HAS(error_reading(write_file("v.csv", "x,y,z\n1,2,3\n1,2,e\n")),
             "v.csv:3: column 'z': expected a number, got 'e'");
  EXPECT_HAS(error_reading(write_file("vx.csv", "x,y,z,vx\n1,2,3,4\n")), "vx.csv:1: the header names some of vx, vy, vz");

  const ParticleFileData x = read_particle_file(write_file("a.xyz", "2\ncomment\nrock 1 2 3\nfluid 4 5 6 extra\n"));
  ASSERT_EQ(x.size(), 2u);
  EXPECT_DOUBLE_EQ(x.y[1], 5);
  EXPECT_EQ(x.labels[x.type[1]], "fluid");
  EXPECT_HAS(error_reading(write_file("short.xyz", "3\ncomment\nrock 1 2 3\n")),
             "short.xyz:3: the first line says 3 particles, but the file ends after 1");
  EXPECT_HAS(error_reading(write_file("count.xyz", "three\n")), "count.xyz:1: expected the number of particles");
  EXPECT_HAS(error_reading(write_file("col.xyz", "1\nc\nrock 1 2\n")), "col.xyz:3: expected 'label x y z', got 3 columns");
  // A count below the particle lines (they were dropped); a further frame is fine.
  EXPECT_HAS(error_reading(write_file("less.xyz", "1\nc\nrock 1 2 3\nrock 4 5 6\n")),
             "less.xyz:4: the first line says 1 particles, but another particle line follows");
  EXPECT_EQ(read_particle_file(write_file("frames.xyz", "1\nc\nrock 1 2 3\n1\nc\nrock 4 5 6\n")).size(), 1u);
  // Counts far beyond the file reserve no memory for them: the reading fails on the lines.
  EXPECT_HAS(error_reading(write_file("huge.xyz", "99999999999999\nc\nrock 1 2 3\n")),
             "the first line says 99999999999999 particles, but the file ends after 1");
}

TEST(ParticleFiles, WriteReadRoundTripIsExact) {
  CaseConfig cfg;
  cfg.lo = {-1e-3, -1e-3, -1e-3};
  cfg.hi = {1e-3, 1e-3, 1e-3};
  cfg.dx = 2e-4;
  cfg.materials = {{"rock", 0.0}, {"glass", 1e-6}};
  Particles p;
  // Awkward doubles: thirds, tiny and negative values must come back bit for bit.
  p.add(Kind::fluid, 1.0 / 3 * 1e-3, -2.0 / 7 * 1e-3, 1e-17, 0, 0.125, -1.0 / 3, 0);
  p.add(Kind::solid, -9.99e-4, 0.1e-3 + 0.2e-3, 5e-4, 1);
  p.add(Kind::solid, 0, 0, 0, 0);
  for (const std::string fmt_name : {"lammps", "csv", "xyz"}) {
    const std::string path = write_file("round." + fmt_name, "");
    write_particle_file(path, fmt_name, p, 0, p.n_local, cfg, "test");
    const ParticleFileData d = read_particle_file(path, fmt_name);
    ASSERT_EQ(d.size(), 3u) << fmt_name;
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(d.x[i], p.x[i]) << fmt_name;
      EXPECT_EQ(d.y[i], p.y[i]) << fmt_name;
      EXPECT_EQ(d.z[i], p.z[i]) << fmt_name;
      const std::string& name = d.names[d.type[i]].empty() ? d.labels[d.type[i]] : d.names[d.type[i]];
      EXPECT_EQ(name, i == 0 ? "fluid" : (i == 1 ? "glass" : "rock")) << fmt_name;
    }
    if (fmt_name != "xyz") {
      ASSERT_TRUE(d.has_velocities()) << fmt_name;
      EXPECT_EQ(d.vy[0], -1.0 / 3);
    }
  }
  // LAMMPS atom style sph: 'id type rho esph cv x y z' with rho0, 0, 1; read back alike.
  cfg.rho0 = 998.5;
  const std::string sph = write_file("round_sph.data", "");
  write_particle_file(sph, "lammps", p, 0, p.n_local, cfg, "test", "sph");
  {
    std::ifstream in(sph);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_HAS(text, "\nAtoms # sph\n\n1 1 998.5 0 1 ");
    EXPECT_HAS(text, "\n3 2 998.5 0 1 0 0 0\n");  // (type 2: material 0, rock)
  }
  const ParticleFileData d = read_particle_file(sph);
  ASSERT_EQ(d.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(d.x[i], p.x[i]);
    EXPECT_EQ(d.y[i], p.y[i]);
    EXPECT_EQ(d.z[i], p.z[i]);
    EXPECT_EQ(d.names[d.type[i]], i == 0 ? "fluid" : (i == 1 ? "glass" : "rock"));
  }
  ASSERT_TRUE(d.has_velocities());
  EXPECT_EQ(d.vy[0], -1.0 / 3);
  try {
    write_particle_file(write_file("bad_style.data", ""), "lammps", p, 0, p.n_local, cfg, "test", "full");
    ADD_FAILURE() << "no CaseError for atom style full";
  } catch (const CaseError& e) {
    EXPECT_HAS(std::string(e.what()), "unknown LAMMPS atom style 'full' (atomic, sph)");
  }
  // One body's range only.
  const std::string path = write_file("part.csv", "");
  write_particle_file(path, "csv", p, 1, 2, cfg, "one");
  EXPECT_EQ(read_particle_file(path).size(), 1u);
}

TEST(LammpsData, EightColumnsWithoutAStyleCommentHintAtTheStyle) {
  // An sph-style file (id type rho esph cv x y z) whose Atoms line names no style: read as
  // atomic with image flags, its x is no integer flag; the message says a style may be missing.
  const std::string e = error_reading(write_file("sph_nocomment.data", R"(no style comment

1 atoms
1 atom types
0 1e-3 xlo xhi
0 1e-3 ylo yhi
0 1e-3 zlo zhi

Atoms

1 1 1000 0 1 1e-4 1e-4 1e-4
)"));
  EXPECT_HAS(e, "sph_nocomment.data:11: Atoms: expected an integer image flag for x, got '1e-4'");
  EXPECT_HAS(e, "the Atoms line names no style, so its 8 columns are read as atomic with image flags");
  EXPECT_HAS(e, "'Atoms # sph'");
  // With a style comment the hint is not given.
  EXPECT_EQ(error_reading(write_file("img.data", case_test::replaced(kLammps, "2 2 5.0e-4 -1.0e-4 1.5e-3 0 0 0",
                                                                     "2 2 5.0e-4 -1.0e-4 1.5e-3 0 0 0.5")))
                .find("names no style"),
            std::string::npos);
}

TEST(LammpsData, TypeLabelsInTheAtomsAndMassesSections) {
  // As LAMMPS reads them: after an Atom Type Labels section, a type may be given by its label.
  const ParticleFileData d = read_particle_file(write_file("typelabels.data", R"(labels

3 atoms
2 atom types
0 1e-3 xlo xhi
0 1e-3 ylo yhi
0 1e-3 zlo zhi

Atom Type Labels

1 fluid
2 wall

Masses

wall 8e-9
1 8e-9

Atoms # atomic

1 fluid 1e-4 1e-4 1e-4
2 wall 3e-4 1e-4 1e-4
3 2 5e-4 1e-4 1e-4
)"));
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d.type[0], 0u);
  EXPECT_EQ(d.type[1], 1u);
  EXPECT_EQ(d.type[2], 1u);
  EXPECT_EQ(d.names[1], "wall");
  EXPECT_EQ(d.masses[1], 8e-9);
  // A label that is not defined is still an error, naming the labels there are.
  EXPECT_HAS(error_reading(write_file("badlabel.data", R"(labels

1 atoms
2 atom types
0 1e-3 xlo xhi
0 1e-3 ylo yhi
0 1e-3 zlo zhi

Atom Type Labels

1 fluid
2 wall

Atoms # atomic

1 rock 1e-4 1e-4 1e-4
)")),
             "badlabel.data:16: Atoms: expected an atom type from 1 to 2 (header line 4) or a label of the "
             "Atom Type Labels section (fluid, wall), got 'rock'");
}

TEST(CsvAndXyz, ByteOrderMarkAndQuotedFields) {
  // A UTF-8 byte order mark before the header (spreadsheets write it) is dropped.
  const ParticleFileData b = read_particle_file(write_file("bom.csv", "\xEF\xBB\xBFx,y,z\n1e-4,2e-4,3e-4\n"));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_DOUBLE_EQ(b.x[0], 1e-4);
  // RFC 4180: a quoted field may hold commas, and "" is a quote in it.
  const ParticleFileData q = read_particle_file(write_file("quoted.csv",
      "\"x\",\"y\",\"z\",\"type\",\"note\"\n"
      "1e-4,1e-4,1e-4,\"fluid, water\",\"a \"\"quoted\"\" note, with a comma\"\n"
      " \"2e-4\" , 2e-4 ,2e-4,rock,\n"));
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q.labels[q.type[0]], "fluid, water");
  EXPECT_EQ(q.labels[q.type[1]], "rock");
  EXPECT_DOUBLE_EQ(q.x[1], 2e-4);
  EXPECT_HAS(error_reading(write_file("open.csv", "x,y,z,type\n1,2,3,\"fluid\n")),
             "open.csv:2: column 4: the quote opened at character 7 is not closed on this line");
  EXPECT_HAS(error_reading(write_file("after.csv", "x,y,z,type\n1,2,3,\"fluid\"x\n")),
             "after.csv:2: column 4: expected ',' after the quoted value \"fluid\", got 'x'");
}

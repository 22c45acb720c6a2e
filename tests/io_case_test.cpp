// Case files: the shipped cases parse; every class of error names file, line and key;
// overrides apply; the JSON echo carries the resolved values.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "case_test_util.hpp"
#include "io/case_file.hpp"

using namespace pfsph;
namespace fs = std::filesystem;

namespace {

const std::string kBase = R"([case]
name = "t"

[domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 1.0e-3, 1.0e-3]

[particles]
dx = 5.0e-5
h = 1.71e-4

[fluid]
c = 4.5
gamma = 3.0
mu = 1.296e-3

[[material]]
name = "wall"

[time]
end = 0.01

[[body]]
name = "floor"
kind = "solid"
material = "wall"
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 2.5e-4, 1.0e-3]

[[body]]
name = "drop"
shape = "sphere"
center = [5.0e-4, 6.0e-4, 5.0e-4]
radius = 2.0e-4
)";

std::string write_case(const std::string& name, const std::string& text) {
  return case_test::write_case("io_case", name, text);
}
using case_test::line_of;
using case_test::replaced;

using case_test::error_of;

}  // namespace

TEST(CaseFile, BaseCaseParses) {
  CaseConfig c = load_case(write_case("base", kBase));
  EXPECT_EQ(c.name, "t");
  EXPECT_DOUBLE_EQ(c.dx, 5e-5);
  EXPECT_DOUBLE_EQ(c.h, 1.71e-4);
  EXPECT_DOUBLE_EQ(c.rho0, 1000.0);     // default
  EXPECT_DOUBLE_EQ(c.s_ff, 0.0);        // default
  EXPECT_FALSE(c.dt_fixed.has_value());  // dt = "auto" by default
  ASSERT_EQ(c.bodies.size(), 2u);
  EXPECT_EQ(c.bodies[0].material_index, 0);
  EXPECT_EQ(c.bodies[0].source_line, line_of(kBase, "[[body]]"));
  EXPECT_EQ(c.bodies[1].kind, "fluid");
  EXPECT_EQ(c.bodies[1].shape, "sphere");
  EXPECT_EQ(c.bodies[0].overlap, "error");
}

TEST(CaseFile, ShippedCasesParse) {
  const fs::path dir = fs::path(PFSPH_SOURCE_DIR) / "cases";
  for (const char* name : {"droplet-flat", "young-laplace", "contact-angle",
                           "rough-droplet-blocks", "bench-block"}) {
    SCOPED_TRACE(name);
    CaseConfig c = load_case((dir / (std::string(name) + ".toml")).string());
    EXPECT_EQ(c.name, name);
    EXPECT_FALSE(c.bodies.empty());
    nlohmann::json j = case_to_json(c);
    EXPECT_EQ(j["case"]["name"], name);
    EXPECT_EQ(j["body"].size(), c.bodies.size());
  }
  CaseConfig b = load_case((dir / "bench-block.toml").string());
  EXPECT_EQ(b.max_steps, 220u);
  ASSERT_TRUE(b.dt_fixed.has_value());
  EXPECT_DOUBLE_EQ(*b.dt_fixed, 2e-5);
  EXPECT_EQ(b.checkpoint_every, 0u);
  EXPECT_EQ(b.bodies[1].overlap, "skip");
  EXPECT_DOUBLE_EQ(b.bodies[1].hi.x, b.hi.x);  // walls default to the whole domain
  CaseConfig y = load_case((dir / "young-laplace.toml").string());
  EXPECT_DOUBLE_EQ(y.damping.until, 1.5e-3);
  EXPECT_DOUBLE_EQ(y.damping.rate, 1.0e4);
  EXPECT_DOUBLE_EQ(y.g.y, 0.0);
  CaseConfig r = load_case((dir / "rough-droplet-blocks.toml").string());
  EXPECT_EQ(r.bodies[0].surface.type, "blocks");
  EXPECT_DOUBLE_EQ(r.bodies[0].surface.thickness, 5 * r.dx);  // default filled in
}

TEST(CaseFile, SyntaxErrorGivesLineAndColumn) {
  std::string text = replaced(kBase, "c = 4.5", "c = 4.5 m/s");
  std::string path = write_case("syntax", text);
  std::string msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "c = 4.5 m/s")) + ":");
  EXPECT_HAS(msg, "TOML syntax error");
}

TEST(CaseFile, MissingFile) {
  EXPECT_HAS(error_of("/nonexistent/x.toml"), "/nonexistent/x.toml: cannot open");
}

TEST(CaseFile, UnknownKeySuggestsNearest) {
  std::string text = replaced(kBase, "gamma = 3.0", "gamma = 3.0\ncc = 3.0");
  std::string path = write_case("unknown_key", text);
  std::string msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "cc = 3.0")));
  EXPECT_HAS(msg, "unknown key 'fluid.cc'");
  EXPECT_HAS(msg, "did you mean 'fluid.c'");
}

TEST(CaseFile, UnknownTableAndBodyKey) {
  std::string text = replaced(kBase, "[fluid]", "[fluids]");
  std::string msg = error_of(write_case("unknown_table", text));
  EXPECT_HAS(msg, "unknown table 'fluids'");
  EXPECT_HAS(msg, "did you mean 'fluid'");

  text = replaced(kBase, "radius = 2.0e-4", "radius = 2.0e-4\nradiuss = 1.0");
  std::string path = write_case("unknown_body_key", text);
  msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "radiuss")));
  EXPECT_HAS(msg, "unknown key 'body.drop.radiuss'");
  EXPECT_HAS(msg, "did you mean 'body.drop.radius'");
  // A key of a body's [body.fracture] or [body.surface] table given in the body's own table
  // (named for the body's shape; a sphere's `type` is no slip for [body.surface]'s).
  msg = error_of(write_case("nested_body_key", replaced(replaced(kBase, "radius = 2.0e-4", "radius = 2.0e-4\naperture = 1e-3"), "shape = \"sphere\"", "shape = \"fracture\"")));
  EXPECT_HAS(msg, "unknown key 'body.drop.aperture' (did you mean 'body.drop.fracture.aperture'?)");
  msg = error_of(write_case("nested_surface", replaced(replaced(kBase, "radius = 2.0e-4", "radius = 2.0e-4\nzeta = 0.75"), "shape = \"sphere\"", "shape = \"surface\"")));
  EXPECT_HAS(msg, "(did you mean 'body.drop.surface.zeta'?)");
  msg = error_of(write_case("nested_sphere", replaced(kBase, "radius = 2.0e-4", "radius = 2.0e-4\ntype = \"fluid\"")));
  EXPECT_EQ(msg.find("surface.type"), std::string::npos) << msg;
}

TEST(CaseFile, WrongType) {
  std::string text = replaced(kBase, "c = 4.5", "c = \"fast\"");
  std::string path = write_case("wrong_type", text);
  std::string msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "c = \"fast\"")));
  EXPECT_HAS(msg, "key 'fluid.c': expected a positive number (speed of sound, m/s), got \"fast\"");

  text = replaced(kBase, "lo = [0.0, 0.0, 0.0]\nhi = [1.0e-3, 1.0e-3",
                  "lo = [0.0, 0.0]\nhi = [1.0e-3, 1.0e-3");
  msg = error_of(write_case("wrong_type_vec", text));
  EXPECT_HAS(msg, "key 'domain.lo': expected an array of 3 numbers");

  text = replaced(kBase, "end = 0.01", "end = 0.01\nmax_steps = 2.5");
  msg = error_of(write_case("wrong_type_int", text));
  EXPECT_HAS(msg, "key 'time.max_steps': expected a non-negative integer");
}

TEST(CaseFile, MissingRequiredKeyNamesTableLine) {
  std::string text = replaced(kBase, "c = 4.5\n", "");
  std::string path = write_case("missing", text);
  std::string msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "[fluid]")));
  EXPECT_HAS(msg, "key 'fluid.c': required");

  text = replaced(kBase, "radius = 2.0e-4\n", "");
  path = write_case("missing_radius", text);
  msg = error_of(path);
  EXPECT_HAS(msg, "key 'body.drop.radius': required");
  EXPECT_HAS(msg, path + ":");

  text = replaced(kBase, "name = \"drop\"\n", "");
  msg = error_of(write_case("missing_name", text));
  EXPECT_HAS(msg, "key 'body[2].name': required");
}

// One impossible value at a time: the message names file, the line of the value, the key.
struct BadValue {
  const char* from;
  const char* to;
  const char* key;
  const char* says;
};

class ImpossibleValue : public ::testing::TestWithParam<BadValue> {};

TEST_P(ImpossibleValue, NamesFileLineKey) {
  const BadValue& b = GetParam();
  std::string text = replaced(kBase, b.from, b.to);
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  std::string path = write_case(name, text);
  std::string msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, b.to)) + ":");
  EXPECT_HAS(msg, b.key);
  EXPECT_HAS(msg, b.says);
}

INSTANTIATE_TEST_SUITE_P(
    CaseFile, ImpossibleValue,
    ::testing::Values(
        BadValue{"dx = 5.0e-5", "dx = 0.0", "'particles.dx'", "expected a positive number"},
        BadValue{"dx = 5.0e-5", "dx = -1.0", "'particles.dx'", "got -1"},
        BadValue{"h = 1.71e-4", "h = 1.0e-5", "'particles.h'", "h > dx"},
        BadValue{"c = 4.5", "c = -1", "'fluid.c'",
                 "expected a positive number (speed of sound, m/s), got -1"},
        BadValue{"c = 4.5", "c = 0", "'fluid.c'", "positive"},
        BadValue{"mu = 1.296e-3", "mu = -1.0e-3", "'fluid.mu'", "non-negative"},
        BadValue{"gamma = 3.0", "gamma = 0.0", "'fluid.gamma'", "positive"},
        BadValue{"hi = [1.0e-3, 1.0e-3, 1.0e-3]", "hi = [1.0e-3, 0.0, 1.0e-3]", "'domain.hi'",
                 "hi > lo"},
        BadValue{"hi = [1.0e-3, 2.5e-4, 1.0e-3]", "hi = [1.0e-3, -2.5e-4, 1.0e-3]",
                 "'body.floor.hi'", "hi > lo"},
        BadValue{"material = \"wall\"", "material = \"wal\"", "'body.floor.material'",
                 "did you mean 'wall'"},
        BadValue{"shape = \"sphere\"", "shape = \"ball\"", "'body.drop.shape'",
                 "expected one of \"box\", \"sphere\", \"cylinder\", \"surface\""},
        BadValue{"end = 0.01", "end = 0.0", "'time.end'", "needed unless time.max_steps is set"},
        BadValue{"kind = \"solid\"", "kind = \"liquid\"", "'body.floor.kind'",
                 "expected one of \"fluid\", \"solid\""},
        // a period shorter than the search radius h (1 + skin) = 1.8e-4 m (images of images)
        BadValue{"hi = [1.0e-3, 1.0e-3, 1.0e-3]", "hi = [1.0e-3, 1.0e-3, 1.5e-4]\nperiodic = [false, false, true]",
                 "'domain.hi'", "shorter than the neighbour search radius"}));

// kBase with cohesion (s_ff > 0): without it a case is warned of (FluidWithoutCohesionIsWarnedOf).
const std::string kCohesive = replaced(kBase, "mu = 1.296e-3", "mu = 1.296e-3\ns_ff = 3.5e-6");

TEST(CaseFile, FluidWithoutCohesionIsWarnedOf) {
  const CaseConfig c = load_case(write_case("no_s_ff", kBase));
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_HAS(c.warnings[0], "fluid.s_ff is 0 (its default): the pairwise force is on but gives the water no cohesion");
  EXPECT_HAS(load_case(write_case("no_s_ff", kBase), {"fluid.s_ff=0"}).warnings.at(0), "fluid.s_ff is 0: ");
  EXPECT_TRUE(load_case(write_case("s_ff", kCohesive)).warnings.empty());
  EXPECT_EQ(load_case(write_case("no_s_ff", kBase), {"physics.pairwise_force=false"}).warnings.size(), 0u);
}

// A gravity in mm/s^2 ([0, -9810, 0]): |g| above 1000 m/s^2 (about 100 g) is warned of, naming
// gravity.g, also as a point of its schedule; a scaled gravity such as the droplet-sliding
// study's 10 g (98.1 m/s^2) is not.
TEST(CaseFile, GravityInMillimetresPerSecondSquaredIsWarnedOf) {
  const std::string path = write_case("gravity_units", kCohesive);
  EXPECT_TRUE(load_case(path).warnings.empty());
  EXPECT_TRUE(load_case(path, {"gravity.g=[0.0, -98.1, 0.0]"}).warnings.empty());
  const CaseConfig c = load_case(path, {"gravity.g=[0.0, -9810.0, 0.0]"});
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_HAS(c.warnings[0], "gravity.g: |g| = 9810 m/s^2 is above 1000 m/s^2");
  EXPECT_HAS(c.warnings[0], "mm/s^2");
  const CaseConfig s =
      load_case(path, {"gravity.g={ schedule = [[0.0, [0.0, -9.81, 0.0]], [1e-3, [0.0, -9810.0, 0.0]]] }"});
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_HAS(s.warnings[0], "gravity.g: |g| = 9810 m/s^2 (the largest point of its schedule)");
  EXPECT_TRUE(load_case(path, {"gravity.g={ schedule = [[0.0, [0.0, -9.81, 0.0]], [1e-3, [49.05, -84.96, 0.0]]] }"})
                  .warnings.empty());
}

// Keys a switched-off term does not use are legal (a --set turns a term off for a trial) but
// said: run and check print CaseConfig::warnings.
TEST(CaseFile, KeysWithoutEffectAreWarnedOf) {
  const std::string text = replaced(kBase, "mu = 1.296e-3", "mu = 1.296e-3\ns_ff = 3.5e-6");
  const std::string path = write_case("without_effect", text);
  EXPECT_TRUE(load_case(path).warnings.empty());
  const CaseConfig c = load_case(path, {"physics.pairwise_force=false", "physics.wall_treatment=false",
                                        "physics.wall_velocity=reflect"});
  ASSERT_EQ(c.warnings.size(), 2u);
  EXPECT_HAS(c.warnings[0], "physics.wall_velocity has no effect with physics.wall_treatment = false");
  EXPECT_HAS(c.warnings[1], "fluid.s_ff has no effect with physics.pairwise_force = false");
  // An s_sf far beyond s_ff (an angle typed for a force).
  const CaseConfig a = load_case(path, {"material.wall.s_sf=90"});
  ASSERT_EQ(a.warnings.size(), 1u);
  EXPECT_HAS(a.warnings[0], "material.wall.s_sf reaches 90 N, 2.57e+07 times fluid.s_ff (3.5e-06 N): far beyond "
                            "complete wetting");
  EXPECT_TRUE(load_case(path, {"material.wall.s_sf=1.2e-5"}).warnings.empty());
  // The Richards stage's settings in a case without a porous material.
  const CaseConfig r = load_case(path, {"physics.richards_every=4"});
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_HAS(r.warnings[0], "--set physics.richards_every=4: physics.richards_every has no effect without a "
                            "porous [[material]] (no Richards stage runs)");
}

// kBase with the given periodic axes and its floor a surface with these [body.surface] keys
// (a surface's lo.y, hi.y are not used: base is its mean plane).
std::string surface_floor_case(const std::string& periodic, const std::string& surface_keys) {
  const std::string text = replaced(kBase, "hi = [1.0e-3, 1.0e-3, 1.0e-3]",
                                    "hi = [1.0e-3, 1.0e-3, 1.0e-3]\nperiodic = " + periodic);
  return replaced(text, "hi = [1.0e-3, 2.5e-4, 1.0e-3]",
                  "hi = [1.0e-3, 2.5e-4, 1.0e-3]\nshape = \"surface\"\n[body.surface]\n" + surface_keys);
}

// Bars, blocks and sinusoids finer than the lattice, or bars not a whole number of dx, are
// built as another surface (whole sites): warned of, naming the key (they had passed silently).
TEST(CaseFile, PatternsTheLatticeCannotBuildAreWarnedOf) {
  auto warnings = [](const std::string& name, const std::string& keys) {
    std::string w;
    for (const auto& x : load_case(write_case(name, surface_floor_case("[false, false, false]", keys))).warnings)
      w += x + "\n";
    return w;
  };
  const std::string bars = "type = \"bars\"\nbase = 4.0e-4\n";  // (dx = 5e-5 m)
  // (kBase's own warning, fluid.s_ff at its default 0, aside)
  EXPECT_EQ(warnings("bars_whole", bars + "H = 1.0e-4\nl = 1.0e-4\nd = 1.5e-4").find("surface."), std::string::npos);
  EXPECT_HAS(warnings("bars_low", bars + "H = 2.0e-5\nl = 1.0e-4\nd = 1.5e-4"),
             "key 'body.floor.surface.H': the bar/block height H = 2e-05 m is 0.4 dx, below particles.dx = 5e-05 m: "
             "the lattice cannot resolve it");
  EXPECT_HAS(warnings("bars_uneven", bars + "H = 1.0e-4\nl = 7.0e-5\nd = 1.5e-4"),
             "key 'body.floor.surface.l': the bar/block width l = 7e-05 m is 1.4 dx, not a whole number of "
             "particles.dx = 5e-05 m: the lattice builds it 1 or 2 sites wide");
  EXPECT_HAS(warnings("bars_uneven", bars + "H = 1.0e-4\nl = 7.0e-5\nd = 1.5e-4"), "unevenly along the surface");
  // (a whole period l + d = 4 dx: every bar alike, not "unevenly")
  const std::string alike = warnings("bars_alike", bars + "H = 1.0e-4\nl = 7.5e-5\nd = 1.25e-4");
  EXPECT_HAS(alike, "key 'body.floor.surface.l': the bar/block width l = 7.5e-05 m is 1.5 dx");
  EXPECT_EQ(alike.find("unevenly"), std::string::npos) << alike;
  const std::string sine = "type = \"sinusoidal\"\nbase = 4.0e-4\n";
  EXPECT_EQ(warnings("sine_ok", sine + "A = 1.0e-4\nT = 2.5e-4").find("surface."), std::string::npos);
  EXPECT_HAS(warnings("sine_fine", sine + "A = 1.0e-4\nT = 3.0e-5"), "key 'body.floor.surface.T': the period T = 3e-05 m "
                                                                      "is 0.6 dx, below 2 particles.dx");
  EXPECT_HAS(warnings("sine_flat", sine + "A = 2.0e-5\nT = 2.5e-4"), "key 'body.floor.surface.A': the magnitude A = 2e-05 m");
}

// Bars or blocks wider, or gaps longer, than the surface's own extent (1 mm along x and z
// here): no gap, or one bar and no pattern; warned of, naming the key and the lengths (they
// had passed silently).
TEST(CaseFile, BarsOrGapsBeyondTheSurfaceAreWarnedOf) {
  auto warnings = [](const std::string& name, const std::string& keys) {
    std::string w;
    for (const auto& x : load_case(write_case(name, surface_floor_case("[false, false, false]", keys))).warnings)
      w += x + "\n";
    return w;
  };
  const std::string bars = "type = \"bars\"\nbase = 4.0e-4\nH = 1.0e-4\n";  // (bars along z: the pattern along x)
  EXPECT_EQ(warnings("bars_fit", bars + "l = 1.0e-4\nd = 1.5e-4").find("extent"), std::string::npos);
  EXPECT_HAS(warnings("bars_wide", bars + "l = 1.5e-3\nd = 1.5e-4"),
             "key 'body.floor.surface.l': the bar width l = 0.0015 m is at least the surface's extent along x "
             "(0.001 m, hi.x - lo.x): the surface has no gap along x (one bar top across it: a flat surface at base)");
  EXPECT_HAS(warnings("bars_gap", bars + "l = 1.0e-4\nd = 1.0e-3"),
             "key 'body.floor.surface.d': the gap d = 0.001 m is at least the surface's extent along x (0.001 m, "
             "hi.x - lo.x): the surface holds one bar (l = 0.0001 m, at lo.x) and a gap of 0.0009 m to its edge, no "
             "second bar");
  // (bars along x vary along z; the surface's extent along z is 1 mm too)
  EXPECT_HAS(warnings("bars_x", bars + "bars_along = \"x\"\nl = 2.0e-3\nd = 1.0e-4"),
             "the bar width l = 0.002 m is at least the surface's extent along z (0.001 m, hi.z - lo.z)");
  const std::string blocks = "type = \"blocks\"\nbase = 4.0e-4\nH = 1.0e-4\n";
  const std::string wide = warnings("blocks_wide", blocks + "l = 1.0e-3\nd = 1.0e-4");
  EXPECT_HAS(wide, "the block width l = 0.001 m is at least the surface's extent along x");
  EXPECT_HAS(wide, "the block width l = 0.001 m is at least the surface's extent along z");
  EXPECT_EQ(warnings("blocks_fit", blocks + "l = 1.0e-4\nd = 1.0e-4").find("extent"), std::string::npos);
}

// A fluid sphere within one kernel support is no droplet (8 particles at radius 6e-5 m): warned.
TEST(CaseFile, AFluidSphereSmallerThanTheKernelIsWarnedOf) {
  const std::string path = write_case("tiny_drop", kBase);
  auto warned = [&](const std::string& r) {
    for (const auto& w : load_case(path, {"body.drop.radius=" + r}).warnings)
      if (w.find("a fluid sphere of radius") != std::string::npos) return w;
    return std::string();
  };
  EXPECT_HAS(warned("6e-5"), "key 'body.drop.radius': a fluid sphere of radius 6e-05 m, less than the kernel support h");
  // (a radius typed in the wrong unit, far below dx: one particle on a lattice site, warned too)
  EXPECT_HAS(warned("1e-6"), "a fluid sphere of radius 1e-06 m, less than the kernel support h");
  EXPECT_EQ(warned("2e-4"), "");
}

// An inclined surface across a whole periodic x would meet itself at the seam: refused at
// its inclination_deg; shorter than the period it may tilt.
TEST(CaseFile, InclinedSurfaceAcrossAPeriodicAxisIsRefused) {
  const std::string text = surface_floor_case("[true, false, false]", "base = 5.5e-4\ninclination_deg = 10.0");
  const std::string msg = error_of(write_case("inclined_periodic", text));
  EXPECT_HAS(msg, fmt::format(":{}: key 'body.floor.surface.inclination_deg'", line_of(text, "inclination_deg")));
  EXPECT_HAS(msg, "a cliff at the seam");
  const std::string shorter = replaced(text, "hi = [1.0e-3, 2.5e-4, 1.0e-3]", "hi = [6.0e-4, 2.5e-4, 1.0e-3]");
  EXPECT_NO_THROW(load_case(write_case("inclined_short", shorter)));
}

// A self-affine surface longer than its periodic axis would fold onto itself: refused.
TEST(CaseFile, SelfAffineSurfaceWithinThePeriod) {
  std::string text = surface_floor_case("[true, false, true]",
                                        "type = \"self-affine\"\nbase = 4.0e-4\nzeta = 0.5\ndelta = 5.0e-5\nseed = 1");
  text = replaced(text, "center = [5.0e-4, 6.0e-4, 5.0e-4]", "center = [5.0e-4, 7.5e-4, 5.0e-4]");
  EXPECT_NO_THROW(load_case(write_case("self_affine_period", text)));
  // one height node (1 x 1): a zero-mean field of one value is flat
  const std::string one_node = replaced(replaced(text, "hi = [1.0e-3, 2.5e-4, 1.0e-3]", "hi = [5.0e-5, 2.5e-4, 5.0e-5]"),
                                        "periodic = [true, false, true]", "periodic = [false, false, false]");
  EXPECT_HAS(error_of(write_case("self_affine_one_node", one_node)), "a self-affine surface of one height node has no relief");
  const std::string longer = replaced(text, "hi = [1.0e-3, 2.5e-4, 1.0e-3]", "hi = [2.0e-3, 2.5e-4, 1.0e-3]");
  const std::string msg = error_of(write_case("self_affine_folded", longer));
  EXPECT_HAS(msg, "key 'body.floor.hi'");
  EXPECT_HAS(msg, "axis x is periodic with period 0.001 m, and the self-affine surface spans");
}

// Bars, blocks and sinusoids spanning a periodic axis their pattern varies along must repeat
// a whole number of times in the period, or the pattern breaks at the seam: refused at the
// key that sets the repeat, with what would fit. Along an axis the pattern does not vary on,
// or on a surface shorter than the period, the seam is harmless.
TEST(CaseFile, PatternedSurfaceFitsItsPeriodicAxis) {
  const std::string bars = "type = \"bars\"\nbase = 4.0e-4\nH = 1.0e-4\nl = 1.0e-4\n";
  // 4 patterns of l + d = 2.5e-4 m in the 1 mm period of x
  EXPECT_NO_THROW(load_case(write_case("bars_fit", surface_floor_case("[true, false, true]", bars + "d = 1.5e-4"))));
  // 3.33 patterns: refused at surface.d
  const std::string text = surface_floor_case("[true, false, true]", bars + "d = 2.0e-4");
  std::string msg = error_of(write_case("bars_seam", text));
  EXPECT_HAS(msg, fmt::format(":{}: key 'body.floor.surface.d'", line_of(text, "d = 2.0e-4")));
  EXPECT_HAS(msg, "the bars surface repeats every l + d = 0.0003 m along x, which is periodic with period 0.001 m");
  EXPECT_HAS(msg, "3.33333 patterns, so the pattern breaks at the seam");
  EXPECT_HAS(msg, "l + d = 0.000333333 m (3 patterns, d = 0.000233333 m) or l + d = 0.00025 m (4 patterns, d = 0.00015 m)");
  // the same bars along x vary along z only: a closed z has no seam; a periodic z has one
  EXPECT_NO_THROW(load_case(write_case("bars_along_x", surface_floor_case("[true, false, false]",
                                                                          bars + "d = 2.0e-4\nbars_along = \"x\""))));
  EXPECT_HAS(error_of(write_case("bars_along_x_z", surface_floor_case("[false, false, true]",
                                                                      bars + "d = 2.0e-4\nbars_along = \"x\""))),
             "along z, which is periodic");
  // a closed x, or a surface ending a dx or more before the seam
  EXPECT_NO_THROW(load_case(write_case("bars_closed", surface_floor_case("[false, false, true]", bars + "d = 2.0e-4"))));
  EXPECT_NO_THROW(load_case(write_case(
      "bars_short", replaced(text, "hi = [1.0e-3, 2.5e-4, 1.0e-3]", "hi = [9.5e-4, 2.5e-4, 1.0e-3]"))));
  // a sinusoid of 3 periods fits; of 2.5 it kinks (refused at surface.T); blocks on z too
  const std::string sine = "type = \"sinusoidal\"\nbase = 4.0e-4\nA = 5.0e-5\n";
  EXPECT_NO_THROW(load_case(write_case("sine_fit", surface_floor_case("[true, false, true]", sine + "T = 3.33333333333333e-4"))));
  msg = error_of(write_case("sine_seam", surface_floor_case("[true, false, true]", sine + "T = 4.0e-4")));
  EXPECT_HAS(msg, "key 'body.floor.surface.T'");
  EXPECT_HAS(msg, "a kink in the sinusoid");
  EXPECT_HAS(msg, "T = 0.0005 m (2 periods) or T = 0.000333333 m (3 periods)");
  const std::string blocks = "type = \"blocks\"\nbase = 4.0e-4\nH = 1.0e-4\nl = 1.0e-4\nd = 2.0e-4";
  EXPECT_HAS(error_of(write_case("blocks_z", surface_floor_case("[false, false, true]", blocks))),
             "the blocks surface repeats every l + d = 0.0003 m along z");
}

// A surface's default depth is 5 dx, or h in whole layers when the kernel reaches deeper;
// one given thinner than h is warned of (water on it would see too few solid particles).
TEST(CaseFile, SurfaceThicknessCoversTheKernelSupport) {
  const std::string text = surface_floor_case("[true, false, true]", "base = 4.0e-4");
  EXPECT_DOUBLE_EQ(load_case(write_case("thick_default", text)).bodies.at(0).surface.thickness, 5 * 5e-5);
  // h = 6.4 dx: 7 layers
  const CaseConfig wide = load_case(write_case("thick_wide_h", replaced(text, "h = 1.71e-4", "h = 3.2e-4")));
  EXPECT_NEAR(wide.bodies.at(0).surface.thickness, 7 * 5e-5, 1e-15);
  auto thin_warnings = [](const CaseConfig& k) {
    std::vector<std::string> w;
    for (const auto& m : k.warnings)
      if (m.find("thinner than the kernel support") != std::string::npos) w.push_back(m);
    return w;
  };
  EXPECT_TRUE(thin_warnings(wide).empty());
  const std::string thin = replaced(text, "base = 4.0e-4", "base = 4.0e-4\nthickness = 1.0e-4");
  const auto w = thin_warnings(load_case(write_case("thick_thin", thin)));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_HAS(w[0], fmt::format(":{}: key 'body.floor.surface.thickness': a surface 0.0001 m deep is "
                                        "thinner than the kernel support h = 0.000171 m",
                                        line_of(thin, "thickness = 1.0e-4")));
}

TEST(CaseFile, DuplicateNameAndForeignKeys) {
  std::string text = replaced(kBase, "name = \"drop\"", "name = \"floor\"");
  std::string path = write_case("duplicate", text);
  std::string msg = error_of(path);
  const int second = line_of(text, "shape = \"sphere\"") - 1;
  EXPECT_HAS(msg, path + ":" + std::to_string(second) + ": key 'body[2].name'");
  EXPECT_HAS(msg, "already named \"floor\"");

  text = replaced(kBase, "material = \"wall\"", "material = \"wall\"\nvelocity = [0.0, 1.0, 0.0]");
  path = write_case("solid_velocity", text);
  msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "velocity")) + ": key 'body.floor.velocity'");
  EXPECT_HAS(msg, "only used with kind = \"fluid\"");

  text = replaced(kBase, "radius = 2.0e-4", "radius = 2.0e-4\nlo = [0.0, 0.0, 0.0]");
  msg = error_of(write_case("sphere_lo", text));
  EXPECT_HAS(msg, "key 'body.drop.lo': only used with shape = \"box\", \"surface\"");
}

TEST(CaseFile, CylinderBody) {
  std::string text = replaced(kBase, "shape = \"sphere\"", "shape = \"cylinder\"");
  text = replaced(text, "radius = 2.0e-4", "radius = 2.0e-4\nlength = 1.0e-4\naxis = \"z\"");
  CaseConfig c = load_case(write_case("cylinder", text));
  ASSERT_EQ(c.bodies.size(), 2u);
  EXPECT_EQ(c.bodies[1].shape, "cylinder");
  EXPECT_EQ(c.bodies[1].axis, 2);
  EXPECT_DOUBLE_EQ(c.bodies[1].length, 1.0e-4);
  EXPECT_DOUBLE_EQ(c.bodies[1].radius, 2.0e-4);
  // The axis defaults to y; a length is required; an unknown axis is named.
  CaseConfig d = load_case(write_case("cylinder_y", replaced(text, "axis = \"z\"", "")));
  EXPECT_EQ(d.bodies[1].axis, 1);
  std::string msg = error_of(write_case("cylinder_nolength", replaced(text, "length = 1.0e-4", "")));
  EXPECT_HAS(msg, "key 'body.drop.length'");
  msg = error_of(write_case("cylinder_axis", replaced(text, "axis = \"z\"", "axis = \"w\"")));
  EXPECT_HAS(msg, "key 'body.drop.axis'");
  EXPECT_HAS(msg, "expected one of \"x\", \"y\", \"z\"");
  // A sphere has no length.
  msg = error_of(write_case("sphere_length", replaced(kBase, "radius = 2.0e-4", "radius = 2.0e-4\nlength = 1.0e-4")));
  EXPECT_HAS(msg, "key 'body.drop.length': only used with shape = \"cylinder\"");
}

TEST(CaseFile, BodyOutsideClosedDomain) {
  std::string text = replaced(kBase, "radius = 2.0e-4", "radius = 6.0e-4");
  std::string path = write_case("outside", text);
  std::string msg = error_of(path);
  // The body is named, at the line of its [[body]] header.
  const int header = line_of(text, "name = \"drop\"") - 1;
  EXPECT_HAS(msg, path + ":" + std::to_string(header) + ":");
  EXPECT_HAS(msg, "body 'drop'");
  EXPECT_HAS(msg, "outside the non-periodic domain");
  // Periodic in x and z (both multiples of dx): only y is still closed, and y is inside.
  text = replaced(text, "hi = [1.0e-3, 1.0e-3, 1.0e-3]",
                  "hi = [1.0e-3, 1.0e-3, 1.0e-3]\nperiodic = [true, false, true]");
  text = replaced(text, "center = [5.0e-4, 6.0e-4, 5.0e-4]", "center = [5.0e-4, 3.5e-4, 5.0e-4]");
  text = replaced(text, "radius = 6.0e-4", "radius = 6.0e-4 # still out in y");
  msg = error_of(write_case("outside_y", text));
  EXPECT_HAS(msg, "along y");
}

TEST(CaseFile, PeriodicAxisNeedsWholeNumberOfSpacings) {
  std::string text = replaced(kBase, "hi = [1.0e-3, 1.0e-3, 1.0e-3]",
                              "hi = [1.01e-3, 1.0e-3, 1.0e-3]\nperiodic = [true, false, false]");
  std::string msg = error_of(write_case("periodic_dx", text));
  EXPECT_HAS(msg, "key 'domain.hi'");
  EXPECT_HAS(msg, "multiple of particles.dx");
}

TEST(CaseFile, HFactor) {
  std::string text = replaced(kBase, "h = 1.71e-4", "h_factor = 3.42");
  CaseConfig c = load_case(write_case("h_factor", text));
  EXPECT_NEAR(c.h, 3.42 * 5e-5, 1e-15);
  text = replaced(kBase, "h = 1.71e-4", "h = 1.71e-4\nh_factor = 3.42");
  EXPECT_HAS(error_of(write_case("h_both", text)), "either h or h_factor");
  // Made a conflict by a --set: the message points at the --set, not at the file's line.
  const std::string set_h = error_of(write_case("h_factor", replaced(kBase, "h = 1.71e-4", "h_factor = 3.42")),
                                     {"particles.h=1e-4"});
  EXPECT_HAS(set_h, "--set particles.h=1e-4");
  EXPECT_HAS(set_h, "either h or h_factor");
  // Neither: the message names both ways.
  EXPECT_HAS(error_of(write_case("h_none", replaced(kBase, "h = 1.71e-4", ""))), "or h_factor");
}

const std::string kSurfaceBody = R"(
[[body]]
name = "rough"
kind = "solid"
shape = "surface"
material = "wall"
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 1.0e-3, 1.0e-3]
[body.surface]
type = "blocks"
base = 5.0e-4
H = 1.0e-4
l = 1.5e-4
d = 2.0e-4
)";

TEST(CaseFile, SurfaceKeys) {
  std::string base = replaced(kBase, "center = [5.0e-4, 6.0e-4, 5.0e-4]",
                              "center = [5.0e-4, 7.5e-4, 5.0e-4]") +
                     kSurfaceBody;
  base = replaced(base, "hi = [1.0e-3, 2.5e-4, 1.0e-3]", "hi = [1.0e-3, 1.0e-4, 1.0e-3]");
  CaseConfig c = load_case(write_case("surface_ok", base));
  ASSERT_EQ(c.bodies.size(), 3u);
  EXPECT_EQ(c.bodies[2].surface.type, "blocks");
  EXPECT_DOUBLE_EQ(c.bodies[2].surface.thickness, 5 * 5e-5);

  std::string text = replaced(base, "type = \"blocks\"", "type = \"wavy\"");
  std::string path = write_case("surface_type", text);
  std::string msg = error_of(path);
  EXPECT_HAS(msg, path + ":" + std::to_string(line_of(text, "type = \"wavy\"")));
  EXPECT_HAS(msg, "key 'body.rough.surface.type': expected one of");

  text = replaced(base, "H = 1.0e-4\n", "");
  path = write_case("surface_missing_H", text);
  msg = error_of(path);
  EXPECT_HAS(msg, "key 'body.rough.surface.H': required");
  const std::string where = path + ":" + std::to_string(line_of(text, "[body.surface]"));
  EXPECT_HAS(msg, where);

  text = replaced(base, "d = 2.0e-4", "d = 2.0e-4\nA = 1.0e-4");
  msg = error_of(write_case("surface_foreign", text));
  EXPECT_HAS(msg, "key 'body.rough.surface.A': only used with type = \"sinusoidal\"");

  text = replaced(base, "d = 2.0e-4", "d = 2.0e-4\nHH = 1.0e-4");
  msg = error_of(write_case("surface_unknown", text));
  EXPECT_HAS(msg, "unknown key 'body.rough.surface.HH'");
  EXPECT_HAS(msg, "did you mean 'body.rough.surface.H'");

  text = replaced(base, "shape = \"sphere\"", "shape = \"sphere\"\n[body.surface]\ntype = \"flat\"");
  msg = error_of(write_case("surface_on_sphere", text));
  EXPECT_HAS(msg, "key 'body.drop.surface': only used with shape = \"surface\"");
}

TEST(CaseFile, Overrides) {
  std::string path = write_case("overrides", kBase);
  CaseConfig c = load_case(path, {"fluid.c=3.0", "time.end=0.02",
                                  "domain.periodic=[true,false,true]", "body.drop.radius=1.5e-4",
                                  "material.wall.s_sf=1e-6", "case.name=renamed", "time.dt=1e-6",
                                  "run.damping.until = 1e-3", "particles.rho0=998"});
  EXPECT_DOUBLE_EQ(c.c, 3.0);
  EXPECT_DOUBLE_EQ(c.t_end, 0.02);
  EXPECT_TRUE(c.periodic[0]);
  EXPECT_FALSE(c.periodic[1]);
  EXPECT_TRUE(c.periodic[2]);
  EXPECT_DOUBLE_EQ(c.bodies[1].radius, 1.5e-4);
  EXPECT_DOUBLE_EQ(c.materials[0].s_sf, 1e-6);
  EXPECT_EQ(c.name, "renamed");
  ASSERT_TRUE(c.dt_fixed.has_value());
  EXPECT_DOUBLE_EQ(*c.dt_fixed, 1e-6);
  EXPECT_DOUBLE_EQ(c.damping.until, 1e-3);
  EXPECT_DOUBLE_EQ(c.rho0, 998.0);  // integer accepted as a number
  EXPECT_FALSE(load_case(path, {"time.dt=auto"}).dt_fixed.has_value());  // bare word
  EXPECT_FALSE(load_case(path, {"time.dt=\"auto\""}).dt_fixed.has_value());
}

TEST(CaseFile, OverrideErrorsNameTheOverride) {
  std::string path = write_case("override_errors", kBase);
  std::string msg = error_of(path, {"fluid.cc=3"});
  EXPECT_HAS(msg, path + ": --set fluid.cc=3");
  EXPECT_HAS(msg, "unknown key 'fluid.cc'");
  EXPECT_HAS(msg, "did you mean 'fluid.c'");

  msg = error_of(path, {"fluid.c=-1"});
  EXPECT_HAS(msg, path + ": --set fluid.c=-1: key 'fluid.c': expected a positive number");

  msg = error_of(path, {"fluidz.c=1"});
  EXPECT_HAS(msg, "--set fluidz.c=1");
  EXPECT_HAS(msg, "unknown table 'fluidz'");

  msg = error_of(path, {"body.nosuch.radius=1e-4"});
  EXPECT_HAS(msg, "--set body.nosuch.radius=1e-4");
  EXPECT_HAS(msg, "no [[body]] named 'nosuch'");
  EXPECT_HAS(msg, "\"floor\", \"drop\"");

  EXPECT_HAS(error_of(path, {"fluid.c"}), "expected key=value");
  EXPECT_HAS(error_of(path, {"fluid.c=[1,"}), "not a TOML value");
  EXPECT_HAS(error_of(path, {"fluid.c.x=1"}), "'c' is not a table");
  EXPECT_HAS(error_of(path, {"body.drop.surface.type=flat"}),
             "key 'body.drop.surface': only used with shape = \"surface\"");
}

TEST(CaseFile, JsonEchoesResolvedValues) {
  CaseConfig c = load_case(write_case("json", kBase), {"time.dt=2e-6"});
  nlohmann::json j = case_to_json(c);
  EXPECT_DOUBLE_EQ(j["fluid"]["c"].get<double>(), 4.5);
  EXPECT_DOUBLE_EQ(j["fluid"]["mu"].get<double>(), 1.296e-3);
  EXPECT_DOUBLE_EQ(j["time"]["dt"].get<double>(), 2e-6);
  EXPECT_EQ(j["domain"]["periodic"], nlohmann::json::array({false, false, false}));
  EXPECT_EQ(j["material"][0]["name"], "wall");
  EXPECT_EQ(j["body"][0]["material"], "wall");
  EXPECT_DOUBLE_EQ(j["body"][1]["radius"].get<double>(), 2e-4);
  EXPECT_EQ(j["run"]["damping"]["rate"], 0.0);
  EXPECT_EQ(j["output"]["series_every"], 50);
  EXPECT_EQ(case_to_json(load_case(write_case("json2", kBase)))["time"]["dt"], "auto");
}

// physics.wall_velocity: the spec's rule by default, the other two by name, anything else an
// error naming the key and the choices; the JSON echo carries the rule.
TEST(CaseFile, WallVelocityRule) {
  const std::string path = write_case("wall_velocity", kBase);
  const CaseConfig d = load_case(path);
  EXPECT_EQ(d.wall_velocity, WallVelocity::invert);
  EXPECT_EQ(case_to_json(d)["physics"]["wall_velocity"], "invert");
  const CaseConfig r = load_case(path, {"physics.wall_velocity=\"reflect\""});
  EXPECT_EQ(r.wall_velocity, WallVelocity::reflect);
  EXPECT_EQ(case_to_json(r)["physics"]["wall_velocity"], "reflect");
  EXPECT_EQ(load_case(path, {"physics.wall_velocity=approaching"}).wall_velocity,
            WallVelocity::approaching);
  const std::string msg = error_of(path, {"physics.wall_velocity=\"mirror\""});
  EXPECT_HAS(msg, "'physics.wall_velocity'");
  EXPECT_HAS(msg, "\"invert\", \"approaching\", \"reflect\"");
}

// run.decomposition_axis: the longest axis by default, or the one named; anything else an
// error naming the key and the choices; the JSON echo carries it.
TEST(CaseFile, DecompositionAxis) {
  const std::string path = write_case("decomposition_axis", kBase);
  const CaseConfig d = load_case(path);
  EXPECT_EQ(d.decomposition_axis, -1);
  EXPECT_EQ(case_to_json(d)["run"]["decomposition_axis"], "longest");
  const CaseConfig z = load_case(path, {"run.decomposition_axis=z"});
  EXPECT_EQ(z.decomposition_axis, 2);
  EXPECT_EQ(case_to_json(z)["run"]["decomposition_axis"], "z");
  EXPECT_EQ(load_case(path, {"run.decomposition_axis=\"x\""}).decomposition_axis, 0);
  const std::string msg = error_of(path, {"run.decomposition_axis=w"});
  EXPECT_HAS(msg, "'run.decomposition_axis'");
  EXPECT_HAS(msg, "\"longest\", \"x\", \"y\", \"z\"");
}

TEST(CaseFile, SkinAutoAndBounds) {
  const std::string path = write_case("skin_auto", kBase);
  const CaseConfig d = load_case(path);
  EXPECT_FALSE(d.skin_auto);
  EXPECT_EQ(d.skin, 0.05);
  const CaseConfig a = load_case(path, {"run.skin=auto"});
  EXPECT_TRUE(a.skin_auto);
  EXPECT_EQ(a.skin, 0.05);  // the least it uses
  EXPECT_EQ(case_to_json(a)["run"]["skin"], "auto");
  EXPECT_EQ(load_case(path, {"run.skin=0.3"}).skin, 0.3);
  const std::string wrong = error_of(path, {"run.skin=\"fast\""});
  EXPECT_HAS(wrong, "'run.skin'");
  EXPECT_HAS(wrong, "\"auto\"");
  // A skin of several h: refused (it buys nothing and costs the float positions' precision).
  EXPECT_HAS(error_of(path, {"run.skin=1e6"}), "from 0 to 1");
}

// Keys of a porous body's water on a fluid body are errors, as on an impermeable solid.
TEST(CaseFile, WaterKeysOnAFluidBodyAreRefused) {
  const std::string path = write_case("fluid_water_keys", kBase);
  for (const char* key : {"psi=-1.0", "theta=0.2", "fixed_head=true", "psi_gradient=[0,1,0]"}) {
    const std::string msg = error_of(path, {std::string("body.drop.") + key});
    EXPECT_HAS(msg, "only used with kind = \"solid\"") << key;
  }
}

TEST(CaseFile, WallPenetrationRule) {
  const std::string path = write_case("wall_penetration", kBase);
  EXPECT_EQ(load_case(path).wall_penetration, WallPenetration::proximity_ratio);
  const CaseConfig s = load_case(path, {"physics.wall_penetration=solid_density"});
  EXPECT_EQ(s.wall_penetration, WallPenetration::solid_density);
  EXPECT_EQ(case_to_json(s)["physics"]["wall_penetration"], "solid_density");
  EXPECT_HAS(error_of(path, {"physics.wall_penetration=\"depth\""}),
             "\"proximity_ratio\", \"solid_density\"");
}

// Finite but implausible values (the plausibility report): each is refused with its key and
// range, or warned about.
TEST(CaseFile, KernelRadiusMustReachTheNeighbours) {
  // h = dx: the kernel vanishes at the nearest neighbours, nothing interacts
  std::string e = error_of(write_case("h_dx", kBase), {"particles.h=5e-5"});
  EXPECT_HAS(e, "key 'particles.h'");
  EXPECT_HAS(e, "expected h > dx");
  e = error_of(write_case("hf_1", replaced(kBase, "h = 1.71e-4", "h_factor = 1.0")));
  EXPECT_HAS(e, "key 'particles.h_factor'");
  EXPECT_HAS(e, "expected h_factor > 1");
  // 1.2 dx loads, with a warning that names the neighbours a particle has
  const CaseConfig c = load_case(write_case("h_small", kCohesive), {"particles.h=6e-5"});
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_HAS(c.warnings[0], "particles.h gives h = 1.2 dx");
  EXPECT_HAS(c.warnings[0], "only 6 neighbours");
  EXPECT_TRUE(load_case(write_case("h_ok", kCohesive)).warnings.empty());
  // dx made 10 times finer with h kept (34.2 dx): ~1.7e5 neighbours, a step ~1000 times the cost
  const CaseConfig fine = load_case(write_case("h_large", kCohesive), {"particles.dx=5e-6"});
  ASSERT_EQ(fine.warnings.size(), 1u);
  EXPECT_HAS(fine.warnings[0], "particles.h gives h = 34.2 dx: a particle has about 1.68e+05 neighbours");
  EXPECT_HAS(fine.warnings[0], "1000 times as many as at h = 3.42 dx");
  EXPECT_HAS(fine.warnings[0], "did particles.dx change without particles.h?");
  // up to 6 dx without it; h_factor is named where it gave h
  // (the drop, radius 2e-4 m, made larger than these h: a sphere within h is warned of too)
  EXPECT_TRUE(load_case(write_case("h_6", kCohesive), {"particles.h=3e-4", "body.drop.radius=4e-4"}).warnings.empty());
  const CaseConfig f7 = load_case(write_case("hf_7", replaced(kCohesive, "h = 1.71e-4", "h_factor = 7")),
                                  {"body.drop.radius=4e-4"});
  ASSERT_EQ(f7.warnings.size(), 1u);
  EXPECT_HAS(f7.warnings[0], "particles.h_factor gives h = 7 dx");
  EXPECT_HAS(f7.warnings[0], "8.6 times as many");
  EXPECT_EQ(f7.warnings[0].find("did particles.dx change"), std::string::npos);  // (h_factor follows dx)
}

TEST(CaseFile, TimeStepSafetyAtMostOne) {
  EXPECT_DOUBLE_EQ(load_case(write_case("safety", kBase), {"time.dt_safety=1"}).dt_safety, 1.0);
  const std::string e = error_of(write_case("safety", kBase), {"time.dt_safety=1e300"});
  EXPECT_HAS(e, "--set time.dt_safety=1e300: key 'time.dt_safety'");
  EXPECT_HAS(e, "expected a factor in (0, 1]");
}

TEST(CaseFile, FixedTimeStepAboveTheLimitsWarns) {
  // acoustic limit 0.25 (h/3)/c = 3.17e-6 s; the viscous one, rho0 h^2/(9 mu) = 2.5e-3 s
  const CaseConfig c = load_case(write_case("dt_big", kCohesive), {"time.dt=2e-5"});
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_HAS(c.warnings[0], "time.dt = 2e-05 s is 6.32 times the acoustic limit");
  EXPECT_HAS(c.warnings[0], "3.167e-06 s");
  EXPECT_TRUE(load_case(write_case("dt_ok", kCohesive), {"time.dt=3e-6"}).warnings.empty());
  // the viscous limit, where it is the lower one
  const CaseConfig v = load_case(write_case("dt_mu", kCohesive), {"time.dt=2e-6", "fluid.mu=10"});
  ASSERT_EQ(v.warnings.size(), 1u);
  EXPECT_HAS(v.warnings[0], "times the viscous limit");
}

TEST(CaseFile, WallOmegaAndPressureFloorBounded) {
  std::string e = error_of(write_case("omega", kBase), {"physics.wall_omega=1e300"});
  EXPECT_HAS(e, "key 'physics.wall_omega'");
  EXPECT_HAS(e, "from 0 to 10");
  e = error_of(write_case("omega_s", kBase + "\n[physics]\nwall_omega = { schedule = [[0.0, 1.0], [1e-3, 20.0]] }\n"));
  EXPECT_HAS(e, "key 'physics.wall_omega'");
  EXPECT_HAS(e, "got 20");
  EXPECT_DOUBLE_EQ(load_case(write_case("omega", kBase), {"physics.wall_omega=10"}).wall_omega, 10.0);
  // B = rho0 c^2 / gamma = 1000 * 4.5^2 / 3 = 6750 Pa
  e = error_of(write_case("floor", kBase), {"fluid.pressure_floor=1e30"});
  EXPECT_HAS(e, "key 'fluid.pressure_floor'");
  EXPECT_HAS(e, "B = particles.rho0 fluid.c^2 / fluid.gamma = 6750 Pa");
  EXPECT_DOUBLE_EQ(load_case(write_case("floor", kBase), {"fluid.pressure_floor=-100"}).pressure_floor, -100.0);
}

TEST(CaseFile, DomainLatticeSitesCountedBeforeTheBuild) {
  std::string e = error_of(write_case("huge", kBase), {"domain.hi=[1e300,1e300,1e300]"});
  EXPECT_HAS(e, "key 'domain.hi'");
  EXPECT_HAS(e, "more than the 2^40");
  e = error_of(write_case("tiny_dx", kBase), {"particles.dx=1e-300", "particles.h=3.42e-300"});
  EXPECT_HAS(e, "key 'particles.dx'");
  EXPECT_HAS(e, "lattice sites");
  // 1 m at 5e-5: 8e12 sites
  e = error_of(write_case("metre", kBase), {"domain.hi=[1,1,1]"});
  EXPECT_HAS(e, "8e+12 lattice sites (2e+04 x 2e+04 x 2e+04)");
}

// Fracture walls longer than a periodic y or z axis would fold onto themselves and fill
// the aperture: refused. Within the period they load.
TEST(CaseFile, FractureWallsLongerThanAPeriodAreRefused) {
  const std::string path = case_test::write_case("io_case", "fold", case_test::fracture_case(""));
  EXPECT_NO_THROW(load_case(path, {"domain.periodic=[true,false,true]"}));  // 3.6 mm of walls in 6 mm
  std::string e = error_of(path, {"domain.periodic=[true,false,true]", "domain.lo=[0.0,-2.0e-3,-4.0e-4]",
                                  "domain.hi=[8.0e-3,8.0e-3,2.4e-3]"});
  EXPECT_HAS(e, "body 'frac': its walls extend 0.0036 m along z");
  EXPECT_HAS(e, "more than the periodic length 0.0028 m: they would fold onto themselves");
  e = error_of(path, {"domain.periodic=[true,true,false]", "domain.lo=[0.0,0.0,-2.0e-3]",
                      "domain.hi=[8.0e-3,4.0e-3,4.0e-3]"});
  EXPECT_HAS(e, "its walls extend 0.006 m along y");
}

TEST(CaseFile, MatedApertureAtLeastDx) {
  const std::string path = case_test::write_case("io_case", "aperture", case_test::fracture_case(""));
  const std::string e = error_of(path, {"body.frac.fracture.aperture=1e-4"});
  EXPECT_HAS(e, "key 'body.frac.fracture.aperture'");
  EXPECT_HAS(e, "at least particles.dx = 0.0002 m");
  EXPECT_NO_THROW(load_case(path, {"body.frac.fracture.aperture=2e-4"}));
}

TEST(CaseFile, InvalidUtf8IsFoundWhereItStarts) {
  using pfsph::invalid_utf8_at;
  EXPECT_EQ(invalid_utf8_at("fluid.c=3.0"), 11u);
  EXPECT_EQ(invalid_utf8_at("name=\xc3\xa9t\xc3\xa9"), 10u);        // "été": valid
  EXPECT_EQ(invalid_utf8_at("x=\xe2\x82\xac!"), 6u);                // the euro sign: valid
  EXPECT_EQ(invalid_utf8_at("c=3\xb0"), 3u);                         // a lone continuation byte
  EXPECT_EQ(invalid_utf8_at("c=\xe2\x82"), 2u);                       // cut short
  EXPECT_EQ(invalid_utf8_at("c=\xc0\xaf"), 2u);                       // overlong
  EXPECT_EQ(invalid_utf8_at("c=\xed\xa0\x80"), 2u);                   // a surrogate
  EXPECT_EQ(invalid_utf8_at("c=\xf4\x90\x80\x80"), 2u);               // beyond U+10FFFF
  EXPECT_EQ(invalid_utf8_at("\xff"), 0u);
  const std::string e = error_of(write_case("utf8", kBase), {"fluid.c=3\xff"});
  EXPECT_HAS(e, "--set fluid.c=3?: not valid UTF-8 (byte 0xff at position 10, shown as ?)");
}

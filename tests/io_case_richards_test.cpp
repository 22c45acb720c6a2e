// Porous [[material]] keys, body water keys and the Richards-only mode in case files
// (docs/case-format.md): values read, errors naming file, line and key.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "case_test_util.hpp"
#include "io/case_file.hpp"

using namespace pfsph;
using namespace case_test;

namespace {
const std::string kColumn = R"([domain]
lo = [0.0, 0.0, -0.1]
hi = [0.5, 0.5, 2.0]

[particles]
dx = 0.025
h = 0.0855

[physics]
navier_stokes = false

[gravity]
g = [0.0, 0.0, -9.81]

[[material]]
name = "sand"
porous = true
theta_s = 0.25
theta_r = 0.0
K_s = 1.0e-4
S_s = 7.5e-5
vg_alpha = 1.0
vg_n = 2.0

[[material]]
name = "rock"

[time]
end = 3600.0

[[body]]
name = "column"
kind = "solid"
material = "sand"
lo = [0.0, 0.0, 0.0]
hi = [0.5, 0.5, 2.0]
psi = -2.0
psi_gradient = [0.0, 0.0, -1.0]

[[body]]
name = "bottom"
kind = "solid"
material = "sand"
lo = [0.0, 0.0, -0.1]
hi = [0.5, 0.5, 0.0]
theta = 0.2
fixed_head = true
)";
}  // namespace

TEST(CaseRichards, ReadsPorousMaterialAndBodyWater) {
  const CaseConfig c = load_case(write_case("case_richards", "ok", kColumn));
  ASSERT_EQ(c.materials.size(), 2u);
  const SolidMaterial& m = c.materials[0];
  EXPECT_TRUE(m.porous);
  EXPECT_EQ(m.theta_s, 0.25);
  EXPECT_EQ(m.K_s[0], 1e-4);
  EXPECT_EQ(m.K_s[2], 1e-4);
  EXPECT_EQ(m.S_s, 7.5e-5);
  EXPECT_EQ(m.vg_n, 2.0);
  EXPECT_FALSE(c.materials[1].porous);
  EXPECT_FALSE(c.navier_stokes);
  EXPECT_EQ(c.richards_dt_safety, 0.5);
  EXPECT_EQ(c.bodies[0].water.psi, -2.0);
  EXPECT_EQ(c.bodies[0].water.psi_gradient.z, -1.0);
  EXPECT_FALSE(c.bodies[0].water.fixed_head);
  EXPECT_TRUE(c.bodies[1].water.theta_given);
  EXPECT_EQ(c.bodies[1].water.theta, 0.2);
  EXPECT_TRUE(c.bodies[1].water.fixed_head);
  // Anisotropic K_s as a 3-vector.
  const CaseConfig a = load_case(write_case("case_richards", "aniso",
      replaced(kColumn, "K_s = 1.0e-4", "K_s = [1.0e-4, 1.0e-4, 1.5e-4]")));
  EXPECT_EQ(a.materials[0].K_s[2], 1.5e-4);
  // The resolved case echoes the porous keys.
  const auto j = case_to_json(c);
  EXPECT_EQ(j["material"][0]["vg_alpha"], 1.0);
  EXPECT_EQ(j["physics"]["navier_stokes"], false);
  EXPECT_EQ(j["body"][1]["fixed_head"], true);
  // The pair conductivity: arithmetic unless the case picks another mean; echoed in run.json.
  EXPECT_EQ(c.richards_pair_conductivity, PairConductivity::arithmetic);
  EXPECT_EQ(j["physics"]["richards_pair_conductivity"], "arithmetic");
  const CaseConfig h = load_case(write_case("case_richards", "harmonic",
      replaced(kColumn, "navier_stokes = false", "navier_stokes = false\nrichards_pair_conductivity = \"harmonic\"")));
  EXPECT_EQ(h.richards_pair_conductivity, PairConductivity::harmonic);
  EXPECT_EQ(case_to_json(h)["physics"]["richards_pair_conductivity"], "harmonic");
  EXPECT_EQ(c.richards_every, 1u);
  const CaseConfig sub = load_case(write_case("case_richards", "every",
      replaced(kColumn, "navier_stokes = false", "navier_stokes = false\nrichards_every = 4")));
  EXPECT_EQ(sub.richards_every, 4u);
  EXPECT_EQ(case_to_json(sub)["physics"]["richards_every"], 4);
  const CaseConfig aut = load_case(write_case("case_richards", "auto",
      replaced(kColumn, "navier_stokes = false", "navier_stokes = false\nrichards_every = \"auto\"")));
  EXPECT_EQ(aut.richards_every, CaseConfig::kRichardsEveryAuto);
  EXPECT_EQ(case_to_json(aut)["physics"]["richards_every"], "auto");
}

TEST(CaseRichards, ErrorsNameFileLineKey) {
  struct Bad { std::string from, to, needle, key, says; };
  const std::vector<Bad> bad = {
      {"theta_s = 0.25", "theta_s = 1.5", "theta_s = 1.5", "material.sand.theta_s", "(0, 1]"},
      {"theta_s = 0.25", "theta_s = 0.0", "theta_s = 0.0", "material.sand.theta_s", "expected a number in (0, 1]"},
      {"theta_r = 0.0", "theta_r = 0.3", "theta_r = 0.3", "material.sand.theta_r", "theta_r < theta_s"},
      {"S_s = 7.5e-5", "S_s = 0.0", "S_s = 0.0", "material.sand.S_s", "positive"},
      {"vg_n = 2.0", "vg_n = 1.0", "vg_n = 1.0", "material.sand.vg_n", "> 1"},
      {"K_s = 1.0e-4", "K_s = [1.0e-4, 1.0e-4, 5.0e-4]", "K_s = [", "material.sand.K_s", "anisotropy"},
      {"name = \"rock\"", "name = \"rock\"\nK_s = 1.0", "K_s = 1.0\n", "material.rock.K_s", "porous = true"},
      {"theta = 0.2", "theta = 0.3", "theta = 0.3", "body.bottom.theta", "theta_r < theta <= theta_s"},
      {"theta = 0.2", "theta = 1e-300", "theta = 1e-300", "body.bottom.theta", "-infinity"},
      {"psi = -2.0\n", "psi = -2.0\ntheta = 0.1\n", "theta = 0.1", "body.column.psi", "either theta or psi"},
      {"psi = -2.0\npsi_gradient = [0.0, 0.0, -1.0]\n", "\n", "name = \"column\"", "body.column.psi", "initial water"},
      {"navier_stokes = false", "navier_stokes = false\nrichards_pair_conductivity = \"mean\"",
       "richards_pair_conductivity", "physics.richards_pair_conductivity", "\"harmonic\""},
      {"navier_stokes = false", "navier_stokes = false\nrichards_every = 0", "richards_every",
       "physics.richards_every", ">= 1"},
      {"navier_stokes = false", "navier_stokes = false\nrichards_every = \"often\"", "richards_every",
       "physics.richards_every", "\"auto\""},
      {"navier_stokes = false", "navier_stokes = false\nrichards_every = -2", "richards_every",
       "physics.richards_every", "a whole number >= 1"},
      {"navier_stokes = false", "navier_stokes = false\nrichards_every = 2.5", "richards_every",
       "physics.richards_every", "a whole number >= 1"},
      // beyond the bound stability depends on the lattice (1.84 of it at h = 3.42 dx, which
      // 1.9 passed and went unstable); heads beyond +-1e6 m
      {"navier_stokes = false", "navier_stokes = false\nrichards_dt_safety = 5", "richards_dt_safety",
       "physics.richards_dt_safety", "expected at most 1"},
      {"navier_stokes = false", "navier_stokes = false\nrichards_dt_safety = 1.9", "richards_dt_safety",
       "physics.richards_dt_safety", "expected at most 1"},
      // no gravity: a saturated particle would have no storage (the run stopped with dt = 0)
      {"g = [0.0, 0.0, -9.81]", "g = [0.0, 0.0, 0.0]", "g = [0.0, 0.0, 0.0]", "gravity.g",
       "expected a non-zero gravity with a porous material"},
      {"psi = -2.0\n", "psi = -1.0e7\n", "psi = -1.0e7", "body.column.psi", "expected a pressure head from -1e+06 to 1e+06 m"},
      {"psi = -2.0\n", "psi = 1.0e300\n", "psi = 1.0e300", "body.column.psi", "expected a pressure head"},
      {"theta = 0.2", "theta = 1e-12", "theta = 1e-12", "body.bottom.theta", "below the -1e+06 m"},
      // n close to 1, not theta close to theta_r, makes the head of theta = 0.2 (Se = 0.8)
      // -infinity or below -1e6 m: the message names vg_n (it blamed theta_r = 0)
      {"vg_n = 2.0", "vg_n = 1.0000001", "theta = 0.2", "body.bottom.theta",
       "-infinity because vg_n = 1.0000001 of material \"sand\" is so close to 1"},
      {"vg_n = 2.0", "vg_n = 1.001", "theta = 0.2", "body.bottom.theta",
       "because vg_n = 1.001 of material \"sand\" is so close to 1"},
      {"vg_n = 2.0", "vg_n = 1.001", "theta = 0.2", "body.bottom.theta", "expected a vg_n further from 1"},
  };
  for (const auto& b : bad) {
    const std::string text = replaced(kColumn, b.from, b.to);
    const std::string msg = error_of(write_case("case_richards", "bad", text));
    EXPECT_HAS(msg, "bad.toml:");
    EXPECT_HAS(msg, "'" + b.key + "'");
    EXPECT_HAS(msg, b.says);
    if (b.to.starts_with("vg_n")) {
      EXPECT_EQ(msg.find("theta_r"), std::string::npos) << msg;
      EXPECT_EQ(msg.find("larger theta"), std::string::npos) << msg;
    }
  }
  // A held head's schedule with a point out of range names that point, not psi(0) (it said
  // "got -0.5").
  {
    const std::string held = write_case("case_richards", "held", replaced(kColumn, "theta = 0.2", "psi = -0.5"));
    const std::string msg = error_of(held, {"body.bottom.psi={schedule=[[0,-0.5],[0.001,-2e6]]}"});
    EXPECT_HAS(msg, "key 'body.bottom.psi'");
    EXPECT_HAS(msg, "got -2000000 m at t = 0.001 s (a point of its schedule)");
    EXPECT_EQ(msg.find("got -0.5"), std::string::npos) << msg;
  }
  // A line number where the key is written.
  const std::string text = replaced(kColumn, "S_s = 7.5e-5", "S_s = -1.0");
  EXPECT_HAS(error_of(write_case("case_richards", "line", text)),
             fmt::format("line.toml:{}", line_of(text, "S_s = -1.0")));
  // Water keys on an impermeable material; a fluid body in Richards-only mode.
  const std::string rock = replaced(kColumn, "material = \"sand\"\nlo = [0.0, 0.0, -0.1]",
                                    "material = \"rock\"\nlo = [0.0, 0.0, -0.1]");
  EXPECT_HAS(error_of(write_case("case_richards", "rock", rock)), "impermeable");
  const std::string fluid = kColumn + "\n[[body]]\nname = \"w\"\nkind = \"fluid\"\nlo = [0.0, 0.0, 1.9]\nhi = [0.1, 0.1, 2.0]\n";
  const std::string msg = error_of(write_case("case_richards", "fluid", fluid));
  EXPECT_HAS(msg, "Richards-only");
  EXPECT_HAS(msg, "body 'w'");
  // A source in Richards-only mode (it was ignored, its water owed for ever).
  const std::string source = kColumn + "\n[[inflow]]\nname = \"rain\"\nlo = [0.0, 0.0, 1.9]\nhi = [0.1, 0.1, 2.0]\nQ = 1e-6\n";
  const std::string msg2 = error_of(write_case("case_richards", "source", source));
  EXPECT_HAS(msg2, "[[inflow]] 'rain': sources and sinks move fluid particles");
  EXPECT_HAS(msg2, "Richards-only");
}

// Slips of sign, axis or mode that load but mean something else are warned of, naming the
// body's line or the key (session 33's walkthrough: each was silent).
TEST(CaseRichards, WarnsOfInitialHeadsAndRichardsOnlyKeys) {
  auto warnings = [](const std::string& name, const std::string& text) {
    std::string all;
    for (const auto& w : load_case(write_case("case_richards", name, text)).warnings) all += w + "\n";
    return all;
  };
  EXPECT_EQ(warnings("clean", kColumn), "");
  // A uniform positive head where a suction was meant.
  const std::string uniform = replaced(kColumn, "psi_gradient = [0.0, 0.0, -1.0]\n", "");
  EXPECT_HAS(warnings("positive", replaced(uniform, "psi = -2.0", "psi = 3.8")),
             "positive.toml:31: body 'column': psi = 3.8 m: its matrix starts saturated under a positive head (below a water "
             "table); an unsaturated matrix has a suction, a negative psi: psi = -3.8 was meant?");
  EXPECT_EQ(warnings("negative", uniform), "");
  // A profile across gravity: z up in psi_gradient, gravity at its default -y.
  EXPECT_HAS(warnings("across", replaced(kColumn, "[gravity]\ng = [0.0, 0.0, -9.81]\n", "")),
             "body 'column': psi_gradient = [0, 0, -1] is not along gravity.g = [0, -9.81, 0]");
  // A gradient of 100 m per m where 1 (hydrostatic) was meant; 1.5 is not warned of.
  EXPECT_HAS(warnings("steep", replaced(kColumn, "psi_gradient = [0.0, 0.0, -1.0]", "psi_gradient = [0.0, 0.0, -100.0]")),
             "body 'column': psi_gradient = [0, 0, -100] changes psi by 100 m per m: a hydrostatic profile changes it by 1 m per m");
  EXPECT_EQ(warnings("mild", replaced(kColumn, "psi_gradient = [0.0, 0.0, -1.0]", "psi_gradient = [0.0, 0.0, -1.5]")), "");
  // (a held body's profile too, whose positive head alone is no slip)
  const std::string held = replaced(kColumn, "psi_gradient = [0.0, 0.0, -1.0]\n", "psi_gradient = [0.0, 0.0, -100.0]\nfixed_head = true\n");
  EXPECT_HAS(warnings("steep-held", held), "psi_gradient = [0, 0, -100] changes psi by 100 m per m");
  EXPECT_EQ(warnings("held-positive", replaced(replaced(uniform, "psi = -2.0", "psi = 0.5"), "name = \"column\"", "name = \"column\"\nfixed_head = true")), "");
  // Keys of the Navier-Stokes part in Richards-only mode.
  const std::string w = warnings(
      "ns-keys", replaced(replaced(kColumn, "navier_stokes = false", "navier_stokes = false\nrichards_every = 4"),
                          "name = \"rock\"\n", "name = \"rock\"\ns_sf = 1e-6\n") +
                     "[fluid]\ns_ff = 1e-5\n");
  EXPECT_HAS(w, "physics.richards_every has no effect with physics.navier_stokes = false (Richards-only mode: the "
                "Richards stage is every step)");
  EXPECT_HAS(w, "fluid.s_ff, material.rock.s_sf have no effect with physics.navier_stokes = false");
  // A K_s in m/day or cm/s for m/s (8.64 m/day is 1e-4 m/s), scalar, scheduled or diagonal.
  const std::string ks = "a saturated conductivity of 8.64 m/s is more than any soil's or rock's";
  EXPECT_HAS(warnings("ks", replaced(kColumn, "K_s = 1.0e-4", "K_s = 8.64")),
             fmt::format("ks.toml:{}: key 'material.sand.K_s': {}", line_of(replaced(kColumn, "K_s = 1.0e-4", "K_s = 8.64"), "K_s = 8.64"), ks));
  EXPECT_HAS(warnings("ks-schedule", replaced(kColumn, "K_s = 1.0e-4", "K_s = { schedule = [[0.0, 1e-4], [10.0, 8.64]] }")), ks);
  EXPECT_HAS(warnings("ks-diagonal", replaced(kColumn, "K_s = 1.0e-4", "K_s = [8.64, 8.64, 8.64]")), ks);
  EXPECT_EQ(warnings("ks-gravel", replaced(kColumn, "K_s = 1.0e-4", "K_s = 1.0")), "");
}

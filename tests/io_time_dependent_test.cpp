// Time-dependent values (docs/case-format.md, "Time-dependent values"): the piecewise-linear
// interpolation, the { schedule = [...] } form of fluid.s_ff, material s_sf, gravity.g and
// inflow Q, its echo in run.json, and bad schedules rejected with file, line and key.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <string>

#include "case_test_util.hpp"
#include "io/case_file.hpp"

using namespace pfsph;
using case_test::error_of;
using case_test::line_of;
using case_test::replaced;

namespace {

const std::string kBase = R"([domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 2.0e-3, 1.0e-3]

[particles]
dx = 5.0e-5
h = 1.71e-4

[fluid]
c = 4.5
s_ff = 3.5e-6

[[material]]
name = "rock"
s_sf = 1.0e-6

[gravity]
g = [0.0, -9.81, 0.0]

[time]
end = 0.01

[[body]]
name = "slab"
kind = "solid"
material = "rock"
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 2.0e-4, 1.0e-3]

[[inflow]]
name = "top"
lo = [2.0e-4, 1.8e-3, 2.0e-4]
hi = [8.0e-4, 1.9e-3, 8.0e-4]
Q = 1.0e-8
)";

const std::string kRamp = "s_sf = { schedule = [[0.1, 0.0], [0.3, 2.0e-6], [0.5, 1.0e-6]] }";

std::string write_case(const std::string& name, const std::string& text) {
  return case_test::write_case("io_time_dependent", name, text);
}

}  // namespace

TEST(TimeDependent, PiecewiseLinearInterpolation) {
  const TimeSeries s = {{1.0, 2.0}, {3.0, 6.0}, {4.0, 0.0}};
  EXPECT_EQ(piecewise_linear(s, -5.0), 2.0);  // constant before the first point
  EXPECT_EQ(piecewise_linear(s, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(piecewise_linear(s, 2.0), 4.0);
  EXPECT_DOUBLE_EQ(piecewise_linear(s, 2.5), 5.0);
  EXPECT_EQ(piecewise_linear(s, 3.0), 6.0);  // a breakpoint gives its value exactly
  EXPECT_DOUBLE_EQ(piecewise_linear(s, 3.25), 4.5);
  EXPECT_EQ(piecewise_linear(s, 4.0), 0.0);
  EXPECT_EQ(piecewise_linear(s, 1e9), 0.0);  // constant after the last
  EXPECT_EQ(piecewise_linear(TimeSeries{{0.5, 7.0}}, 0.0), 7.0);  // one point: a constant
}

TEST(TimeDependent, PiecewiseLinearAtTheEdgesOfTheDoubles) {
  // t1 - t0 (or v1 - v0) beyond the largest double: the midpoint is still the mean (it
  // came out as the first value, the slope lost to an infinite span).
  EXPECT_DOUBLE_EQ(piecewise_linear(TimeSeries{{-1e308, 1e-6}, {1e308, 3e-6}}, 0.0), 2e-6);
  EXPECT_DOUBLE_EQ(piecewise_linear(TimeSeries{{0.0, -1e308}, {2.0, 1e308}}, 1.5), 0.5e308);
  EXPECT_DOUBLE_EQ(piecewise_linear(TimeSeries{{-1e300, 1.0}, {1e300, 3.0}}, 0.0), 2.0);
}

TEST(TimeDependent, ScalarSchedulesParseAndEcho) {
  std::string text = replaced(kBase, "s_sf = 1.0e-6", kRamp);
  text = replaced(text, "s_ff = 3.5e-6", "s_ff = { schedule = [[0.0, 3.0e-6], [1.0, 4.0e-6]] }");
  text = replaced(text, "Q = 1.0e-8", "Q = { schedule = [[0.0, 0.0], [1e-3, 2e-8]] }");
  const CaseConfig c = load_case(write_case("scalars", text));
  const SolidMaterial& m = c.materials[0];
  ASSERT_EQ(m.s_sf_schedule.size(), 3u);
  EXPECT_EQ(m.s_sf_schedule[1].first, 0.3);
  EXPECT_EQ(m.s_sf_schedule[1].second, 2.0e-6);
  EXPECT_EQ(m.s_sf, 0.0);  // the value at t = 0 (before the first point)
  EXPECT_EQ(c.s_ff, 3.0e-6);
  ASSERT_EQ(c.s_ff_schedule.size(), 2u);
  ASSERT_EQ(c.inflows[0].schedule.size(), 2u);
  EXPECT_EQ(c.inflows[0].schedule[1].second, 2e-8);
  const nlohmann::json j = case_to_json(c);
  EXPECT_EQ(j["material"][0]["s_sf_schedule"],
            nlohmann::json::parse("[[0.1, 0.0], [0.3, 2.0e-6], [0.5, 1.0e-6]]"));
  EXPECT_EQ(j["material"][0]["s_sf"], 0.0);
  EXPECT_EQ(j["fluid"]["s_ff_schedule"], nlohmann::json::parse("[[0.0, 3.0e-6], [1.0, 4.0e-6]]"));
  EXPECT_EQ(j["inflow"][0]["schedule"], nlohmann::json::parse("[[0.0, 0.0], [1e-3, 2e-8]]"));
  // A plain number has no schedule and no echo of one.
  const CaseConfig plain = load_case(write_case("plain", kBase));
  EXPECT_TRUE(plain.materials[0].s_sf_schedule.empty());
  EXPECT_FALSE(case_to_json(plain)["material"][0].contains("s_sf_schedule"));
  // --set takes the same form.
  const CaseConfig o = load_case(write_case("plain", kBase),
                                 {"material.rock.s_sf={ schedule = [[0.0, 1e-6], [2.0, 3e-6]] }"});
  ASSERT_EQ(o.materials[0].s_sf_schedule.size(), 2u);
  EXPECT_EQ(o.materials[0].s_sf, 1e-6);
}

// A schedule that lies wholly at or after time.end never acts (its first value holds): the
// case is warned of it, naming the key; one point inside the run, or a one-point (constant)
// schedule, is not. An inflow that starts at or after the end is warned of too.
TEST(TimeDependent, SchedulesAfterTheEndAreWarnedOf) {
  auto warnings_of = [](const std::string& name, const std::string& text) {
    std::string all;
    for (const auto& w : load_case(write_case(name, text)).warnings) all += w + "\n";
    return all;
  };
  // kRamp's points are at 0.1-0.5 s, the run ends at 0.01 s (a slip of ms for s).
  const std::string late = warnings_of("late", replaced(kBase, "s_sf = 1.0e-6", kRamp));
  EXPECT_NE(late.find("material.rock.s_sf: every point of its schedule lies at or after time.end = 0.01 s "
                      "(the first at t = 0.1 s), so it keeps its first value, 0,"),
            std::string::npos)
      << late;
  const std::string inside = warnings_of(
      "inside", replaced(kBase, "s_sf = 1.0e-6", "s_sf = { schedule = [[0.009, 0.0], [0.3, 2.0e-6]] }"));
  EXPECT_EQ(inside.find("schedule lies"), std::string::npos) << inside;
  const std::string one = warnings_of("one", replaced(kBase, "Q = 1.0e-8", "Q = { schedule = [[0.5, 1e-8]] }"));
  EXPECT_EQ(one.find("schedule lies"), std::string::npos) << one;
  const std::string q = warnings_of("q", replaced(kBase, "Q = 1.0e-8", "Q = { schedule = [[0.02, 0.0], [0.03, 1e-8]] }"));
  EXPECT_NE(q.find("inflow.top.Q: every point of its schedule lies at or after time.end"), std::string::npos) << q;
  const std::string start = warnings_of("start", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nstart = 0.01"));
  EXPECT_NE(start.find("[[inflow]] 'top': start = 0.01 s is at or after time.end = 0.01 s, so it inserts nothing"),
            std::string::npos)
      << start;
  EXPECT_EQ(warnings_of("plain", kBase).find("time.end"), std::string::npos);
}

TEST(TimeDependent, GravitySchedule) {
  const std::string text = replaced(
      kBase, "g = [0.0, -9.81, 0.0]",
      "g = { schedule = [[0.0, [0.0, 0.0, 0.0]],\n                  [0.02, [1.0, -9.81, 0.0]]] }");
  const CaseConfig c = load_case(write_case("gravity", text));
  for (int a = 0; a < 3; ++a) ASSERT_EQ(c.g_schedule[a].size(), 2u);
  EXPECT_EQ(c.g.y, 0.0);
  EXPECT_EQ(c.g_schedule[0][1].second, 1.0);
  EXPECT_EQ(c.g_schedule[1][1].second, -9.81);
  EXPECT_DOUBLE_EQ(piecewise_linear(c.g_schedule[1], 0.01), -4.905);
  EXPECT_EQ(case_to_json(c)["gravity"]["g_schedule"],
            nlohmann::json::parse("[[0.0, [0.0, 0.0, 0.0]], [0.02, [1.0, -9.81, 0.0]]]"));
}

TEST(TimeDependent, EngineScalarSchedules) {
  // fluid.c, fluid.mu, physics.wall_omega, time.dt and a porous material's scalar K_s: the
  // value at t = 0 and the points, echoed in run.json; --set takes the same form.
  std::string text = replaced(kBase, "c = 4.5", "c = { schedule = [[0.0, 4.5], [0.01, 6.0]] }\n"
                                                "mu = { schedule = [[0.002, 1e-2], [0.004, 1.296e-3]] }");
  text = replaced(text, "end = 0.01", "end = 0.01\ndt = { schedule = [[0.0, 1e-6], [1e-3, 2e-6]] }");
  text = replaced(text, "s_sf = 1.0e-6",
                  "s_sf = 1.0e-6\nporous = true\ntheta_s = 0.2\nS_s = 1e-6\nvg_alpha = 1.0\nvg_n = 2.0\n"
                  "K_s = { schedule = [[0.0, 1e-6], [1.0, 1e-5]] }");
  text = replaced(text, "hi = [1.0e-3, 2.0e-4, 1.0e-3]", "hi = [1.0e-3, 2.0e-4, 1.0e-3]\npsi = -1.0");
  text += "\n[physics]\nwall_omega = { schedule = [[0.0, 0.0], [1e-3, 1.0]] }\n";
  const CaseConfig c = load_case(write_case("engine-scalars", text));
  EXPECT_EQ(c.c, 4.5);
  EXPECT_EQ(c.mu, 1e-2);
  ASSERT_TRUE(c.dt_fixed.has_value());
  EXPECT_EQ(*c.dt_fixed, 1e-6);
  EXPECT_EQ(c.wall_omega, 0.0);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(c.materials[0].K_s[a], 1e-6);
  EXPECT_EQ(c.c_schedule.size(), 2u);
  EXPECT_EQ(c.mu_schedule.size(), 2u);
  EXPECT_EQ(c.dt_schedule.size(), 2u);
  EXPECT_EQ(c.wall_omega_schedule.size(), 2u);
  EXPECT_EQ(c.materials[0].K_s_schedule.size(), 2u);
  const nlohmann::json j = case_to_json(c);
  EXPECT_EQ(j["fluid"]["c_schedule"], nlohmann::json::parse("[[0.0, 4.5], [0.01, 6.0]]"));
  EXPECT_EQ(j["fluid"]["mu_schedule"], nlohmann::json::parse("[[0.002, 1e-2], [0.004, 1.296e-3]]"));
  EXPECT_EQ(j["time"]["dt_schedule"], nlohmann::json::parse("[[0.0, 1e-6], [1e-3, 2e-6]]"));
  EXPECT_EQ(j["physics"]["wall_omega_schedule"], nlohmann::json::parse("[[0.0, 0.0], [1e-3, 1.0]]"));
  EXPECT_EQ(j["material"][0]["K_s_schedule"], nlohmann::json::parse("[[0.0, 1e-6], [1.0, 1e-5]]"));
  const CaseConfig o = load_case(write_case("plain-engine", kBase), {"fluid.mu={ schedule = [[0.0, 2e-3], [1.0, 1e-3]] }"});
  EXPECT_EQ(o.mu, 2e-3);
  EXPECT_EQ(o.mu_schedule.size(), 2u);
  // K_s rising tenfold over 1 s is many steps; over 1e-7 s (less than one step) it is warned of.
  for (const auto& w : c.warnings) EXPECT_EQ(w.find("K_s rises"), std::string::npos) << w;
  const CaseConfig jump = load_case(write_case("ks-jump", text), {"material.rock.K_s={ schedule = [[0.0, 1e-6], [1e-7, 1e-3]] }"});
  std::string all;
  for (const auto& w : jump.warnings) all += w + "\n";
  EXPECT_NE(all.find("material 'rock': K_s rises from 1e-06 to 0.001 m/s between t = 0 and 1e-07 s, more than "
                     "twofold within one time step"),
            std::string::npos)
      << all;
  // A schedule's values obey the key's own rule: c > 0.
  EXPECT_NE(error_of(write_case("c-zero", replaced(kBase, "c = 4.5", "c = { schedule = [[0.0, 4.5], [1.0, 0.0]] }")))
                .find("key 'fluid.c'"),
            std::string::npos);
}

TEST(TimeDependent, BadSchedulesNameFileLineAndKey) {
  auto err = [&](const std::string& name, const std::string& from, const std::string& to) {
    const std::string text = replaced(kBase, from, to);
    return std::pair{error_of(write_case(name, text)), text};
  };
  {  // times not increasing: the line of the point
    auto [msg, text] = err("decreasing", "s_sf = 1.0e-6",
                           "s_sf = { schedule = [\n  [0.0, 0.0],\n  [0.2, 1e-6],\n  [0.1, 2e-6]] }");
    EXPECT_HAS(msg, fmt::format("{}:{}:", write_case("decreasing", text), line_of(text, "[0.1, 2e-6]")));
    EXPECT_HAS(msg, "key 'material.rock.s_sf'");
    EXPECT_HAS(msg, "times must increase: t = 0.1 s follows t = 0.2 s");
  }
  {  // equal times are not increasing either
    auto [msg, text] = err("equal", "s_sf = 1.0e-6", "s_sf = { schedule = [[0.1, 0.0], [0.1, 1e-6]] }");
    EXPECT_HAS(msg, "times must increase");
  }
  {  // a negative strength
    auto [msg, text] = err("negative", "s_sf = 1.0e-6", "s_sf = { schedule = [[0.0, -1e-6]] }");
    EXPECT_HAS(msg, fmt::format(":{}: key 'material.rock.s_sf': schedule point [0.0, -1e-06]: ",
                                line_of(text, "s_sf =")));
    EXPECT_HAS(msg, "a non-negative number");
  }
  {  // not pairs
    auto [msg, text] = err("triple", "s_ff = 3.5e-6", "s_ff = { schedule = [[0.0, 1e-6, 2.0]] }");
    EXPECT_HAS(msg, "key 'fluid.s_ff'");
    EXPECT_HAS(msg, "expected [t, value]");
  }
  {  // empty
    auto [msg, text] = err("empty", "s_sf = 1.0e-6", "s_sf = { schedule = [] }");
    EXPECT_HAS(msg, "key 'material.rock.s_sf': expected { schedule = [[t, value], ...] }");
  }
  {  // a misspelt key inside
    auto [msg, text] = err("misspelt", "s_sf = 1.0e-6", "s_sf = { schedul = [[0.0, 1e-6]] }");
    EXPECT_HAS(msg, "key 'material.rock.s_sf'");
  }
  {  // a key that cannot vary in time
    auto [msg, text] = err("fixed", "c = 4.5", "c = 4.5\ngamma = { schedule = [[0.0, 7.0]] }");
    EXPECT_HAS(msg, fmt::format(":{}: key 'fluid.gamma': cannot vary in time", line_of(text, "gamma = {")));
    EXPECT_HAS(msg, "material.<name>.s_sf");
    EXPECT_HAS(msg, "fluid.mu");
  }
  {  // an anisotropic K_s cannot (only a scalar K_s takes a schedule)
    std::string text = replaced(kBase, "s_sf = 1.0e-6",
                                "s_sf = 1.0e-6\nporous = true\ntheta_s = 0.2\nS_s = 1e-6\nvg_alpha = 1.0\n"
                                "vg_n = 2.0\nK_s = { schedule = [[0.0, [1e-6, 1e-6, 2e-6]]] }");
    const std::string msg = error_of(write_case("ks-vector", text));
    EXPECT_HAS(msg, "key 'material.rock.K_s'");
  }
  {  // gravity values must be 3-vectors
    auto [msg, text] = err("gvec", "g = [0.0, -9.81, 0.0]", "g = { schedule = [[0.0, -9.81]] }");
    EXPECT_HAS(msg, "key 'gravity.g'");
    EXPECT_HAS(msg, "an array of 3 numbers");
  }
  {  // negative Q
    auto [msg, text] = err("q", "Q = 1.0e-8", "Q = { schedule = [[0.0, 1e-8], [1.0, -1e-8]] }");
    EXPECT_HAS(msg, "key 'inflow.top.Q'");
    EXPECT_HAS(msg, "a non-negative number");
  }
  {  // time-dependent gravity with a porous material
    std::string text = replaced(kBase, "s_sf = 1.0e-6",
                                "s_sf = 1.0e-6\nporous = true\ntheta_s = 0.2\nK_s = 1e-6\nS_s = 1e-6\n"
                                "vg_alpha = 1.0\nvg_n = 2.0");
    text = replaced(text, "hi = [1.0e-3, 2.0e-4, 1.0e-3]", "hi = [1.0e-3, 2.0e-4, 1.0e-3]\npsi = -1.0");
    text = replaced(text, "g = [0.0, -9.81, 0.0]", "g = { schedule = [[0.0, [0.0, -9.81, 0.0]]] }");
    const std::string msg = error_of(write_case("gporous", text));
    EXPECT_HAS(msg, "key 'gravity.g': a time-dependent g is not supported with a porous material");
  }
}

TEST(TimeDependent, HeldHeadSchedule) {
  // A fixed-head body's psi may follow a schedule (its held group numbered in body order);
  // a free body's psi is only its start, so a schedule there is an error naming the key.
  std::string text = replaced(kBase, "s_sf = 1.0e-6",
                              "s_sf = 1.0e-6\nporous = true\ntheta_s = 0.2\nK_s = 1e-6\nS_s = 1e-6\n"
                              "vg_alpha = 1.0\nvg_n = 2.0");
  const std::string held = replaced(text, "hi = [1.0e-3, 2.0e-4, 1.0e-3]",
                                    "hi = [1.0e-3, 2.0e-4, 1.0e-3]\nfixed_head = true\n"
                                    "psi = { schedule = [[1.0, -0.5], [2.0, -0.1]] }");
  const CaseConfig c = load_case(write_case("held-head", held));
  ASSERT_EQ(c.bodies.size(), 1u);
  EXPECT_EQ(c.bodies[0].water.psi, -0.5);
  EXPECT_EQ(c.bodies[0].water.held_group, 0);
  EXPECT_EQ(c.bodies[0].water.psi_schedule.size(), 2u);
  const nlohmann::json j = case_to_json(c);
  EXPECT_EQ(j["body"][0]["psi_schedule"], nlohmann::json::parse("[[1.0, -0.5], [2.0, -0.1]]"));
  EXPECT_EQ(j["body"][0]["psi"], -0.5);
  CaseConfig later = c;
  evaluate_schedules(later, 1.5);
  EXPECT_DOUBLE_EQ(later.bodies[0].water.psi, -0.3);
  // Without a schedule still a group (each held body is one: its share of water_boundary_in),
  // with no schedule: the held particles keep their initial heads.
  const CaseConfig plain = load_case(write_case("held-plain", replaced(held, "psi = { schedule = [[1.0, -0.5], [2.0, -0.1]] }", "psi = -0.5")));
  EXPECT_EQ(plain.bodies[0].water.held_group, 0);
  EXPECT_TRUE(plain.bodies[0].water.psi_schedule.empty());
  const std::string free = replaced(text, "hi = [1.0e-3, 2.0e-4, 1.0e-3]",
                                    "hi = [1.0e-3, 2.0e-4, 1.0e-3]\npsi = { schedule = [[0.0, -0.5], [1.0, -0.1]] }");
  const std::string msg = error_of(write_case("free-head", free));
  EXPECT_HAS(msg, fmt::format(":{}: key 'body.slab.psi': a head that varies in time needs fixed_head = true",
                              line_of(free, "psi = {")));
}

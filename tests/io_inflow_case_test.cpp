// Case files: [[inflow]], [[outflow]] and domain.escape parse with their defaults, and every
// bad value names file, line and key.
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

[time]
end = 0.01

[[body]]
name = "drop"
shape = "sphere"
center = [5.0e-4, 6.0e-4, 5.0e-4]
radius = 2.0e-4

[[inflow]]
name = "top"
lo = [2.0e-4, 1.8e-3, 2.0e-4]
hi = [8.0e-4, 1.9e-3, 8.0e-4]
Q = 1.0e-8

[[outflow]]
name = "bottom"
shape = "plane"
axis = "y"
position = 1.0e-4
side = "below"
)";

std::string write_case(const std::string& name, const std::string& text) {
  return case_test::write_case("io_inflow_case", name, text);
}

}  // namespace

TEST(InflowCase, DefaultsAndValues) {
  const CaseConfig c = load_case(write_case("base", kBase));
  ASSERT_EQ(c.inflows.size(), 1u);
  const InflowSpec& f = c.inflows[0];
  EXPECT_EQ(f.name, "top");
  ASSERT_EQ(f.schedule.size(), 1u);
  EXPECT_DOUBLE_EQ(f.schedule[0].second, 1e-8);
  EXPECT_DOUBLE_EQ(f.start, 0.0);
  EXPECT_GT(f.end, 1e299);
  EXPECT_DOUBLE_EQ(f.spacing, 5e-5);             // default dx
  EXPECT_DOUBLE_EQ(f.min_distance, 0.9 * 5e-5);  // default 0.9 dx
  EXPECT_DOUBLE_EQ(f.jitter, 0.02);
  EXPECT_EQ(f.velocity.y, 0.0);
  EXPECT_EQ(f.fill, "layers");
  EXPECT_EQ(f.batch, 1);
  EXPECT_DOUBLE_EQ(f.downstream.y, -1.0);  // no velocity: along gravity (default -y)
  EXPECT_EQ(f.source_line, line_of(kBase, "[[inflow]]"));
  ASSERT_EQ(c.outflows.size(), 1u);
  const RegionSpec& r = c.outflows[0].region;
  EXPECT_EQ(r.shape, "plane");
  EXPECT_EQ(r.axis, 1);
  EXPECT_TRUE(r.below);
  EXPECT_TRUE(r.contains({0, 0.5e-4, 0}));
  EXPECT_FALSE(r.contains({0, 1.5e-4, 0}));
  EXPECT_EQ(c.escape, "stop");  // default
  const auto j = case_to_json(c);
  EXPECT_EQ(j["inflow"][0]["name"], "top");
  EXPECT_EQ(j["outflow"][0]["side"], "below");
  EXPECT_EQ(j["domain"]["escape"], "stop");
}

TEST(InflowCase, ScheduleBoxSinkEscapeAndOverrides) {
  std::string text = replaced(kBase, "Q = 1.0e-8", "schedule = [[0.0, 0.0], [1e-3, 2e-8]]\n"
                                                   "start = 1e-4\nend = 5e-3\n"
                                                   "velocity = [0.0, -0.5, 0.0]\njitter = 0.0");
  text = replaced(text, "shape = \"plane\"\naxis = \"y\"\nposition = 1.0e-4\nside = \"below\"",
                  "lo = [0.0, 0.0, 0.0]\nhi = [1.0e-3, 1.0e-4, 1.0e-3]");
  text = replaced(text, "hi = [1.0e-3, 2.0e-3, 1.0e-3]\n",
                  "hi = [1.0e-3, 2.0e-3, 1.0e-3]\nescape = \"remove\"\n");
  const CaseConfig c = load_case(write_case("schedule", text), {"inflow.top.end=4e-3"});
  const InflowSpec& f = c.inflows[0];
  ASSERT_EQ(f.schedule.size(), 2u);
  EXPECT_DOUBLE_EQ(f.schedule[1].first, 1e-3);
  EXPECT_DOUBLE_EQ(f.start, 1e-4);
  EXPECT_DOUBLE_EQ(f.end, 4e-3);  // the override
  EXPECT_DOUBLE_EQ(f.velocity.y, -0.5);
  EXPECT_DOUBLE_EQ(f.downstream.y, -1.0);
  const CaseConfig r = load_case(write_case("schedule", text), {"inflow.top.fill=random"});
  EXPECT_EQ(norm(r.inflows[0].downstream), 0.0);
  EXPECT_EQ(c.outflows[0].region.shape, "box");
  EXPECT_TRUE(c.outflows[0].region.contains({5e-4, 5e-5, 5e-4}));
  EXPECT_FALSE(c.outflows[0].region.contains({5e-4, 1e-4, 5e-4}));  // hi is open
  EXPECT_EQ(c.escape, "remove");
  EXPECT_EQ(load_case(write_case("schedule", text), {"inflow.top.batch=8"}).inflows[0].batch, 8);
  // Q and schedule are one rate: a --set of either replaces the other (it was refused as both).
  const CaseConfig q = load_case(write_case("schedule", text), {"inflow.top.Q=3e-8"});
  ASSERT_EQ(q.inflows[0].schedule.size(), 1u);
  EXPECT_DOUBLE_EQ(q.inflows[0].schedule[0].second, 3e-8);
  const CaseConfig back = load_case(write_case("constant", kBase), {"inflow.top.schedule=[[0.0, 1e-8], [1.0, 2e-8]]"});
  EXPECT_EQ(back.inflows[0].schedule.size(), 2u);
}

TEST(InflowCase, Errors) {
  const int in_line = line_of(kBase, "[[inflow]]");
  const int q_line = line_of(kBase, "Q = 1.0e-8");
  // Q < 0
  std::string msg = error_of(write_case("q_neg", replaced(kBase, "Q = 1.0e-8", "Q = -1.0e-8")));
  EXPECT_HAS(msg, "io_inflow_case/q_neg.toml:" + std::to_string(q_line) + ": key 'inflow.top.Q'");
  EXPECT_HAS(msg, "non-negative");
  // both Q and a schedule
  msg = error_of(write_case("both", replaced(kBase, "Q = 1.0e-8",
                                             "Q = 1.0e-8\nschedule = [[0.0, 1e-8]]")));
  EXPECT_HAS(msg, "key 'inflow.top.schedule': give either Q or schedule, not both");
  // neither
  msg = error_of(write_case("neither", replaced(kBase, "Q = 1.0e-8", "")));
  // (fmt, not ":" + std::string: GCC 12 warns falsely, -Wrestrict, on that operator+)
  EXPECT_HAS(msg, fmt::format(":{}: key 'inflow.top.Q': required", in_line));
  // schedule: negative Q, decreasing times, not pairs
  msg = error_of(write_case("sched_neg", replaced(kBase, "Q = 1.0e-8", "schedule = [[0.0, -1.0]]")));
  EXPECT_HAS(msg, "key 'inflow.top.schedule': Q = -1 m^3/s at t = 0 s is negative");
  msg = error_of(write_case("sched_order",
                            replaced(kBase, "Q = 1.0e-8", "schedule = [[1.0, 1e-8], [0.5, 1e-8]]")));
  EXPECT_HAS(msg, "times must increase");
  msg = error_of(write_case("sched_shape", replaced(kBase, "Q = 1.0e-8", "schedule = [1.0, 2.0]")));
  EXPECT_HAS(msg, "expected an array of [t, Q] pairs");
  // bad regions: hi <= lo, outside the domain, too thin for a site
  msg = error_of(write_case("hi_lo", replaced(kBase, "hi = [8.0e-4, 1.9e-3, 8.0e-4]",
                                              "hi = [8.0e-4, 1.7e-3, 8.0e-4]")));
  EXPECT_HAS(msg, "key 'inflow.top.hi': expected hi > lo on every axis");
  msg = error_of(write_case("outside", replaced(kBase, "hi = [8.0e-4, 1.9e-3, 8.0e-4]",
                                                "hi = [8.0e-4, 2.1e-3, 8.0e-4]")));
  EXPECT_HAS(msg, "key 'inflow.top.hi': the insertion box extends from 0.0018 to 0.0021 along y, "
                  "outside the domain");
  msg = error_of(write_case("outside_lo", replaced(kBase, "lo = [2.0e-4, 1.8e-3, 2.0e-4]",
                                                   "lo = [-2.0e-4, 1.8e-3, 2.0e-4]")));
  EXPECT_HAS(msg, "key 'inflow.top.lo': the insertion box extends from -0.0002");
  msg = error_of(write_case("start_only", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nstart = 1e300")));
  EXPECT_HAS(msg, "key 'inflow.top.start': expected a start before the end of time");
  msg = error_of(write_case("thin", replaced(kBase, "hi = [8.0e-4, 1.9e-3, 8.0e-4]",
                                             "hi = [8.0e-4, 1.82e-3, 8.0e-4]")));
  EXPECT_HAS(msg, "too thin for one site");
  // start/end, min_distance, jitter
  msg = error_of(write_case("end", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nstart = 2.0\nend = 1.0")));
  EXPECT_HAS(msg, "key 'inflow.top.end': expected end > start");
  msg = error_of(write_case("md", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nmin_distance = 1e-3")));
  EXPECT_HAS(msg, "key 'inflow.top.min_distance': expected at most the kernel radius");
  msg = error_of(write_case("jit", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\njitter = 0.5")));
  EXPECT_HAS(msg, "key 'inflow.top.jitter'");
  msg = error_of(write_case("batch", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nbatch = 2.5")));
  EXPECT_HAS(msg, "key 'inflow.top.batch': expected a whole number of particles from 1 to 1e6, got 2.5");
  msg = error_of(write_case("batch0", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nbatch = 0")));
  EXPECT_HAS(msg, "key 'inflow.top.batch'");
  msg = error_of(write_case("unknown", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nrate = 1.0")));
  EXPECT_HAS(msg, "unknown key 'inflow.top.rate'");
  // outflow: foreign keys, bad axis/side, a box with hi <= lo, overlap with a source
  msg = error_of(write_case("plane_lo", replaced(kBase, "side = \"below\"",
                                                 "side = \"below\"\nlo = [0.0, 0.0, 0.0]")));
  EXPECT_HAS(msg, "key 'outflow.bottom.lo': only used with shape = \"box\"");
  msg = error_of(write_case("axis", replaced(kBase, "axis = \"y\"", "axis = \"w\"")));
  EXPECT_HAS(msg, "key 'outflow.bottom.axis': expected one of \"x\", \"y\", \"z\"");
  msg = error_of(write_case("side", replaced(kBase, "side = \"below\"", "side = \"under\"")));
  EXPECT_HAS(msg, "key 'outflow.bottom.side'");
  msg = error_of(write_case("box_hi", replaced(kBase,
                                               "shape = \"plane\"\naxis = \"y\"\nposition = 1.0e-4\nside = \"below\"",
                                               "lo = [0.0, 1.0e-4, 0.0]\nhi = [1.0e-3, 1.0e-4, 1.0e-3]")));
  EXPECT_HAS(msg, "key 'outflow.bottom.hi': expected hi > lo");
  msg = error_of(write_case("overlap", replaced(kBase, "side = \"below\"", "side = \"above\"")));
  EXPECT_HAS(msg, "key 'outflow.bottom.position': the outflow region overlaps the insertion box "
                  "of [[inflow]] 'top'");
  // (the key a --set gave is the one named: the side typed there, not the file's position)
  msg = error_of(write_case("overlap_set", kBase), {"outflow.bottom.side=above"});
  EXPECT_HAS(msg, "--set outflow.bottom.side=above: key 'outflow.bottom.side': the outflow region overlaps");
  // escape
  msg = error_of(write_case("escape", replaced(kBase, "hi = [1.0e-3, 2.0e-3, 1.0e-3]\n",
                                               "hi = [1.0e-3, 2.0e-3, 1.0e-3]\nescape = \"delete\"\n")));
  EXPECT_HAS(msg, "key 'domain.escape': expected one of \"stop\", \"remove\"");
  // the override path
  msg = error_of(write_case("override", kBase), {"inflow.top.Q=-1"});
  EXPECT_HAS(msg, "--set inflow.top.Q=-1: key 'inflow.top.Q'");
}

// An outflow that holds a fluid body whole, or the whole domain, is refused (a side or sign
// mistyped would empty the case at the first step); one that meets part of a body, or lies
// outside the domain, is warned of.
TEST(InflowCase, OutflowOverTheFluidOrOutsideTheDomain) {
  std::string msg = error_of(write_case("holds_drop", replaced(kBase, "position = 1.0e-4", "position = 9.0e-4")));
  EXPECT_HAS(msg, "key 'outflow.bottom.position': the outflow region holds all of fluid body 'drop' (line 15): "
                  "its particles would be removed at the first step; expected a region at an outlet (check `side`)");
  const std::string no_source =
      replaced(kBase, "[[inflow]]\nname = \"top\"\nlo = [2.0e-4, 1.8e-3, 2.0e-4]\nhi = [8.0e-4, 1.9e-3, 8.0e-4]\nQ = 1.0e-8\n", "");
  msg = error_of(write_case("holds_all", no_source), {"outflow.bottom.position=5e-3"});
  EXPECT_HAS(msg, "key 'outflow.bottom.position': the outflow region holds the whole domain");
  auto all_warnings = [](const CaseConfig& c) {
    std::string w;
    for (const auto& x : c.warnings) w += x + "\n";
    return w;
  };
  std::string w = all_warnings(load_case(write_case("part", replaced(kBase, "position = 1.0e-4", "position = 6.0e-4"))));
  EXPECT_HAS(w, "outflow 'bottom' covers part of fluid body 'drop' (line 15): the particles there are removed "
                "at the first step");
  w = all_warnings(load_case(write_case("outside", kBase), {"outflow.bottom.position=-5"}));
  EXPECT_HAS(w, "--set outflow.bottom.position=-5: outflow 'bottom' lies outside the domain (lo, hi), so it "
                "removes nothing");
  // (within h of a closed side a particle still counts as in the domain: the sink may reach it)
  EXPECT_EQ(all_warnings(load_case(write_case("margin", kBase), {"outflow.bottom.position=-1e-4"})).find("outside"),
            std::string::npos);
  EXPECT_EQ(all_warnings(load_case(write_case("base", kBase))).find("outflow"), std::string::npos);
}

// mode = "buffer": an inlet buffer along an axis, at least 2 layers thick; the keys of the
// poured source are rejected, and so is a direction off the axes.
TEST(InflowCase, BufferModeAndItsErrors) {
  EXPECT_EQ(load_case(write_case("base", kBase)).inflows[0].mode, "pour");  // default
  const std::string buffer = replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nmode = \"buffer\"");
  const CaseConfig c = load_case(write_case("buffer", buffer));
  const InflowSpec& f = c.inflows[0];
  EXPECT_EQ(f.mode, "buffer");
  EXPECT_EQ(f.buffer_axis, 1);   // along gravity (no velocity given): -y
  EXPECT_EQ(f.buffer_sign, -1);
  EXPECT_EQ(case_to_json(c)["inflow"][0]["mode"], "buffer");
  const CaseConfig up = load_case(write_case("buffer", buffer), {"inflow.top.velocity=[0,0,2.0]"});
  EXPECT_EQ(up.inflows[0].buffer_axis, 2);
  EXPECT_EQ(up.inflows[0].buffer_sign, 1);
  // keys of a poured source
  for (const char* key : {"fill = \"random\"", "jitter = 0.1", "batch = 4"}) {
    const std::string msg = error_of(write_case("buffer_key", replaced(buffer, "mode = \"buffer\"",
                                                                      std::string("mode = \"buffer\"\n") + key)));
    EXPECT_HAS(msg, "only used with mode = \"pour\" (this one has mode = \"buffer\")");
  }
  // a direction off the axes
  std::string msg = error_of(write_case("buffer_dir", buffer), {"inflow.top.velocity=[0.1,-1.0,0]"});
  EXPECT_HAS(msg, "key 'inflow.top.velocity': a buffer moves its layers along an axis");
  // one layer only (the box is 1e-4 m = 2 dx thick along y: make it 1.5 dx)
  msg = error_of(write_case("buffer_thin", replaced(buffer, "hi = [8.0e-4, 1.9e-3, 8.0e-4]",
                                                    "hi = [8.0e-4, 1.875e-3, 8.0e-4]")));
  EXPECT_HAS(msg, "key 'inflow.top.hi': a buffer needs at least 2 layers");
  EXPECT_HAS(msg, "along y");
  msg = error_of(write_case("mode", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nmode = \"pipe\"")));
  EXPECT_HAS(msg, "key 'inflow.top.mode': expected one of \"pour\", \"buffer\"");
}

TEST(InflowCase, WithinNamesAFractureBody) {
  EXPECT_EQ(load_case(write_case("base", kBase)).inflows[0].within, "");  // default: anywhere
  const std::string msg =
      error_of(write_case("within", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nwithin = \"drop\"")));
  const int within_line = line_of(kBase, "Q = 1.0e-8") + 1;
  EXPECT_HAS(msg, "io_inflow_case/within.toml:" + std::to_string(within_line) +
                      ": key 'inflow.top.within': expected the name of a fracture body");
  EXPECT_HAS(msg, "got \"drop\" (the case has no shape = \"fracture\" body)");
  const std::string num = error_of(write_case("within_num", replaced(kBase, "Q = 1.0e-8", "Q = 1.0e-8\nwithin = 3")));
  EXPECT_HAS(num, "key 'inflow.top.within'");
}

// An outflow plane through a fracture (walls y = 0 .. 6 mm) removes the water inside it: warned
// of; one beyond its end is not.
TEST(InflowCase, OutflowPlaneThroughAFractureIsWarnedOf) {
  auto warned = [](const std::string& name, double y) {
    const std::string text = case_test::fracture_case("", 2e-3, 0, fmt::format(R"([[outflow]]
name = "bottom"
shape = "plane"
axis = "y"
position = {}
side = "below"
)", y));
    for (const auto& w : load_case(write_case(name, text)).warnings)
      if (w.find("cuts through fracture") != std::string::npos) return w;
    return std::string();
  };
  EXPECT_HAS(warned("sink_inside", 3e-3), "outflow 'bottom': the plane y = 0.003 m cuts through fracture 'frac'");
  EXPECT_EQ(warned("sink_below", -4e-4), "");
}

// A rate no run could hold (more than 2^40 particles by time.end, or infinitely many) is
// refused at its Q; a large one that fits is left to check's capacity warning.
TEST(InflowCase, RateBeyondAnyRunRefused) {
  const std::string path = write_case("huge_q", kBase);
  std::string e = error_of(path, {"inflow.top.Q=1e300"});
  EXPECT_HAS(e, "key 'inflow.top.Q'");
  EXPECT_HAS(e, "more than the 2^40");
  e = error_of(path, {"inflow.top.Q=1e3"});
  EXPECT_HAS(e, "8e+13 particles");
  EXPECT_NO_THROW(load_case(path, {"inflow.top.Q=1.6"}));
  // Without time.end, a step limit bounds the time: max_steps steps of at most the acoustic
  // dt (0.25 (h/3)/c = 3.2e-6 s here), or of the fixed dt. (It ran, and cast 8.5e306 owed
  // particles to an integer.)
  const std::vector<std::string> steps = {"inflow.top.Q=1e300", "time.end=0", "time.max_steps=3"};
  e = error_of(path, steps);
  EXPECT_HAS(e, "key 'inflow.top.Q'");
  EXPECT_HAS(e, "more than the 2^40");
  EXPECT_HAS(e, "time.max_steps = 3 steps of at most dt = 3.17e-06 s");
  std::vector<std::string> fixed = steps;
  fixed.push_back("time.dt=1e-3");
  EXPECT_HAS(error_of(path, fixed), "time.max_steps = 3 steps of at most dt = 0.001 s");
  EXPECT_NO_THROW(load_case(path, {"inflow.top.Q=1e-6", "time.end=0", "time.max_steps=3"}));
}

// A run directory's overrides.txt read as segments: a restart's marker starts the values in
// force after its time; comments are skipped; a snapshot at the restart time belongs to the
// part before it.
#include "io/run_overrides.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "io/case_file.hpp"

using namespace pfsph;

namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("pfsph-run-overrides-" + name);
  std::ofstream(path) << text;
  return path.string();
}

}  // namespace

TEST(RunOverrides, SegmentsFromRestartMarkers) {
  const std::string marker = restart_marker_line(0.0012345678901234567, 40);
  EXPECT_EQ(marker.rfind("# restart at t = 0.0012345678901234567 s, step 40: ", 0), 0u) << marker;
  const std::string path = write_temp(
      "segments", "time.max_steps=40\n  # a comment\n\nfluid.s_ff=1e-5\r\n" + marker + "\nfluid.s_ff=2e-5\n" +
                      restart_marker_line(0.002, 80) + "\nfluid.mu=2e-3\n");
  const auto seg = read_override_segments(path, true);
  ASSERT_EQ(seg.size(), 3u);
  EXPECT_TRUE(std::isinf(seg[0].t_after) && seg[0].t_after < 0);
  EXPECT_EQ(seg[0].lines, (std::vector<std::string>{"time.max_steps=40", "fluid.s_ff=1e-5"}));
  EXPECT_EQ(seg[1].t_after, 0.0012345678901234567);  // (%.17g: read back exactly)
  EXPECT_EQ(seg[1].lines, (std::vector<std::string>{"time.max_steps=40", "fluid.s_ff=1e-5", "fluid.s_ff=2e-5"}));
  EXPECT_EQ(seg[2].lines.back(), "fluid.mu=2e-3");
  EXPECT_EQ(seg[2].lines.size(), 4u);
  // at the restart time exactly: the part before it wrote the snapshot
  EXPECT_EQ(&overrides_at(seg, 0.0012345678901234567), &seg[0].lines);
  EXPECT_EQ(&overrides_at(seg, 0.0015), &seg[1].lines);
  EXPECT_EQ(&overrides_at(seg, 0.002), &seg[1].lines);
  EXPECT_EQ(&overrides_at(seg, 1.0), &seg[2].lines);
  EXPECT_EQ(&overrides_at(seg, 0.0), &seg[0].lines);
  std::filesystem::remove(path);
}

// A restart from an earlier checkpoint (a fallback) rewrote what came after its time: the
// last segment in file order whose time lies before t is in force.
TEST(RunOverrides, LaterRestartFromAnEarlierTime) {
  const std::string path = write_temp("fallback", "a.b=1\n" + restart_marker_line(2.0, 20) + "\na.b=2\n" +
                                                      restart_marker_line(1.0, 10) + "\na.b=3\n");
  const auto seg = read_override_segments(path, true);
  ASSERT_EQ(seg.size(), 3u);
  EXPECT_EQ(overrides_at(seg, 0.5).back(), "a.b=1");
  EXPECT_EQ(overrides_at(seg, 1.5).back(), "a.b=3");
  EXPECT_EQ(overrides_at(seg, 3.0).back(), "a.b=3");
  std::filesystem::remove(path);
}

TEST(RunOverrides, MissingAndDamagedFiles) {
  const std::string missing = (std::filesystem::temp_directory_path() / "pfsph-no-such-overrides.txt").string();
  EXPECT_THROW(read_override_segments(missing, true), CaseError);
  const auto none = read_override_segments(missing, false);
  ASSERT_EQ(none.size(), 1u);
  EXPECT_TRUE(none[0].lines.empty());
  const std::string bad = write_temp("bad-marker", "a.b=1\n# restart at t = soon s, step 3: ...\n");
  try {
    read_override_segments(bad, false);
    FAIL() << "a marker without a time was accepted";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":2: a restart marker without a time"), std::string::npos) << e.what();
  }
  std::filesystem::remove(bad);
}

// human_seconds (sim/resource_use.hpp): the durations `check`, the progress line and the
// run's summary print, rounded so that they read as people write them.
#include <gtest/gtest.h>

#include <limits>

#include "sim/resource_use.hpp"

namespace pfsph {

TEST(HumanSeconds, RoundsToWhatPeopleWrite) {
  EXPECT_EQ(human_seconds(0.0), "under 0.1s");   // a tiny case's worst case: not "0.0s"
  EXPECT_EQ(human_seconds(0.049), "under 0.1s");
  EXPECT_EQ(human_seconds(0.3), "0.3s");
  EXPECT_EQ(human_seconds(9.9), "9.9s");
  EXPECT_EQ(human_seconds(42.4), "42s");
  EXPECT_EQ(human_seconds(119.7), "2m00s");       // not 1m60s
  EXPECT_EQ(human_seconds(3600), "1h00m");
  EXPECT_EQ(human_seconds(-1), "?");
  EXPECT_EQ(human_seconds(std::numeric_limits<double>::quiet_NaN()), "?");
}

}  // namespace pfsph

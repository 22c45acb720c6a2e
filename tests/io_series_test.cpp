#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "io/atomic_file.hpp"
#include "io/series_csv.hpp"

namespace fs = std::filesystem;
using namespace pfsph;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = fs::path("/tmp") / ("pfsph_io_series_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string csv() const { return (path / "series.csv").string(); }
};

}  // namespace

TEST(IoSeries, WritesHeaderAndFullPrecision) {
  TempDir d;
  {
    SeriesWriter w(d.csv(), {"step", "time", "ke"});
    w.row({0, 0.0, 0.1});
    w.row({50, 1e-3, 1.0 / 3.0});
    EXPECT_EQ(read_file(d.csv()), "step,time,ke\n0,0,0.10000000000000001\n"
                                  "50,0.001,0.33333333333333331\n");  // flushed per row
    EXPECT_THROW(w.row({1, 2}), std::runtime_error);
  }
  // A new writer without append mode starts over.
  SeriesWriter w(d.csv(), {"step", "time", "ke"});
  EXPECT_EQ(read_file(d.csv()), "step,time,ke\n");
}

TEST(IoSeries, AppendAfterRestartDropsLaterRows) {
  TempDir d;
  {
    SeriesWriter w(d.csv(), {"time", "step", "x"});
    for (int s = 0; s <= 300; s += 50) w.row({s * 0.25, double(s), s * 0.5});
  }
  // Simulate a kill mid-line after the last row.
  std::string f = read_file(d.csv());
  write_file_atomic(d.csv(), f + "0.035,35");
  {
    SeriesWriter w(d.csv(), {"time", "step", "x"}, true, 150);
    EXPECT_EQ(read_file(d.csv()), "time,step,x\n0,0,0\n12.5,50,25\n25,100,50\n37.5,150,75\n");
    w.row({0.1, 200, -1});
  }
  EXPECT_EQ(read_file(d.csv()),
            "time,step,x\n0,0,0\n12.5,50,25\n25,100,50\n37.5,150,75\n0.10000000000000001,200,-1\n");
}

TEST(IoSeries, AppendChecksHeader) {
  TempDir d;
  { SeriesWriter w(d.csv(), {"step", "a"}); }
  EXPECT_THROW(SeriesWriter(d.csv(), {"step", "b"}, true, 0), std::runtime_error);
  EXPECT_THROW(SeriesWriter(d.csv(), {"a"}, true, 0), std::runtime_error);  // no step column
  // Missing file in append mode: created anew.
  fs::remove(d.csv());
  SeriesWriter w(d.csv(), {"step", "a"}, true, 10);
  EXPECT_EQ(read_file(d.csv()), "step,a\n");
}

// A run begun by an older version, whose series had fewer columns, goes on in its own
// columns when restarted; a header that is not a leading part of the new one is refused.
TEST(IoSeries, AppendKeepsAnOlderShorterHeader) {
  TempDir d;
  {
    SeriesWriter w(d.csv(), {"step", "a"});
    w.row({0, 1});
    w.row({10, 2});
  }
  {
    SeriesWriter w(d.csv(), {"step", "a", "b"}, true, 5);
    EXPECT_TRUE(w.legacy());
    EXPECT_EQ(w.columns(), (std::vector<std::string>{"step", "a"}));
    w.row({20, 3, 99});  // the new column's value is dropped
    EXPECT_THROW(w.row({30}), std::runtime_error);
  }
  EXPECT_EQ(read_file(d.csv()), "step,a\n0,1\n20,3\n");
  EXPECT_THROW(SeriesWriter(d.csv(), {"step", "b", "a"}, true, 0), std::runtime_error);
  SeriesWriter w(d.csv(), {"step", "a"}, true, 100);
  EXPECT_FALSE(w.legacy());
}

TEST(IoSeries, ReadsBackWhatItWrote) {
  TempDir d;
  {
    SeriesWriter w(d.csv(), {"time", "step", "v"});
    w.row({0.0, 0, 1.0 / 3.0});
    w.row({0.5, 10, NAN});
  }
  write_file_atomic(d.csv(), read_file(d.csv()) + "1.0,2");  // a row being written: skipped
  const SeriesTable t = read_series(d.csv());
  EXPECT_EQ(t.columns, (std::vector<std::string>{"time", "step", "v"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][2], 1.0 / 3.0);
  EXPECT_TRUE(std::isnan(t.rows[1][2]));
  EXPECT_EQ(t.values("step"), (std::vector<double>{0, 10}));
  EXPECT_EQ(t.column("nope"), -1);
  EXPECT_THROW(t.values("nope"), std::runtime_error);
}

TEST(IoSeries, ReadsLinesEndingInCrLf) {
  // (a series.csv saved again by a spreadsheet or a Windows editor)
  TempDir d;
  write_file_atomic(d.csv(), "time,v\r\n0,1.5\r\n0.5,2\r\n");
  const SeriesTable t = read_series(d.csv());
  EXPECT_EQ(t.columns, (std::vector<std::string>{"time", "v"}));
  EXPECT_EQ(t.values("v"), (std::vector<double>{1.5, 2}));
}

TEST(IoSeries, ReadErrorsNameFileAndLine) {
  TempDir d;
  auto message = [&](const std::string& text) {
    write_file_atomic(d.csv(), text);
    try {
      read_series(d.csv());
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("a,b\n1,2\n3\n").find("series.csv:3: 1 values, the header has 2 columns"), std::string::npos);
  EXPECT_NE(message("a,b\n1,x\n").find("series.csv:2: column 'b': 'x' is not a number"), std::string::npos);
  EXPECT_NE(message("").find("empty file"), std::string::npos);
  EXPECT_THROW(read_series(d.csv() + ".missing"), std::runtime_error);
}

TEST(IoSeries, ReadRefusesRowsOutOfOrder) {
  // (a run writes its rows in order; a row whose time or step goes back is a damaged or edited
  // file: it had been read, and computed on, without a word)
  TempDir d;
  auto message = [&](const std::string& text) {
    write_file_atomic(d.csv(), text);
    try {
      read_series(d.csv());
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string back = message("step,time,v\n0,0,1\n10,0.5,2\n20,0.25,3\n30,0.75,4\n");
  EXPECT_NE(back.find("series.csv:4: time 0.25 s is before line 3's 0.5 s: expected the rows in time order"),
            std::string::npos)
      << back;
  EXPECT_NE(back.find("out of order"), std::string::npos) << back;
  const std::string step_back = message("step,time,v\n0,0,1\n10,0.5,2\n5,0.6,3\n");
  EXPECT_NE(step_back.find("series.csv:4: step 5 is before line 3's 10: expected the rows in step order"),
            std::string::npos)
      << step_back;
  const std::string twice = message("step,time,v\n0,0,1\n10,0.5,2\n\n10,0.5,2\n");
  EXPECT_NE(twice.find("series.csv:5: step 10 repeats line 3's 10"), std::string::npos) << twice;
  // A time without a step column is checked alone; files with neither are not checked.
  EXPECT_NE(message("time,v\n1,1\n0.5,2\n").find("series.csv:3: time 0.5 s is before line 2's 1 s"),
            std::string::npos);
  EXPECT_EQ(message("a,v\n1,1\n0.5,2\n"), "no error");
  EXPECT_EQ(message("time,v\n0,1\n0,2\n"), "no error");  // (an equal time is no step back)
  EXPECT_EQ(message("step,time,v\n0,nan,1\n10,0.5,2\n"), "no error");  // (nan: the reader of the column's)
}

TEST(IoSeries, RestartedSeriesReadsInOrder) {
  // A restart from the checkpoint at step 20 of a run that had got to step 40: the rows after
  // 20 are dropped, and the resumed run's rows follow in order.
  TempDir d;
  {
    SeriesWriter w(d.csv(), {"time", "step", "v"});
    for (int s = 0; s <= 40; s += 10) w.row({1e-3 * s, double(s), 1.0});
  }
  {
    SeriesWriter w(d.csv(), {"time", "step", "v"}, true, 20);
    for (int s = 30; s <= 60; s += 10) w.row({1e-3 * s, double(s), 2.0});
  }
  const SeriesTable t = read_series(d.csv());
  EXPECT_EQ(t.values("step"), (std::vector<double>{0, 10, 20, 30, 40, 50, 60}));
}

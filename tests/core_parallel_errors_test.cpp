// ParallelErrors: an exception inside an OpenMP region reaches the caller after the region
// (instead of std::terminate), the first one kept.
#include <gtest/gtest.h>

#include <new>
#include <stdexcept>
#include <vector>

#include "core/parallel_errors.hpp"

using pfsph::ParallelErrors;

TEST(ParallelErrors, AnExceptionInARegionIsRethrownAfterIt) {
  ParallelErrors errors;
  std::vector<int> done(1000, 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (long k = 0; k < 1000; ++k) {
    errors.run([&] {
      if (k % 100 == 7) throw std::bad_alloc();
      done[std::size_t(k)] = 1;
    });
  }
  EXPECT_THROW(errors.rethrow(), std::bad_alloc);
  int n = 0;
  for (const int d : done) n += d;
  EXPECT_LT(n, 1000);  // the work after a failure is skipped (the threads' buffers may be half grown)
  EXPECT_GE(n, 7);     // (the work before the first failure ran)
}

TEST(ParallelErrors, NothingThrownNothingRethrown) {
  ParallelErrors errors;
  long sum = 0;
#pragma omp parallel for reduction(+ : sum)
  for (long k = 0; k < 100; ++k) errors.run([&] { sum += k; });
  EXPECT_NO_THROW(errors.rethrow());
  EXPECT_EQ(sum, 4950);
}

TEST(ParallelErrors, TheFirstIsKeptAndLaterWorkSkipped) {
  ParallelErrors errors;
  bool ran = false;
  errors.run([] { throw std::runtime_error("first"); });
  errors.run([&] { ran = true; throw std::logic_error("second"); });
  EXPECT_FALSE(ran);
  try {
    errors.rethrow();
    FAIL() << "nothing rethrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "first");
  }
}

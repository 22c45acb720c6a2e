// Kernels (spec §2): normalisation, derivative, force-shape continuity; EOS.
#include <gtest/gtest.h>

#include <cmath>

#include "physics/eos.hpp"
#include "physics/kernels.hpp"
#include "physics/pairwise_force.hpp"

using namespace pfsph;

TEST(WendlandC2, IntegratesToOneOverSpace) {
  const double h = 1.71e-4;
  const auto W = WendlandC2::make(h);
  // Radial integral 4 pi \int_0^h r^2 W dr by Simpson's rule.
  const int n = 2000;
  double s = 0;
  for (int k = 0; k <= n; ++k) {
    const double r = h * k / n;
    const double f = 4 * kPi * r * r * W.W(float(r));
    s += (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2)) * f;
  }
  s *= h / n / 3;
  EXPECT_NEAR(s, 1.0, 1e-5);
}

TEST(WendlandC2, DerivativeMatchesFiniteDifference) {
  const double h = 6.84e-4;
  const auto W = WendlandC2::make(h);
  for (double q : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    const double r = q * h, e = 1e-4 * h;
    const double fd = (double(W.W(float(r + e))) - double(W.W(float(r - e)))) / (2 * e);
    EXPECT_NEAR(W.dWdr(float(r)), fd, 2e-3 * std::abs(fd)) << "q=" << q;
  }
  EXPECT_EQ(W.W(float(h * 1.0001)), 0.0f);
  EXPECT_EQ(W.dWdr(float(h * 1.0001)), 0.0f);
  EXPECT_LE(W.dWdr(float(0.5 * h)), 0.0f);
  for (double q : {0.05, 0.4, 0.95})
    EXPECT_NEAR(W.dWdr_over_r(float(q * h)), W.dWdr(float(q * h)) / float(q * h),
                1e-5 * std::abs(W.dWdr(float(q * h)) / float(q * h)));
}

TEST(ForceSpline, ContinuousAndScaled) {
  const double H = 1.0;
  const auto S = ForceSpline::make(H);
  EXPECT_FLOAT_EQ(S.eval(0.0f), 1.0f);
  // Break point q = 1 at r = H/2, support end at r = H.
  EXPECT_NEAR(S.eval(0.5f - 1e-6f), S.eval(0.5f + 1e-6f), 1e-5);
  EXPECT_NEAR(S.eval(0.5f), 0.25f, 1e-6);
  EXPECT_EQ(S.eval(1.0f), 0.0f);
}

TEST(PairwiseForce, PiecewiseCubicEqualsTheTwoSplines) {
  const double h = 1.71e-4;
  const auto pf = PairwiseForce::make(h);
  for (int k = 0; k <= 2000; ++k) {
    const float r = float(1.1 * h * k / 2000.0);
    ASSERT_NEAR(pf.shape(r), pf.shape_reference(r), 1e-5f) << "r/h = " << r / h;  // of 7 at r = 0
  }
}

TEST(PairwiseForce, RepulsiveShortAttractiveLong) {
  const double h = 1.71e-4;
  const auto pf = PairwiseForce::make(h);
  EXPECT_GT(pf.shape(float(0.1 * h)), 0.0f);  // A W~(h/2) dominates: repulsion
  EXPECT_LT(pf.shape(float(0.7 * h)), 0.0f);  // only B W~(h) left: attraction
  EXPECT_EQ(pf.shape(float(1.01 * h)), 0.0f);
  // At r = 0: A + B = 7.
  EXPECT_FLOAT_EQ(pf.shape(0.0f), 7.0f);
}

TEST(TaitEOS, MatchesFormula) {
  const auto e7 = TaitEOS::make(1000, 2.5, 7);
  EXPECT_NEAR(e7.P0, 2.5 * 2.5 * 1000 / 7, 1e-12);
  EXPECT_NEAR(e7.pressure(1010), e7.P0 * (std::pow(1.01, 7) - 1), 1e-9);
  const auto e3 = TaitEOS::make(1000, 4.5, 3);
  EXPECT_NEAR(e3.pressure(990), e3.P0 * (std::pow(0.99, 3) - 1), 1e-9);
  EXPECT_EQ(e3.pressure(1000), 0.0);
  // A floor raises only what lies below it.
  const auto f = TaitEOS::make(1000, 2.0, 7, 0.0);
  EXPECT_EQ(f.pressure(300), 0.0);
  EXPECT_LT(f.tait(300), -500.0);
  EXPECT_EQ(f.pressure(1010), f.tait(1010));
}

// The core's own sin, cos and atan2 (bipedpbc/math.hpp) against glibc's long double functions
// (64-bit significands with their own exact reduction): the error in ulps of the double result,
// and the C standard's special cases.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "bipedpbc/math.hpp"

namespace bipedpbc::test {
namespace {

// |got - exact| in units of the spacing of doubles at exact.
double ulps(double got, long double exact) {
  const double e = static_cast<double>(exact);
  const double spacing = std::nextafter(std::fabs(e), INFINITY) - std::fabs(e);
  return static_cast<double>(std::fabs(static_cast<long double>(got) - exact) / spacing);
}

struct Worst {
  double sin = 0, cos = 0;
};

Worst sincos_errors(double lo, double hi, int count, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pick(lo, hi);
  Worst w;
  for (int i = 0; i < count; ++i) {
    const double x = pick(rng);
    double s, c;
    math::sincos(x, s, c);
    w.sin = std::max(w.sin, ulps(s, sinl(x)));
    w.cos = std::max(w.cos, ulps(c, cosl(x)));
  }
  return w;
}

TEST(Math, SinAndCosAreWithinOneUlp) {
  std::mt19937_64 rng(7);
  for (const double range : {1e-6, 0.7, 3.2, 40.0, math::kReductionLimit}) {
    const Worst w = sincos_errors(-range, range, 200000, rng);
    EXPECT_LT(w.sin, 1.0) << "|x| <= " << range;
    EXPECT_LT(w.cos, 1.0) << "|x| <= " << range;
    std::printf("|x| <= %g: largest error sin %.3f, cos %.3f ulp\n", range, w.sin, w.cos);
  }
}

TEST(Math, SinAndCosAreWithinOneUlpNearMultiplesOfHalfPi) {
  // Where sin or cos is near 0 the reduction's cancellation is at its worst.
  Worst w;
  for (int k = -200; k <= 200; ++k) {
    double x = static_cast<double>(k * (M_PIl / 2));
    for (int step = 0; step < 40; ++step, x = std::nextafter(x, INFINITY)) {
      double s, c;
      math::sincos(x, s, c);
      w.sin = std::max(w.sin, ulps(s, sinl(x)));
      w.cos = std::max(w.cos, ulps(c, cosl(x)));
    }
  }
  EXPECT_LT(w.sin, 1.0);
  EXPECT_LT(w.cos, 1.0);
}

TEST(Math, SinAndCosSpecialValues) {
  double s, c;
  math::sincos(-0.0, s, c);
  EXPECT_TRUE(s == 0.0 && std::signbit(s));
  EXPECT_EQ(c, 1.0);
  math::sincos(1e-300, s, c);
  EXPECT_EQ(s, 1e-300);
  EXPECT_EQ(c, 1.0);
  for (const double bad : {NAN, INFINITY, -INFINITY}) {
    math::sincos(bad, s, c);
    EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << bad;
  }
  math::sincos(1e22, s, c);  // beyond the reduction: the C library's answer
  EXPECT_EQ(s, std::sin(1e22));
  EXPECT_EQ(c, std::cos(1e22));
}

TEST(Math, SinAndCosOfManyAnglesAreTheSingleAnglesBits) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> angle(-7.0, 7.0);
  std::vector<double> x(1001);
  for (double& v : x) v = angle(rng);
  x[0] = -0.0;
  x[1] = 1e-300;
  x[2] = 0x1.921fb54442d18p-1;  // pi/4
  x[3] = -0x1.921fb54442d19p-1;
  x[4] = 3e4;
  for (const int n : {1, 2, 5, 7, 1001}) {
    std::vector<double> s(n), c(n);
    math::sincos(x.data(), s.data(), c.data(), n);
    for (int i = 0; i < n; ++i) {
      double s1, c1;
      math::sincos(x[i], s1, c1);
      ASSERT_EQ(std::memcmp(&s1, &s[i], sizeof s1), 0) << n << " angles, sin(" << x[i] << ")";
      ASSERT_EQ(std::memcmp(&c1, &c[i], sizeof c1), 0) << n << " angles, cos(" << x[i] << ")";
    }
  }
  // One angle beyond the reduction or not a number: each angle as on its own.
  const double mixed[] = {0.3, 1e22, NAN, -2.0, INFINITY};
  double s[5], c[5];
  math::sincos(mixed, s, c, 5);
  EXPECT_EQ(s[1], std::sin(1e22));
  EXPECT_TRUE(std::isnan(s[2]) && std::isnan(c[4]));
  for (const int i : {0, 3}) {
    double s1, c1;
    math::sincos(mixed[i], s1, c1);
    EXPECT_EQ(s1, s[i]);
    EXPECT_EQ(c1, c[i]);
  }
}

TEST(Math, Atan2IsWithinOneUlp) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), exponent(-30.0, 30.0);
  double worst = 0;
  for (int i = 0; i < 400000; ++i) {
    const double y = unit(rng) * std::exp2(exponent(rng) * (i % 4 == 0)),
                 x = unit(rng) * std::exp2(exponent(rng) * (i % 4 == 1));
    worst = std::max(worst, ulps(math::atan2(y, x), atan2l(y, x)));
  }
  EXPECT_LT(worst, 1.0);
  std::printf("atan2: largest error %.3f ulp\n", worst);
}

TEST(Math, Atan2IsWithinOneUlpForHugeAndTinyOperands) {
  // Both operands near an end of the range (their quotient's residual would over- or underflow
  // unscaled), or far apart (the quotient itself near an end).
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> unit(0.5, 1.0), exponent(-1070.0, 1020.0), near(-3.0, 3.0);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double ey = std::floor(exponent(rng));
    const double ex = i % 2 ? std::floor(exponent(rng)) : std::min(1020.0, std::max(-1070.0, ey + std::floor(near(rng))));
    const double y = (i % 4 < 2 ? -1 : 1) * unit(rng) * std::exp2(ey), x = (i % 3 ? 1 : -1) * unit(rng) * std::exp2(ex);
    worst = std::max(worst, ulps(math::atan2(y, x), atan2l(y, x)));
  }
  EXPECT_LT(worst, 1.0);
  // Two the old guard got wrong by 1.3 ulp (both operands beyond 2^900, both below 2^-900).
  EXPECT_LT(ulps(math::atan2(0x1.0a29289b6ef7bp+999, 0x1.0042633530f34p+1000),
                 atan2l(0x1.0a29289b6ef7bp+999L, 0x1.0042633530f34p+1000L)), 1.0);
  EXPECT_LT(ulps(math::atan2(0x1.09900c2599b7ep-906, 0x1.0004227ed1a3ep-905),
                 atan2l(0x1.09900c2599b7ep-906L, 0x1.0004227ed1a3ep-905L)), 1.0);
}

TEST(Math, Atan2SpecialValuesAreTheCStandards) {
  const double values[] = {0.0, -0.0, 1.0, -1.0, 1e-310, -3.5, INFINITY, -INFINITY};
  for (const double y : values)
    for (const double x : values) {
      if (std::isfinite(x) && std::isfinite(y) && x != 0 && y != 0) continue;  // not a special case
      const double got = math::atan2(y, x), want = std::atan2(y, x);
      EXPECT_EQ(got, want) << "atan2(" << y << ", " << x << ")";
      EXPECT_EQ(std::signbit(got), std::signbit(want)) << "atan2(" << y << ", " << x << ")";
    }
  EXPECT_TRUE(std::isnan(math::atan2(NAN, 1.0)));
  EXPECT_TRUE(std::isnan(math::atan2(1.0, NAN)));
}

}  // namespace
}  // namespace bipedpbc::test

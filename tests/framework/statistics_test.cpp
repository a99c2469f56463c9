// Pearson's r and its p-value against cases computed by hand (closed forms of Student's t for 1
// and 3 degrees of freedom), and the mean and spread over seeds.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "prefmarl/core/statistics.hpp"

namespace prefmarl {
namespace {

TEST(Statistics, PearsonMatchesHandComputedCases) {
  // n = 5: r = 6 / sqrt(10 * 6) = 0.7746; t = r sqrt(3 / (1 - r^2)) = 2.1213; for 3 degrees of
  // freedom the two-sided p = 1 - (2 / pi) (atan(t / sqrt 3) + (t / sqrt 3) / (1 + t^2 / 3)).
  const std::vector<double> x = {1, 2, 3, 4, 5}, y = {2, 4, 5, 4, 5};
  const Correlation c = PearsonCorrelation(x, y);
  EXPECT_EQ(c.n, 5u);
  EXPECT_NEAR(c.r, 6.0 / std::sqrt(60.0), 1e-12);
  const double t = c.r * std::sqrt(3.0 / (1.0 - c.r * c.r)), u = t / std::sqrt(3.0);
  EXPECT_NEAR(c.p_value, 1.0 - 2.0 / std::numbers::pi * (std::atan(u) + u / (1.0 + u * u)), 1e-10);
  EXPECT_NEAR(c.p_value, 0.124027, 1e-6);
  // n = 3, r = 0.5: t = 1 / sqrt 3, one degree of freedom: p = 1 - (2 / pi) atan(t) = 2 / 3.
  const std::vector<double> a = {1, 2, 3}, b = {1, 3, 2};
  EXPECT_NEAR(PearsonCorrelation(a, b).r, 0.5, 1e-12);
  EXPECT_NEAR(PearsonCorrelation(a, b).p_value, 2.0 / 3.0, 1e-10);
  // A perfect negative line, and a sample without spread.
  const std::vector<double> down = {3, 2, 1};
  EXPECT_NEAR(PearsonCorrelation(a, down).r, -1.0, 1e-12);
  EXPECT_EQ(PearsonCorrelation(a, down).p_value, 0.0);
  const std::vector<double> flat = {2, 2, 2};
  EXPECT_TRUE(std::isnan(PearsonCorrelation(a, flat).r));
  EXPECT_EQ(PearsonCorrelation(a, flat).p_value, 1.0);
}

TEST(Statistics, IncompleteBetaAndMeanStd) {
  // I_x(1, 1) = x; I_x(a, 1) = x^a; I_x(1, b) = 1 - (1 - x)^b; symmetry I_x(a, b) = 1 - I_{1-x}(b, a).
  EXPECT_NEAR(RegularizedIncompleteBeta(1, 1, 0.3), 0.3, 1e-12);
  EXPECT_NEAR(RegularizedIncompleteBeta(2.5, 1, 0.7), std::pow(0.7, 2.5), 1e-12);
  EXPECT_NEAR(RegularizedIncompleteBeta(1, 4, 0.2), 1 - std::pow(0.8, 4), 1e-12);
  EXPECT_NEAR(RegularizedIncompleteBeta(3, 7, 0.4), 1 - RegularizedIncompleteBeta(7, 3, 0.6), 1e-12);
  const std::vector<double> v = {1, 2, 3, 4};
  const MeanStd m = MeanAndStd(v);
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(m.std, std::sqrt(5.0 / 3.0), 1e-12);
  EXPECT_EQ(MeanAndStd(std::vector<double>{7}).std, 0.0);
}

TEST(Statistics, StudentQuantileAndIntervalOverSeeds) {
  // Tabulated two-sided 95 % quantiles.
  EXPECT_NEAR(StudentT975(1), 12.7062, 1e-3);
  EXPECT_NEAR(StudentT975(2), 4.3027, 1e-3);
  EXPECT_NEAR(StudentT975(10), 2.2281, 1e-3);
  EXPECT_NEAR(StudentT975(1000), 1.9623, 1e-3);
  const std::vector<double> seeds = {0.90, 0.92, 0.94};
  const MeanInterval m = MeanWithInterval95(seeds);
  EXPECT_NEAR(m.mean, 0.92, 1e-12);
  EXPECT_NEAR(m.high - m.mean, 4.3027 * 0.02 / std::sqrt(3.0), 1e-4);
  EXPECT_NEAR(m.mean - m.low, m.high - m.mean, 1e-12);
  const MeanInterval one = MeanWithInterval95(std::vector<double>{0.5});
  EXPECT_EQ(one.low, 0.5);
  EXPECT_EQ(one.high, 0.5);
}

}  // namespace
}  // namespace prefmarl

// Small statistics for reports: mean and spread over seeds, and Pearson's correlation with its
// two-sided p-value (paper Table IV).
#pragma once

#include <cstddef>
#include <span>

namespace prefmarl {

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;  // sample standard deviation (n - 1); 0 for fewer than 2 values
  std::size_t n = 0;
};
MeanStd MeanAndStd(std::span<const double> values);

struct Correlation {
  std::size_t n = 0;
  double r = 0.0;        // Pearson's r; NaN when either sample has no spread or n < 2
  double p_value = 1.0;  // two-sided, against r = 0, from Student's t with n - 2 degrees of freedom
};
// x and y of the same length.
Correlation PearsonCorrelation(std::span<const double> x, std::span<const double> y);

// The mean of `values` with its 95 % interval, mean -+ t s / sqrt(n) (Student's t with n - 1 degrees
// of freedom: few seeds give wide intervals); low = high = mean for fewer than 2 values.
struct MeanInterval {
  double mean = 0.0, low = 0.0, high = 0.0;
  std::size_t n = 0;
};
MeanInterval MeanWithInterval95(std::span<const double> values);

// The two-sided 95 % quantile of Student's t with `df` >= 1 degrees of freedom (12.706 for 1).
double StudentT975(double df);

// The regularized incomplete beta function I_x(a, b), a, b > 0, x in [0, 1].
double RegularizedIncompleteBeta(double a, double b, double x);

}  // namespace prefmarl

#include "prefmarl/core/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

// The continued fraction of I_x(a, b) (modified Lentz), convergent for x < (a + 1) / (a + b + 2).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEpsilon = 1e-15;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  d = 1.0 / (std::abs(d) < kTiny ? kTiny : d);
  double f = d;
  for (int m = 1; m <= 500; ++m) {
    for (const bool even : {true, false}) {
      const double numerator = even ? m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m))
                                    : -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
      d = 1.0 + numerator * d;
      d = 1.0 / (std::abs(d) < kTiny ? kTiny : d);
      c = 1.0 + numerator / c;
      if (std::abs(c) < kTiny) c = kTiny;
      const double delta = c * d;
      f *= delta;
      if (!even && std::abs(delta - 1.0) < kEpsilon) return f;
    }
  }
  return f;
}

}  // namespace

MeanStd MeanAndStd(std::span<const double> values) {
  MeanStd out;
  out.n = values.size();
  if (values.empty()) return out;
  for (double v : values) out.mean += v;
  out.mean /= static_cast<double>(values.size());
  if (values.size() < 2) return out;
  double sq = 0.0;
  for (double v : values) sq += (v - out.mean) * (v - out.mean);
  out.std = std::sqrt(sq / static_cast<double>(values.size() - 1));
  return out;
}

double RegularizedIncompleteBeta(double a, double b, double x) {
  if (!(a > 0.0 && b > 0.0 && x >= 0.0 && x <= 1.0)) {
    throw Error("RegularizedIncompleteBeta: needs a, b > 0 and x in [0, 1]");
  }
  if (x == 0.0 || x == 1.0) return x;
  const double log_front = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  // The fraction converges fast on one side of the mean; the symmetry I_x(a,b) = 1 - I_{1-x}(b,a) covers the other.
  if (x < (a + 1.0) / (a + b + 2.0)) return std::exp(log_front) * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - std::exp(log_front) * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

Correlation PearsonCorrelation(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) throw Error("PearsonCorrelation: samples of different sizes");
  Correlation out;
  out.n = x.size();
  out.r = std::numeric_limits<double>::quiet_NaN();
  if (out.n < 2) return out;
  const MeanStd mx = MeanAndStd(x), my = MeanAndStd(y);
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t k = 0; k < out.n; ++k) {
    sxy += (x[k] - mx.mean) * (y[k] - my.mean);
    sxx += (x[k] - mx.mean) * (x[k] - mx.mean);
    syy += (y[k] - my.mean) * (y[k] - my.mean);
  }
  if (sxx <= 0.0 || syy <= 0.0) return out;
  out.r = std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
  const double df = static_cast<double>(out.n) - 2.0;
  if (df <= 0.0) return out;
  const double r2 = out.r * out.r;
  // t = r sqrt(df / (1 - r^2)); the two-sided tail of Student's t is I_{df / (df + t^2)}(df / 2, 1 / 2).
  out.p_value = r2 >= 1.0 ? 0.0 : RegularizedIncompleteBeta(df / 2.0, 0.5, (1.0 - r2));
  return out;
}

double StudentT975(double df) {
  if (!(df >= 1.0)) throw Error("StudentT975: degrees of freedom must be >= 1");
  // The two-sided tail P(|T| > t) = I_{df / (df + t^2)}(df / 2, 1 / 2) falls as t grows: bisect for 0.05.
  double lo = 0.0, hi = 1000.0;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.5 * (lo + hi);
    (RegularizedIncompleteBeta(df / 2.0, 0.5, df / (df + t * t)) > 0.05 ? lo : hi) = t;
  }
  return 0.5 * (lo + hi);
}

MeanInterval MeanWithInterval95(std::span<const double> values) {
  const MeanStd m = MeanAndStd(values);
  MeanInterval out{m.mean, m.mean, m.mean, m.n};
  if (m.n < 2) return out;
  const double half = StudentT975(static_cast<double>(m.n - 1)) * m.std / std::sqrt(static_cast<double>(m.n));
  out.low = m.mean - half;
  out.high = m.mean + half;
  return out;
}

}  // namespace prefmarl

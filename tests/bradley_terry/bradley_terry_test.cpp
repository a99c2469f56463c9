// FitBradleyTerry: recovery of known scores, standard errors against closed forms and the spread
// over repeated samples, the likelihood equations at the optimum, the ridge term, the data for
// which no maximum-likelihood estimate exists, malformed input, and a fit of 50,000 items.
#include <gtest/gtest.h>

#include <cmath>

#include "prefmarl/core/bradley_terry.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/random.hpp"
#include "prefmarl/testing/bt_problems.hpp"

namespace prefmarl {
namespace {

using testing::BtWinProbability;
using testing::SampleAllPairs;

// d log-likelihood / d s_i minus the ridge term's derivative: zero at the optimum for free items.
std::vector<double> ObjectiveGradient(const BtFitSummary& fit, const std::vector<BtComparison>& comparisons,
                                      double l2_penalty) {
  std::vector<double> gradient(fit.scores.size(), 0.0);
  for (const BtComparison& c : comparisons) {
    const double lose = c.count * (1.0 - BtWinProbability(fit.scores[c.winner] - fit.scores[c.loser]));
    gradient[c.winner] += lose;
    gradient[c.loser] -= lose;
  }
  for (std::size_t i = 0; i < gradient.size(); ++i) gradient[i] -= l2_penalty * fit.scores[i];
  return gradient;
}

double MaxFreeGradient(const BtFitSummary& fit, const std::vector<BtComparison>& comparisons, double l2_penalty) {
  const std::vector<double> gradient = ObjectiveGradient(fit, comparisons, l2_penalty);
  double largest = 0.0;
  for (std::size_t i = 0; i < gradient.size(); ++i) {
    if (static_cast<int32_t>(i) != fit.reference) largest = std::max(largest, std::abs(gradient[i]));
  }
  return largest;
}

std::string FitError(int32_t num_items, const std::vector<BtComparison>& comparisons, const BtFitOptions& options = {}) {
  try {
    FitBradleyTerry(num_items, comparisons, options);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BradleyTerry, RecoversKnownScoresWithinThreeStandardErrors) {
  const std::vector<double> truth = {0.4, 1.2, -0.1, 2.0, -0.8, 0.7};
  Rng rng(7);
  const auto comparisons = SampleAllPairs(truth, 150, rng);
  const BtFitSummary fit = FitBradleyTerry(6, comparisons, {});
  ASSERT_TRUE(fit.converged) << fit.FullReport();
  ASSERT_EQ(fit.scores.size(), 6u);
  ASSERT_EQ(fit.standard_errors.size(), 6u);
  EXPECT_EQ(fit.scores[0], 0.0);
  EXPECT_EQ(fit.standard_errors[0], 0.0);
  for (int i = 1; i < 6; ++i) {
    const double expected = truth[i] - truth[0];
    EXPECT_GT(fit.standard_errors[i], 0.05) << i;
    EXPECT_LT(fit.standard_errors[i], 0.3) << i;
    EXPECT_LT(std::abs(fit.scores[i] - expected), 3.0 * fit.standard_errors[i])
        << "item " << i << ": " << fit.scores[i] << " vs " << expected << " +- " << fit.standard_errors[i];
  }
}

TEST(BradleyTerry, StandardErrorsMatchTheSpreadOverRepeatedSamples) {
  const std::vector<double> truth = {0.0, 0.9, -0.6, 0.3};
  constexpr int kRepeats = 200;
  std::vector<double> sum(4, 0.0), sum_squares(4, 0.0), mean_error(4, 0.0);
  for (int r = 0; r < kRepeats; ++r) {
    Rng rng(DeriveSeed(11, r));
    const BtFitSummary fit = FitBradleyTerry(4, SampleAllPairs(truth, 60, rng), {});
    for (int i = 1; i < 4; ++i) {
      sum[i] += fit.scores[i];
      sum_squares[i] += fit.scores[i] * fit.scores[i];
      mean_error[i] += fit.standard_errors[i] / kRepeats;
    }
  }
  for (int i = 1; i < 4; ++i) {
    const double mean = sum[i] / kRepeats;
    const double spread = std::sqrt((sum_squares[i] - kRepeats * mean * mean) / (kRepeats - 1));
    // With 200 samples the spread is known to about 5 %; the mean is unbiased to well within it.
    EXPECT_NEAR(spread / mean_error[i], 1.0, 0.2) << "item " << i << ": spread " << spread << ", se " << mean_error[i];
    EXPECT_NEAR(mean, truth[i], 3.0 * spread / std::sqrt(kRepeats)) << i;
  }
}

TEST(BradleyTerry, TwoItemsMatchTheClosedForm) {
  // a beats b 30 times and loses 10: s_b = log(10 / 30), se = sqrt(1/30 + 1/10).
  const std::vector<BtComparison> comparisons = {{0, 1, 30.0}, {1, 0, 10.0}};
  const BtFitSummary fit = FitBradleyTerry(2, comparisons, {});
  ASSERT_TRUE(fit.converged);
  EXPECT_NEAR(fit.scores[1], std::log(10.0 / 30.0), 1e-6);
  EXPECT_NEAR(fit.standard_errors[1], std::sqrt(1.0 / 30.0 + 1.0 / 10.0), 1e-6);
  EXPECT_NEAR(fit.log_likelihood, 30.0 * std::log(0.75) + 10.0 * std::log(0.25), 1e-9);
  EXPECT_EQ(fit.total_count, 40.0);

  BtFitOptions options;
  options.reference = 1;
  const BtFitSummary moved = FitBradleyTerry(2, comparisons, options);
  EXPECT_NEAR(moved.scores[0], std::log(3.0), 1e-6);
  EXPECT_EQ(moved.scores[1], 0.0);
  EXPECT_NEAR(moved.standard_errors[0], fit.standard_errors[1], 1e-6);
}

TEST(BradleyTerry, ScoresSolveTheLikelihoodEquations) {
  // At the optimum every item's observed wins equal its expected wins.
  const std::vector<BtComparison> comparisons = testing::RandomComparisons(7, 400, 3).comparisons;
  const BtFitSummary fit = FitBradleyTerry(7, comparisons, {});
  ASSERT_TRUE(fit.converged);
  EXPECT_LT(MaxFreeGradient(fit, comparisons, 0.0), 1e-6 * fit.total_count) << fit.FullReport();
  EXPECT_EQ(fit.num_comparisons, 400);
  EXPECT_LT(fit.num_pairs, 400);  // repeated pairs were merged
}

TEST(BradleyTerry, LogLikelihoodEqualsADirectComputation) {
  const std::vector<BtComparison> comparisons = {{0, 1, 3.0}, {1, 0, 1.0}, {1, 2, 2.0}, {2, 1, 2.5},
                                                 {2, 0, 1.0}, {0, 2, 4.0}, {0, 1, 1.0}, {3, 0, 2.0},
                                                 {0, 3, 1.0}, {3, 2, 0.0}};
  const BtFitSummary fit = FitBradleyTerry(4, comparisons, {});
  double direct = 0.0, total = 0.0;
  for (const BtComparison& c : comparisons) {
    direct += c.count * std::log(BtWinProbability(fit.scores[c.winner] - fit.scores[c.loser]));
    total += c.count;
  }
  EXPECT_NEAR(fit.log_likelihood, direct, 1e-12 * std::abs(direct));
  EXPECT_EQ(fit.total_count, total);
  EXPECT_NEAR(fit.mean_nll, -direct / total, 1e-12);
  // Any other scores give a lower likelihood.
  EXPECT_LT(fit.log_likelihood, 0.0);
  double perturbed = 0.0;
  for (const BtComparison& c : comparisons) {
    perturbed += c.count * std::log(BtWinProbability(fit.scores[c.winner] + (c.winner == 2 ? 0.05 : 0.0) -
                                                   fit.scores[c.loser] - (c.loser == 2 ? 0.05 : 0.0)));
  }
  EXPECT_LT(perturbed, fit.log_likelihood);
}

TEST(BradleyTerry, RepeatedComparisonsCountLikeOneWithTheirSum) {
  const std::vector<BtComparison> split = {{0, 1}, {0, 1}, {1, 0}, {1, 2}, {2, 1}, {2, 0}, {0, 2}, {0, 2}, {0, 2}};
  const std::vector<BtComparison> counted = {{0, 2, 3.0}, {2, 1}, {1, 2}, {1, 0}, {0, 1, 2.0}, {2, 0}};
  const BtFitSummary a = FitBradleyTerry(3, split, {});
  const BtFitSummary b = FitBradleyTerry(3, counted, {});
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.scores[i], b.scores[i], 1e-9) << i;
    EXPECT_NEAR(a.standard_errors[i], b.standard_errors[i], 1e-9) << i;
  }
  EXPECT_NEAR(a.log_likelihood, b.log_likelihood, 1e-9);
}

TEST(BradleyTerry, BothLinearSolversReachTheSameOptimum) {
  const std::vector<double> truth = {0.0, 0.8, -0.3, 1.1, -0.9};
  Rng rng(5);
  const auto comparisons = SampleAllPairs(truth, 40, rng);
  BtFitOptions options;
  options.linear_solver = BtLinearSolver::kSparseCholesky;
  const BtFitSummary cholesky = FitBradleyTerry(5, comparisons, options);
  options.linear_solver = BtLinearSolver::kConjugateGradients;
  const BtFitSummary gradients = FitBradleyTerry(5, comparisons, options);
  ASSERT_TRUE(cholesky.converged && gradients.converged);
  EXPECT_NE(cholesky.solver_report.find("SPARSE_NORMAL_CHOLESKY"), std::string::npos) << cholesky.solver_report;
  EXPECT_NE(gradients.solver_report.find("CGNR"), std::string::npos) << gradients.solver_report;
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(cholesky.scores[i], gradients.scores[i], 1e-6) << i;
}

TEST(BradleyTerry, RidgeFitsSeparableDataAndShrinksTheScores) {
  // 0 beats 1 beats 2, always: without a ridge term the scores run off to infinity.
  const std::vector<BtComparison> comparisons = {{0, 1, 5.0}, {1, 2, 5.0}};
  const std::string error = FitError(3, comparisons);
  EXPECT_NE(error.find("item 0 only ever wins"), std::string::npos) << error;
  EXPECT_NE(error.find("item 2 only ever loses"), std::string::npos) << error;

  BtFitOptions options;
  options.l2_penalty = 0.5;
  const BtFitSummary fit = FitBradleyTerry(3, comparisons, options);
  ASSERT_TRUE(fit.converged);
  EXPECT_LT(fit.scores[1], 0.0);
  EXPECT_LT(fit.scores[2], fit.scores[1]);
  EXPECT_LT(MaxFreeGradient(fit, comparisons, 0.5), 1e-6);
  for (int i = 1; i < 3; ++i) EXPECT_GT(fit.standard_errors[i], 0.0);

  options.l2_penalty = 5.0;
  const BtFitSummary stronger = FitBradleyTerry(3, comparisons, options);
  EXPECT_LT(std::abs(stronger.scores[2]), std::abs(fit.scores[2]));
  EXPECT_LT(MaxFreeGradient(stronger, comparisons, 5.0), 1e-6);
}

TEST(BradleyTerry, AnUncomparedItemWithRidgeScoresZero) {
  BtFitOptions options;
  options.l2_penalty = 4.0;
  const BtFitSummary fit = FitBradleyTerry(3, std::vector<BtComparison>{{0, 1}, {1, 0}}, options);
  EXPECT_EQ(fit.scores[2], 0.0);
  EXPECT_NEAR(fit.standard_errors[2], 0.5, 1e-12);  // 1 / sqrt(l2)
  EXPECT_NEAR(fit.scores[1], 0.0, 1e-9);            // one win each way: no preference
}

TEST(BradleyTerry, ASingleItemNeedsNoComparison) {
  const BtFitSummary fit = FitBradleyTerry(1, {}, {});
  EXPECT_EQ(fit.scores, std::vector<double>{0.0});
  EXPECT_EQ(fit.standard_errors, std::vector<double>{0.0});
  EXPECT_TRUE(fit.converged);
  EXPECT_EQ(fit.iterations, 0);
}

TEST(BradleyTerry, DisconnectedGroupsAreNamed) {
  const std::string error = FitError(5, {{0, 1}, {1, 0}, {2, 3}, {3, 2}, {3, 4}, {4, 3}});
  EXPECT_NE(error.find("no maximum-likelihood Bradley-Terry scores exist: the comparisons fall into 2 groups of "
                       "items never compared with each other: items 0, 1; items 2, 3, 4"),
            std::string::npos)
      << error;
  // A comparison counted 0 times links nothing.
  EXPECT_NE(FitError(3, {{0, 1}, {1, 0}, {1, 2, 0.0}, {2, 1, 0.0}}).find("2 groups"), std::string::npos);
  // An item in no comparison is a group of its own.
  EXPECT_NE(FitError(3, {{0, 1}, {1, 0}}).find("items 0, 1; item 2"), std::string::npos);
}

TEST(BradleyTerry, GroupsThatOnlyWinOrOnlyLoseAreNamed) {
  // 0 and 1 beat each other and beat 2 and 3, which beat each other: no finite optimum.
  const std::string error = FitError(4, {{0, 1}, {1, 0}, {2, 3}, {3, 2}, {0, 2}, {1, 3}});
  EXPECT_NE(error.find("items 0, 1 only ever win against the other items; items 2, 3 only ever lose to the other "
                       "items, so their scores would grow without bound (a ridge penalty l2 > 0 makes the fit exist)"),
            std::string::npos)
      << error;
  // A cycle beaten by one item from outside it.
  const std::string hanging = FitError(4, {{0, 1}, {1, 2}, {2, 0}, {3, 1}});
  EXPECT_NE(hanging.find(": item 3 only ever wins; items 0, 1, 2 only ever lose to the other items, so"),
            std::string::npos)
      << hanging;
}

TEST(BradleyTerry, MessagesUseTheCallersItemNames) {
  BtFitOptions options;
  options.item_name = [](int32_t i) { return std::string("episode 4 pursuer ") + std::to_string(i); };
  const std::string error = FitError(3, {{0, 1}, {1, 0}, {1, 2}}, options);
  EXPECT_NE(error.find("item episode 4 pursuer 2 only ever loses"), std::string::npos) << error;
}

TEST(BradleyTerry, MalformedInputIsRefusedNamingTheComparison) {
  EXPECT_EQ(FitError(3, {{0, 1}, {1, 3}}), "Bradley-Terry: comparison 1: loser 3 is not an item; expected 0..2");
  EXPECT_EQ(FitError(3, {{-1, 1}}), "Bradley-Terry: comparison 0: winner -1 is not an item; expected 0..2");
  EXPECT_EQ(FitError(3, {{0, 1}, {2, 2}}), "Bradley-Terry: comparison 1: item 2 is compared with itself");
  EXPECT_EQ(FitError(3, {{0, 1, -2.0}}), "Bradley-Terry: comparison 0: count -2 must be a finite number >= 0");
  EXPECT_EQ(FitError(3, {{0, 1, std::nan("")}}), "Bradley-Terry: comparison 0: count nan must be a finite number >= 0");
  EXPECT_EQ(FitError(0, {}), "Bradley-Terry: num_items = 0 must be >= 1");
  BtFitOptions options;
  options.reference = 3;
  EXPECT_EQ(FitError(3, {{0, 1}}, options), "Bradley-Terry options: reference = 3 is not an item; expected 0..2");
}

TEST(BradleyTerry, OptionsNameTheInvalidField) {
  std::string error;
  EXPECT_TRUE(BtFitOptions{}.IsValid(&error));
  EXPECT_EQ(error, "");
  auto invalid = [](auto change) {
    BtFitOptions options;
    change(options);
    std::string message;
    EXPECT_FALSE(options.IsValid(&message));
    EXPECT_FALSE(options.IsValid(nullptr));
    return message;
  };
  EXPECT_EQ(invalid([](BtFitOptions& o) { o.l2_penalty = -1.0; }), "l2_penalty = -1 must be a finite number >= 0");
  EXPECT_EQ(invalid([](BtFitOptions& o) { o.l2_penalty = INFINITY; }), "l2_penalty = inf must be a finite number >= 0");
  EXPECT_EQ(invalid([](BtFitOptions& o) { o.reference = -2; }), "reference = -2 must be >= 0");
  EXPECT_EQ(invalid([](BtFitOptions& o) { o.max_iterations = 0; }), "max_iterations = 0 must be >= 1");
  EXPECT_EQ(invalid([](BtFitOptions& o) { o.function_tolerance = -1e-3; }), "function_tolerance = -0.001 must be >= 0");
  EXPECT_EQ(invalid([](BtFitOptions& o) { o.num_threads = 0; }), "num_threads = 0 must be >= 1");
  EXPECT_EQ(FitError(2, {{0, 1}, {1, 0}}, [] {
              BtFitOptions o;
              o.gradient_tolerance = NAN;
              return o;
            }()),
            "Bradley-Terry options: gradient_tolerance = nan must be >= 0");
}

TEST(BradleyTerry, IterationLimitIsReportedAsNotConverged) {
  Rng rng(9);
  const auto comparisons = SampleAllPairs({0.0, 1.0, -1.0, 0.5}, 30, rng);
  BtFitOptions options;
  options.max_iterations = 1;
  const BtFitSummary fit = FitBradleyTerry(4, comparisons, options);
  EXPECT_FALSE(fit.converged);
  EXPECT_EQ(fit.iterations, 1);
  EXPECT_NE(fit.BriefReport().find("not converged"), std::string::npos) << fit.BriefReport();
}

TEST(BradleyTerry, ReportsSayWhatWasFitted) {
  const BtFitSummary fit = FitBradleyTerry(2, std::vector<BtComparison>{{0, 1, 3.0}, {1, 0, 1.0}}, {});
  const std::string brief = fit.BriefReport();
  EXPECT_EQ(brief.rfind("Bradley-Terry: 2 items, 2 comparisons (count 4): log-likelihood -2.24934 (mean NLL 0.562335), ",
                        0),
            0u)
      << brief;
  EXPECT_NE(brief.find(" converged, "), std::string::npos) << brief;
  const std::string full = fit.FullReport();
  EXPECT_EQ(full.rfind(brief, 0), 0u);
  EXPECT_NE(full.find("termination: "), std::string::npos);
  EXPECT_NE(full.find("Solver Summary"), std::string::npos) << full;
}

// The size the reward-model check uses: one item per (episode, pursuer) of 10,000 episodes of 5
// pursuers, ~100,000 comparisons within episodes, with a ridge term and no standard errors.
TEST(BradleyTerry, FiftyThousandItemsFit) {
  constexpr int32_t kEpisodes = 10000, kPursuers = 5, kItems = kEpisodes * kPursuers;
  const testing::GroupedBtProblem problem = testing::WithinGroupComparisons(kEpisodes, kPursuers, 10, false, 21);
  const std::vector<double>& truth = problem.truth;
  const std::vector<BtComparison>& comparisons = problem.comparisons;
  BtFitOptions options;
  options.l2_penalty = 1.0;
  options.compute_standard_errors = false;
  const BtFitSummary fit = FitBradleyTerry(kItems, comparisons, options);
  ASSERT_TRUE(fit.converged) << fit.FullReport();
  EXPECT_TRUE(fit.standard_errors.empty());
  EXPECT_LT(MaxFreeGradient(fit, comparisons, 1.0), 1e-6 * fit.total_count);
  // The fitted scores follow the true ones (within episodes, where comparisons were made).
  double agree = 0.0, pairs = 0.0;
  for (int32_t e = 0; e < kEpisodes; ++e) {
    for (int32_t a = 0; a < kPursuers; ++a) {
      for (int32_t b = a + 1; b < kPursuers; ++b) {
        const int32_t i = e * kPursuers + a, j = e * kPursuers + b;
        agree += (truth[i] > truth[j]) == (fit.scores[i] > fit.scores[j]);
        pairs += 1.0;
      }
    }
  }
  EXPECT_GT(agree / pairs, 0.7);
}

}  // namespace
}  // namespace prefmarl

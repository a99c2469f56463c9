// Bradley-Terry fitting with Ceres (bradley_terry.hpp).
//
// Ceres minimises sums of squares, so each distinct (winner, loser) pair becomes the residual
// r = sqrt(2 * count * softplus(-(s_w - s_l))), whose square halved is exactly that pair's
// negative log-likelihood (softplus > 0, so the root is smooth), with an analytic derivative;
// the ridge term is the linear residual sqrt(l2) * s_i. Levenberg-Marquardt on these residuals
// solves a sparse normal-equation system per iteration (the comparison graph's weighted
// Laplacian), so the cost grows with the number of comparisons, not with items squared.
//
// Standard errors do not come from Ceres' Covariance: that inverts J^T J of these residuals,
// which is not the Hessian of the likelihood. They come from the exact Hessian
// sum count * p (1 - p) over the pairs, inverted one connected group of items at a time.
#include "prefmarl/core/bradley_terry.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <numeric>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <ceres/ceres.h>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

// log(1 + exp(x)) without overflow.
double Softplus(double x) { return std::max(x, 0.0) + std::log1p(std::exp(-std::abs(x))); }

double Sigmoid(double x) {
  const double e = std::exp(-std::abs(x));
  return x >= 0.0 ? 1.0 / (1.0 + e) : e / (1.0 + e);
}

// sigmoid(x) * sigmoid(-x), the curvature of log sigmoid.
double SigmoidCurvature(double x) {
  const double e = std::exp(-std::abs(x));
  return e / ((1.0 + e) * (1.0 + e));
}

std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.10g", v);
  return text;
}

// One merged (winner, loser) pair: its residual is sqrt(2 * count * softplus(s_l - s_w)).
class ComparisonCost final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  explicit ComparisonCost(double count) : count_(count) {}

  bool Evaluate(double const* const* scores, double* residual, double** jacobians) const override {
    const double margin = scores[0][0] - scores[1][0];
    const double nll = count_ * Softplus(-margin);
    residual[0] = std::sqrt(2.0 * nll);
    if (jacobians != nullptr) {
      // d r / d margin = -count * sigmoid(-margin) / r; its limit is 0 where the NLL underflows.
      const double slope = residual[0] > 0.0 ? -count_ * Sigmoid(-margin) / residual[0] : 0.0;
      if (jacobians[0] != nullptr) jacobians[0][0] = slope;
      if (jacobians[1] != nullptr) jacobians[1][0] = -slope;
    }
    return true;
  }

 private:
  double count_;
};

// sqrt(l2) * s: its square halved is the ridge term of one free score.
class RidgeCost final : public ceres::SizedCostFunction<1, 1> {
 public:
  explicit RidgeCost(double l2_penalty) : root_(std::sqrt(l2_penalty)) {}

  bool Evaluate(double const* const* scores, double* residual, double** jacobians) const override {
    residual[0] = root_ * scores[0][0];
    if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = root_;
    return true;
  }

 private:
  double root_;
};

// Checks every comparison, then adds up the counts of repeated (winner, loser) pairs and drops
// zero counts; the result is sorted by (winner, loser).
std::vector<BtComparison> MergedPairs(int32_t num_items, std::span<const BtComparison> comparisons) {
  std::vector<BtComparison> pairs;
  pairs.reserve(comparisons.size());
  for (std::size_t k = 0; k < comparisons.size(); ++k) {
    const BtComparison& c = comparisons[k];
    auto refuse = [k](const std::string& problem) {
      return ConfigError("Bradley-Terry: comparison " + std::to_string(k) + ": " + problem);
    };
    for (const auto& [role, item] : {std::pair{"winner", c.winner}, std::pair{"loser", c.loser}}) {
      if (item < 0 || item >= num_items) {
        throw refuse(std::string(role) + " " + std::to_string(item) + " is not an item; expected 0.." +
                     std::to_string(num_items - 1));
      }
    }
    if (c.winner == c.loser) throw refuse("item " + std::to_string(c.winner) + " is compared with itself");
    if (!(std::isfinite(c.count) && c.count >= 0.0)) {
      throw refuse("count " + Number(c.count) + " must be a finite number >= 0");
    }
    if (c.count > 0.0) pairs.push_back(c);
  }
  std::sort(pairs.begin(), pairs.end(), [](const BtComparison& a, const BtComparison& b) {
    return a.winner != b.winner ? a.winner < b.winner : a.loser < b.loser;
  });
  std::size_t out = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (out > 0 && pairs[out - 1].winner == pairs[k].winner && pairs[out - 1].loser == pairs[k].loser) {
      pairs[out - 1].count += pairs[k].count;
    } else {
      pairs[out++] = pairs[k];
    }
  }
  pairs.resize(out);
  return pairs;
}

// Connected groups of the undirected comparison graph: group[i] in [0, num_groups), numbered in
// the order of their smallest item.
struct Groups {
  std::vector<int32_t> group;
  int32_t num_groups = 0;
};

Groups ConnectedGroups(int32_t num_items, const std::vector<BtComparison>& pairs) {
  std::vector<int32_t> parent(num_items);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const BtComparison& p : pairs) {
    const int32_t a = find(p.winner), b = find(p.loser);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  Groups groups;
  groups.group.assign(num_items, -1);
  for (int32_t i = 0; i < num_items; ++i) {
    const int32_t root = find(i);
    if (groups.group[root] < 0) groups.group[root] = groups.num_groups++;
    groups.group[i] = groups.group[root];
  }
  return groups;
}

// Strongly connected components of the directed graph winner -> loser (Tarjan's algorithm with
// an explicit stack, so that a long chain of items cannot overflow the call stack).
Groups StronglyConnectedGroups(int32_t num_items, const std::vector<BtComparison>& pairs) {
  // The pairs are sorted by winner, so the edges leaving item i are pairs[first[i] .. first[i+1]).
  std::vector<std::size_t> first(num_items + 1, 0);
  for (const BtComparison& p : pairs) ++first[p.winner + 1];
  std::partial_sum(first.begin(), first.end(), first.begin());
  Groups groups;
  groups.group.assign(num_items, -1);
  std::vector<int32_t> order(num_items, -1), low(num_items, 0), stack;
  std::vector<std::pair<int32_t, std::size_t>> calls;  // (item, next edge to follow)
  int32_t visited = 0;
  for (int32_t root = 0; root < num_items; ++root) {
    if (order[root] >= 0) continue;
    auto visit = [&](int32_t i) {
      order[i] = low[i] = visited++;
      stack.push_back(i);
      calls.emplace_back(i, first[i]);
    };
    visit(root);
    while (!calls.empty()) {
      auto& [item, edge] = calls.back();
      if (edge < first[item + 1]) {
        const int32_t next = pairs[edge++].loser;
        if (order[next] < 0) {
          visit(next);
        } else if (groups.group[next] < 0) {  // on the stack
          low[item] = std::min(low[item], order[next]);
        }
        continue;
      }
      const int32_t done = item;
      calls.pop_back();
      if (!calls.empty()) low[calls.back().first] = std::min(low[calls.back().first], low[done]);
      if (low[done] == order[done]) {
        int32_t member;
        do {
          member = stack.back();
          stack.pop_back();
          groups.group[member] = groups.num_groups;
        } while (member != done);
        ++groups.num_groups;
      }
    }
  }
  return groups;
}

// "item 3", "items 3, 5, 8", "items 3, 5, 8, 9, 11 and 40 more"
std::string DescribeItems(const std::vector<int32_t>& items, const BtFitOptions& options) {
  constexpr std::size_t kShown = 5;
  auto name = [&](int32_t i) { return options.item_name ? options.item_name(i) : std::to_string(i); };
  std::string text = items.size() == 1 ? "item " : "items ";
  for (std::size_t k = 0; k < std::min(items.size(), kShown); ++k) text += (k ? ", " : "") + name(items[k]);
  if (items.size() > kShown) text += " and " + std::to_string(items.size() - kShown) + " more";
  return text;
}

// Above this many items in one connected group, kAuto leaves sparse Cholesky: a group of items
// compared at random fills the factor in (measured: 25 Levenberg-Marquardt iterations on 5,000
// such items took 1.8 s of CPU with Cholesky, 0.16 s with conjugate gradients).
constexpr int32_t kLargestGroupForCholesky = 2000;

int32_t LargestGroup(const Groups& groups) {
  std::vector<int32_t> sizes(groups.num_groups, 0);
  for (const int32_t g : groups.group) ++sizes[g];
  return *std::max_element(sizes.begin(), sizes.end());
}

std::vector<std::vector<int32_t>> Members(const Groups& groups) {
  std::vector<std::vector<int32_t>> members(groups.num_groups);
  for (int32_t i = 0; i < static_cast<int32_t>(groups.group.size()); ++i) members[groups.group[i]].push_back(i);
  return members;
}

// Throws the ConfigError of FitBradleyTerry when the graph winner -> loser is not strongly
// connected (then some scores would grow without bound and no maximum-likelihood estimate exists).
void RequireFiniteMaximum(int32_t num_items, const std::vector<BtComparison>& pairs, const Groups& connected,
                          const BtFitOptions& options) {
  const std::string opening = "no maximum-likelihood Bradley-Terry scores exist: ";
  const std::string remedy = " (a ridge penalty l2 > 0 makes the fit exist)";
  constexpr std::size_t kGroupsShown = 4;
  if (connected.num_groups > 1) {
    const auto members = Members(connected);
    std::string text = opening + "the comparisons fall into " + std::to_string(members.size()) +
                       " groups of items never compared with each other: ";
    for (std::size_t g = 0; g < std::min(members.size(), kGroupsShown); ++g) {
      text += (g ? "; " : "") + DescribeItems(members[g], options);
    }
    if (members.size() > kGroupsShown) text += "; and " + std::to_string(members.size() - kGroupsShown) + " more groups";
    throw ConfigError(text + remedy);
  }
  const Groups strong = StronglyConnectedGroups(num_items, pairs);
  if (strong.num_groups == 1) return;
  // A group that no outside item beats only ever wins; one that beats no outside item only loses.
  std::vector<char> beaten(strong.num_groups, 0), beats(strong.num_groups, 0);
  for (const BtComparison& p : pairs) {
    const int32_t w = strong.group[p.winner], l = strong.group[p.loser];
    if (w != l) beats[w] = beaten[l] = 1;
  }
  const auto members = Members(strong);
  std::vector<std::string> parts;
  for (const bool winners : {true, false}) {
    for (int32_t g = 0; g < strong.num_groups; ++g) {
      if ((winners ? beaten[g] : beats[g]) != 0) continue;
      const bool single = members[g].size() == 1;
      const std::string verb = winners ? (single ? " only ever wins" : " only ever win against the other items")
                                       : (single ? " only ever loses" : " only ever lose to the other items");
      parts.push_back(DescribeItems(members[g], options) + verb);
    }
  }
  std::string text = opening;
  for (std::size_t k = 0; k < std::min(parts.size(), kGroupsShown); ++k) text += (k ? "; " : "") + parts[k];
  if (parts.size() > kGroupsShown) text += "; and " + std::to_string(parts.size() - kGroupsShown) + " more such groups";
  throw ConfigError(text + ", so their scores would grow without bound" + remedy);
}

// The standard error of every score: the square root of the diagonal of the inverse Hessian of
// the objective in the free scores. The Hessian is block-diagonal by connected group (the ridge
// term is diagonal), so each group is factorised on its own.
std::vector<double> StandardErrors(const std::vector<double>& scores, const std::vector<BtComparison>& pairs,
                                   const Groups& connected, int32_t reference, double l2_penalty) {
  const auto members = Members(connected);
  // Position of every item within its group, the reference left out.
  std::vector<int32_t> local(scores.size(), -1);
  for (const auto& group : members) {
    int32_t next = 0;
    for (const int32_t i : group) {
      if (i != reference) local[i] = next++;
    }
  }
  std::vector<std::vector<Eigen::Triplet<double>>> entries(members.size());
  for (const BtComparison& p : pairs) {
    const double h = p.count * SigmoidCurvature(scores[p.winner] - scores[p.loser]);
    auto& e = entries[connected.group[p.winner]];
    const int32_t w = local[p.winner], l = local[p.loser];
    if (w >= 0) e.emplace_back(w, w, h);
    if (l >= 0) e.emplace_back(l, l, h);
    if (w >= 0 && l >= 0) {
      e.emplace_back(w, l, -h);
      e.emplace_back(l, w, -h);
    }
  }
  std::vector<double> errors(scores.size(), 0.0);
  for (std::size_t g = 0; g < members.size(); ++g) {
    const int32_t size = static_cast<int32_t>(members[g].size()) - (connected.group[reference] == static_cast<int32_t>(g));
    if (size == 0) continue;
    for (int32_t k = 0; k < size; ++k) entries[g].emplace_back(k, k, l2_penalty);
    Eigen::SparseMatrix<double> hessian(size, size);
    hessian.setFromTriplets(entries[g].begin(), entries[g].end());
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor(hessian);
    if (factor.info() != Eigen::Success || factor.vectorD().minCoeff() <= 0.0) {
      throw Error("Bradley-Terry: the Hessian of the scores of " + std::to_string(size) +
                  " items is not positive definite; standard errors are undefined (scores too far apart)");
    }
    Eigen::VectorXd unit = Eigen::VectorXd::Zero(size);
    for (const int32_t i : members[g]) {
      if (i == reference) continue;
      unit[local[i]] = 1.0;
      errors[i] = std::sqrt(factor.solve(unit)[local[i]]);
      unit[local[i]] = 0.0;
    }
  }
  return errors;
}

}  // namespace

bool BtFitOptions::IsValid(std::string* error) const {
  std::string problem;
  if (reference < 0) {
    problem = "reference = " + std::to_string(reference) + " must be >= 0";
  } else if (!(std::isfinite(l2_penalty) && l2_penalty >= 0.0)) {
    problem = "l2_penalty = " + Number(l2_penalty) + " must be a finite number >= 0";
  } else if (max_iterations < 1) {
    problem = "max_iterations = " + std::to_string(max_iterations) + " must be >= 1";
  } else if (!(function_tolerance >= 0.0)) {
    problem = "function_tolerance = " + Number(function_tolerance) + " must be >= 0";
  } else if (!(gradient_tolerance >= 0.0)) {
    problem = "gradient_tolerance = " + Number(gradient_tolerance) + " must be >= 0";
  } else if (!(parameter_tolerance >= 0.0)) {
    problem = "parameter_tolerance = " + Number(parameter_tolerance) + " must be >= 0";
  } else if (num_threads < 1) {
    problem = "num_threads = " + std::to_string(num_threads) + " must be >= 1";
  }
  if (error != nullptr) *error = problem;
  return problem.empty();
}

std::string BtFitSummary::BriefReport() const {
  const std::string ridge = l2_penalty > 0.0 ? ", l2 " + Number(l2_penalty) : "";
  char text[320];
  std::snprintf(text, sizeof(text),
                "Bradley-Terry: %d items, %lld comparisons (count %g)%s: log-likelihood %.6g (mean NLL %.6g), "
                "%d iterations, %s, %.3g s",
                num_items, static_cast<long long>(num_comparisons), total_count, ridge.c_str(), log_likelihood,
                mean_nll, iterations, converged ? "converged" : "not converged", seconds);
  return text;
}

std::string BtFitSummary::FullReport() const {
  return BriefReport() + "\nreference item " + std::to_string(reference) + "; " + std::to_string(num_pairs) +
         " distinct (winner, loser) pairs; standard errors " + (standard_errors.empty() ? "not computed" : "computed") +
         "\ntermination: " + termination + "\n" + solver_report;
}

BtFitSummary FitBradleyTerry(int32_t num_items, std::span<const BtComparison> comparisons,
                             const BtFitOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (std::string error; !options.IsValid(&error)) throw ConfigError("Bradley-Terry options: " + error);
  if (num_items < 1) throw ConfigError("Bradley-Terry: num_items = " + std::to_string(num_items) + " must be >= 1");
  if (options.reference >= num_items) {
    throw ConfigError("Bradley-Terry options: reference = " + std::to_string(options.reference) +
                      " is not an item; expected 0.." + std::to_string(num_items - 1));
  }
  const std::vector<BtComparison> pairs = MergedPairs(num_items, comparisons);
  const Groups connected = ConnectedGroups(num_items, pairs);
  if (options.l2_penalty == 0.0) RequireFiniteMaximum(num_items, pairs, connected, options);

  BtFitSummary summary;
  summary.num_items = num_items;
  summary.reference = options.reference;
  summary.l2_penalty = options.l2_penalty;
  summary.num_comparisons = static_cast<int64_t>(comparisons.size());
  summary.num_pairs = static_cast<int64_t>(pairs.size());
  summary.scores.assign(num_items, 0.0);
  std::vector<double>& scores = summary.scores;

  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::deque<ComparisonCost> costs;  // stable addresses for the problem, freed after it
  for (const BtComparison& p : pairs) {
    costs.emplace_back(p.count);
    problem.AddResidualBlock(&costs.back(), nullptr, &scores[p.winner], &scores[p.loser]);
  }
  RidgeCost ridge(options.l2_penalty);
  if (options.l2_penalty > 0.0) {
    for (int32_t i = 0; i < num_items; ++i) {
      if (i != options.reference) problem.AddResidualBlock(&ridge, nullptr, &scores[i]);
    }
  }
  if (problem.HasParameterBlock(&scores[options.reference])) problem.SetParameterBlockConstant(&scores[options.reference]);

  if (problem.NumResidualBlocks() == 0) {
    summary.converged = true;
    summary.termination = "nothing to fit: no free score is constrained by a comparison";
  } else {
    ceres::Solver::Options solver_options;
    solver_options.minimizer_type = ceres::TRUST_REGION;
    solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    BtLinearSolver solver = options.linear_solver;
    if (solver == BtLinearSolver::kAuto) {
      solver = LargestGroup(connected) <= kLargestGroupForCholesky ? BtLinearSolver::kSparseCholesky
                                                                   : BtLinearSolver::kConjugateGradients;
    }
    if (solver == BtLinearSolver::kSparseCholesky) {
      solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      solver_options.sparse_linear_algebra_library_type =
          ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::SUITE_SPARSE
                                                                                 : ceres::EIGEN_SPARSE;
    } else {
      solver_options.linear_solver_type = ceres::CGNR;
      solver_options.preconditioner_type = ceres::JACOBI;
    }
    solver_options.max_num_iterations = options.max_iterations;
    solver_options.function_tolerance = options.function_tolerance;
    solver_options.gradient_tolerance = options.gradient_tolerance;
    solver_options.parameter_tolerance = options.parameter_tolerance;
    solver_options.num_threads = options.num_threads;
    solver_options.logging_type = ceres::SILENT;
    ceres::Solver::Summary solve;
    ceres::Solve(solver_options, &problem, &solve);
    if (solve.termination_type == ceres::FAILURE || solve.termination_type == ceres::USER_FAILURE) {
      throw Error("Bradley-Terry: Ceres failed: " + solve.message);
    }
    summary.iterations = static_cast<int>(solve.iterations.size()) - 1;  // entry 0 is the starting point
    summary.converged = solve.termination_type == ceres::CONVERGENCE;
    summary.termination = solve.message;
    summary.solver_report = solve.FullReport();
  }

  for (const BtComparison& p : pairs) {
    summary.log_likelihood -= p.count * Softplus(scores[p.loser] - scores[p.winner]);
    summary.total_count += p.count;
  }
  summary.mean_nll = summary.total_count > 0.0 ? -summary.log_likelihood / summary.total_count : 0.0;
  if (options.compute_standard_errors) {
    summary.standard_errors = StandardErrors(scores, pairs, connected, options.reference, options.l2_penalty);
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace prefmarl

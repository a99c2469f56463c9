// Bradley-Terry fitting: the maximum-likelihood score of every item from pairwise comparisons,
// solved with Ceres. Use it as a check on a learned reward model: with one free score per item
// (e.g. per agent-episode of the training pairs), the fit reaches the lowest negative
// log-likelihood any model could reach on those comparisons, so a network's NLL can be put beside
// that optimum. To train a network on preferences, use the framework's reward-model trainer; this
// fits scores, not parameters of a model.
//
// The model: P(i beats j) = sigmoid(s_i - s_j). The fit maximises
//     sum_k count_k * log sigmoid(s_winner(k) - s_loser(k))  -  0.5 * l2_penalty * sum_{i != ref} s_i^2
// with the reference item's score fixed at 0 (scores are otherwise defined only up to a shift).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace prefmarl {

// One observed outcome: item `winner` beat item `loser`, `count` times (any finite weight >= 0;
// a count of 0 contributes nothing and does not link the two items). Items are indices in
// [0, num_items) and a comparison's two items differ.
struct BtComparison {
  int32_t winner = 0;
  int32_t loser = 0;
  double count = 1.0;
};

// How each Levenberg-Marquardt step's linear system (the comparison graph's weighted Laplacian)
// is solved; see BtFitOptions::linear_solver.
enum class BtLinearSolver { kAuto, kSparseCholesky, kConjugateGradients };

struct BtFitOptions {
  // The item whose score is fixed at 0; every other score is relative to it. Must lie in
  // [0, num_items).
  int32_t reference = 0;

  // Compute the standard error of every score from the inverse of the Hessian of the negative
  // log-likelihood (plus the ridge term) with respect to the free scores, at the optimum. Costs
  // one sparse factorisation and one solve per item within each connected group of items: cheap
  // for many small groups, O(m * fill) for one group of m items. Turn it off for large fits whose
  // errors are not needed.
  bool compute_standard_errors = true;

  // Ridge term 0.5 * l2_penalty * s_i^2 added for every free score. With 0 (the classical fit)
  // the maximum-likelihood estimate exists only when the directed graph winner -> loser is
  // strongly connected, and FitBradleyTerry refuses other data; any value > 0 makes the optimum
  // exist for every data set (separable or disconnected), with scores shrunk towards 0. Finite,
  // >= 0.
  double l2_penalty = 0.0;

  // Limits and tolerances of Ceres' Levenberg-Marquardt solve (ceres::Solver::Options'
  // max_num_iterations and the tolerances of the same names): the solve stops after max_iterations (>= 1) iterations, or when the relative
  // decrease of the objective falls below function_tolerance, the max-norm of the gradient below
  // gradient_tolerance, or the relative size of a step below parameter_tolerance (all >= 0). The
  // defaults reach the optimum to about 1e-6 in the scores (checked by the tests).
  int max_iterations = 200;
  double function_tolerance = 1e-14;
  double gradient_tolerance = 1e-9;
  double parameter_tolerance = 1e-10;

  // kSparseCholesky (Ceres' SPARSE_NORMAL_CHOLESKY, through SuiteSparse) solves each step exactly:
  // fast when the items fall into small connected groups (the learning agents of one episode) or the
  // graph has little fill-in (a chain), slow and memory-hungry for one large group of items
  // compared at random, whose factor fills in. kConjugateGradients (CGNR with a Jacobi
  // preconditioner) costs O(comparisons) per inner iteration whatever the graph, but needs many
  // inner iterations on a poorly connected one (a long chain). kAuto takes sparse Cholesky when no
  // connected group has more than 2,000 items, conjugate gradients otherwise.
  BtLinearSolver linear_solver = BtLinearSolver::kAuto;

  // Threads Ceres uses to evaluate the residuals and their derivatives (>= 1). The sparse
  // factorisation itself runs on one thread.
  int num_threads = 1;

  // How error messages name item i; empty: by its index ("item 7"). The CLI passes the items'
  // strings, so that a message about a disconnected graph names what the user wrote.
  std::function<std::string(int32_t)> item_name;

  // True when every field holds a valid value; otherwise false, with `error` (when not null) set
  // to a message naming the field, its value and the constraint it violates. Does not know the
  // number of items: FitBradleyTerry checks `reference` against it.
  bool IsValid(std::string* error) const;
};

struct BtFitSummary {
  // Per item, indexed like the comparisons. scores[reference] is 0; so is the score of an item
  // that appears in no comparison (it is pinned by the ridge term). standard_errors[reference]
  // is 0; empty when compute_standard_errors was false.
  std::vector<double> scores;
  std::vector<double> standard_errors;

  // sum_k count_k * log sigmoid(s_winner - s_loser) at the fitted scores, without the ridge term
  // (natural log, <= 0); mean_nll = -log_likelihood / total_count (0 when total_count is 0).
  double log_likelihood = 0.0;
  double mean_nll = 0.0;
  double total_count = 0.0;
  // Comparisons passed in, and the distinct (winner, loser) pairs with a positive count that the
  // solve used (repeated pairs are merged by adding their counts).
  int64_t num_comparisons = 0;
  int64_t num_pairs = 0;
  int32_t num_items = 0;
  int32_t reference = 0;
  double l2_penalty = 0.0;

  // Ceres iterations after the starting point (successful and unsuccessful steps); converged is
  // true when a tolerance stopped the solve, false when max_iterations did.
  int iterations = 0;
  bool converged = false;
  double seconds = 0.0;  // wall-clock time of the whole fit, standard errors included
  std::string termination;  // Ceres' reason for stopping
  std::string solver_report;  // Ceres' full report of the solve

  // "Bradley-Terry: 5 items, 120 comparisons (count 300): log-likelihood -150.2 (mean NLL 0.5007),
  // 6 iterations, converged, 0.002 s"
  std::string BriefReport() const;
  // The brief report, the options that shaped the fit, Ceres' termination message and its full
  // report.
  std::string FullReport() const;
};

// Fits the scores of items 0..num_items-1 (num_items >= 1) to `comparisons`.
//
// Throws ConfigError, naming the field or the comparison (by its position) and the value, when
// the options are invalid or a comparison is malformed (an item out of range, an item compared
// with itself, a count that is negative or not finite). With l2_penalty == 0 it also throws
// ConfigError when the maximum-likelihood estimate does not exist, that is when the directed
// graph winner -> loser (comparisons with a positive count) is not strongly connected: the
// message names the groups of items that are never compared with each other, or the item (or
// group of items) that only ever wins or only ever loses against the others, using
// options.item_name. Throws Error if Ceres fails numerically.
BtFitSummary FitBradleyTerry(int32_t num_items, std::span<const BtComparison> comparisons,
                             const BtFitOptions& options);

}  // namespace prefmarl

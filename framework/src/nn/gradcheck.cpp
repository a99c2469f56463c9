#include "prefmarl/nn/gradcheck.hpp"

#include <cmath>
#include <sstream>
#include <vector>

#include "prefmarl/core/random.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl::nn {
namespace {

std::vector<Var> LeafVars(Tape& tape, std::span<Parameter* const> leaves) {
  std::vector<Var> vars;
  for (Parameter* p : leaves) vars.push_back(tape.Param(*p));
  return vars;
}

// The scalar sum(weights .* output) in double, on an inference tape.
double Objective(std::span<Parameter* const> leaves, const ForwardFn& forward, const Matrix& weights) {
  Tape tape(Tape::Mode::kInference);
  const std::vector<Var> vars = LeafVars(tape, leaves);
  const MatrixMap out = tape.Value(forward(tape, vars));
  return (out.cast<double>().array() * weights.cast<double>().array()).sum();
}

}  // namespace

GradCheckResult CheckGradients(std::span<Parameter* const> leaves, const ForwardFn& forward,
                               const GradCheckOptions& options) {
  Rng rng(options.seed);
  Tape tape(Tape::Mode::kTrain);
  for (Parameter* p : leaves) p->grad = Matrix::Zero(p->value.rows(), p->value.cols());
  const std::vector<Var> vars = LeafVars(tape, leaves);
  const Var out = forward(tape, vars);
  Matrix weights(out.rows(), out.cols());
  for (Eigen::Index i = 0; i < weights.size(); ++i) weights.data()[i] = static_cast<float>(rng.Uniform(-1.0, 1.0));
  tape.Backward(Sum(Mul(out, tape.Constant(weights))));

  GradCheckResult result;
  result.worst_excess = -1e300;
  for (std::size_t l = 0; l < leaves.size(); ++l) {
    Parameter& p = *leaves[l];
    for (Eigen::Index i = 0; i < p.value.size(); ++i) {
      float& x = p.value.data()[i];
      const float saved = x;
      x = static_cast<float>(saved + options.step);
      const double up = Objective(leaves, forward, weights);
      x = static_cast<float>(saved - options.step);
      const double down = Objective(leaves, forward, weights);
      x = saved;
      const double numeric = (up - down) / (2.0 * options.step);
      const double analytic = p.grad.data()[i];
      const double allowance = options.absolute + options.relative * std::max(std::abs(analytic), std::abs(numeric));
      const double excess = std::abs(analytic - numeric) - allowance;
      ++result.checked;
      if (excess > result.worst_excess) {
        result.worst_excess = excess;
        std::ostringstream text;
        text << "leaf '" << p.name << "' [" << i / p.value.cols() << ", " << i % p.value.cols() << "]: analytic "
             << analytic << " vs numeric " << numeric;
        result.worst = text.str();
      }
      if (excess > 0.0) result.ok = false;
    }
  }
  return result;
}

}  // namespace prefmarl::nn

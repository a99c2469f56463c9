#include "ppo_objective.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl::ippo {

namespace {

// The cost of a row in the units of nn::ParallelFor (flops): one exp and a few products.
constexpr double kRowCost = 40.0;

// Throws unless `v` is rows x 1, naming the operand and its shape.
void RequireColumn(const char* what, nn::Var v, int rows) {
  if (v.cols() != 1 || v.rows() != rows) {
    throw Error(std::string("ippo::PpoClipSurrogate: ") + what + " must be " + std::to_string(rows) + " x 1, got " +
                std::to_string(v.rows()) + " x " + std::to_string(v.cols()));
  }
}

nn::ConstMatrixMap ValueOf(nn::Tape& t, int32_t id) {
  const nn::MatrixMap v = t.Value(id);
  return nn::ConstMatrixMap(v.data(), v.rows(), v.cols());
}

void PpoBackward(nn::Tape& t, int32_t id) {
  const nn::Node& n = t.GetNode(id);
  const int32_t logp = n.inputs[0], old = n.inputs[1], adv = n.inputs[2];
  const nn::ConstMatrixMap lp = ValueOf(t, logp), olp = ValueOf(t, old), a = ValueOf(t, adv);
  const int64_t rows = lp.rows();
  const nn::ConstMatrixMap g(t.GradOf(id).data(), rows, 1);
  const float clip = n.attr[0];
  // Only the unclipped branch carries gradient (the clipped one is flat in the ratio); through
  // the ratio it reaches log_prob and, with opposite sign, old_log_prob.
  auto d_logp = [&](int64_t r) {
    const float ratio = std::exp(lp(r, 0) - olp(r, 0));
    const float unclipped = ratio * a(r, 0);
    const float clipped = std::clamp(ratio, 1.0f - clip, 1.0f + clip) * a(r, 0);
    return unclipped <= clipped ? g(r, 0) * unclipped : 0.0f;
  };
  for (const int32_t target : {logp, old}) {
    if (!t.NeedsGrad(target)) continue;
    nn::MatrixMap d = t.GradZeroed(target);
    const float sign = target == logp ? 1.0f : -1.0f;
    nn::ParallelFor(rows, kRowCost, [&](int64_t begin, int64_t end) {
      for (int64_t r = begin; r < end; ++r) d(r, 0) += sign * d_logp(r);
    });
  }
  if (t.NeedsGrad(adv)) {
    nn::MatrixMap d = t.GradZeroed(adv);
    nn::ParallelFor(rows, kRowCost, [&](int64_t begin, int64_t end) {
      for (int64_t r = begin; r < end; ++r) {
        const float ratio = std::exp(lp(r, 0) - olp(r, 0));
        const float clipped_ratio = std::clamp(ratio, 1.0f - clip, 1.0f + clip);
        d(r, 0) += g(r, 0) * (ratio * a(r, 0) <= clipped_ratio * a(r, 0) ? ratio : clipped_ratio);
      }
    });
  }
}

}  // namespace

nn::Var PpoClipSurrogate(nn::Var log_prob, nn::Var old_log_prob, nn::Var advantage, float clip) {
  RequireColumn("log_prob", log_prob, log_prob.rows());
  RequireColumn("old_log_prob", old_log_prob, log_prob.rows());
  RequireColumn("advantage", advantage, log_prob.rows());
  nn::Tape& t = *log_prob.tape;
  const nn::Var out = t.NewNode(log_prob.rows(), 1, &PpoBackward, {log_prob, old_log_prob, advantage});
  t.GetNode(out).attr[0] = clip;
  const nn::ConstMatrixMap lp = ValueOf(t, log_prob.id), olp = ValueOf(t, old_log_prob.id), a = ValueOf(t, advantage.id);
  nn::MatrixMap y = t.Value(out);
  nn::ParallelFor(lp.rows(), kRowCost, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const float ratio = std::exp(lp(r, 0) - olp(r, 0));
      y(r, 0) = std::min(ratio * a(r, 0), std::clamp(ratio, 1.0f - clip, 1.0f + clip) * a(r, 0));
    }
  });
  return out;
}

PpoTerms PpoObjective(nn::Tape& tape, nn::Mlp& actor, nn::Mlp& critic, const PpoBatch& batch, const PpoCoefficients& c) {
  PpoTerms terms;
  const nn::Var x = tape.Constant(batch.observations, batch.rows, batch.obs_size);
  const nn::Var logits = actor.Forward(tape, x);
  terms.log_prob = nn::CategoricalLogProb(logits, batch.actions);
  terms.entropy = nn::Mean(nn::CategoricalEntropy(logits));
  terms.surrogate = nn::Mean(PpoClipSurrogate(terms.log_prob, tape.Constant(batch.old_log_probs, batch.rows, 1),
                                              tape.Constant(batch.advantages, batch.rows, 1), c.clip));
  terms.value_loss =
      nn::Scale(nn::MeanSquaredError(critic.Forward(tape, x), tape.Constant(batch.returns, batch.rows, 1)), 0.5f);
  terms.loss =
      nn::Scale(terms.surrogate, -1.0f) + nn::Scale(terms.entropy, -c.entropy) + nn::Scale(terms.value_loss, c.value);
  return terms;
}

}  // namespace prefmarl::ippo

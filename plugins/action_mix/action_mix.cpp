// The smallest real reward model: R = w . (share of each action over the agent's steps) + b. It
// sees nothing of the others, so it learns little, but every path of the interface runs through it
// (encoding, statistics, scoring, online counting): the reward-model conformance suite's first
// client, and a linear Bradley-Terry model whose optimum a Ceres fit can check (tests/reward).
#include <algorithm>
#include <memory>

#include "prefmarl/core/plugin.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/reward/reward_model.hpp"

namespace prefmarl {
namespace {

class ActionMixStatistics final : public nn::Module {
 public:
  explicit ActionMixStatistics(int k) : nn::Module("action_mix_statistics"), shares(k) { AddChild("shares", shares); }
  std::string ShapeText() const override { return shares.ShapeText(); }
  nn::Standardizer shares;
};

class ActionMix final : public RewardModel {
 public:
  explicit ActionMix(const Params&) {}
  static ParamSpecs Declare() {
    return {FeedbackLevelSpec("agent")};
  }

 protected:
  bool ReadsObservations() const override { return false; }
  bool DoGivesRunningRewards() const override { return true; }
  void DoConfigure(const RewardModelInputs& inputs, uint64_t seed) override {
    P_ = inputs.num_learning;
    K_ = inputs.num_actions;
    linear_ = std::make_unique<nn::Linear>(K_, 1);
    statistics_ = std::make_unique<ActionMixStatistics>(K_);
    Rng rng(seed);
    linear_->Init(rng, 1.0f);
  }
  nn::Module& DoNetwork() override { return *linear_; }
  nn::Module& DoStatistics() override { return *statistics_; }

  // Features: per agent the K action shares (standardised at scoring time).
  void DoEncode(const EpisodeRecord&, EncodedEpisode& out) const override {
    out.features.assign(static_cast<std::size_t>(P_) * K_, 0.0f);
    for (int i = 0; i < P_; ++i) {
      int acted = 0;
      for (int t = 0; t < out.length; ++t) {
        if (out.Acted(t, i)) {
          ++acted;
          out.features[static_cast<std::size_t>(i) * K_ + out.action[static_cast<std::size_t>(t) * P_ + i]] += 1.0f;
        }
      }
      for (int a = 0; a < K_; ++a) out.features[static_cast<std::size_t>(i) * K_ + a] /= static_cast<float>(std::max(1, acted));
    }
  }
  void DoFitInputStatistics(std::span<const EncodedEpisode* const> training) override {
    statistics_->shares.Begin();
    for (const EncodedEpisode* e : training) {
      for (int i = 0; i < P_; ++i) statistics_->shares.Add(&e->features[static_cast<std::size_t>(i) * K_]);
    }
    statistics_->shares.Finish();
  }
  nn::Var DoScore(nn::Tape& tape, std::span<const EncodedEpisode* const> batch) override {
    rows_.resize(batch.size() * P_ * K_);
    for (std::size_t b = 0; b < batch.size(); ++b) {
      std::copy(batch[b]->features.begin(), batch[b]->features.end(), rows_.begin() + static_cast<std::ptrdiff_t>(b * P_ * K_));
    }
    statistics_->shares.Apply(rows_.data(), batch.size() * P_);
    return linear_->Forward(tape, tape.Constant(rows_.data(), static_cast<int>(batch.size()) * P_, K_));
  }
  void DoBegin(const Environment& env) override {
    const std::size_t slots = static_cast<std::size_t>(env.Spec().num_envs) * P_;
    counts_.assign(slots * K_, 0.0f);
    alive_.assign(env.Alive().begin(), env.Alive().end());
    rows_.assign(slots * K_, 0.0f);
  }
  void DoObserve(const Environment& env, std::span<const int32_t> actions, std::span<float> terminal,
                 std::span<float> running) override {
    const std::size_t slots = alive_.size();
    const auto done = env.AgentDone();
    for (std::size_t k = 0; k < slots; ++k) {
      if (alive_[k]) counts_[k * K_ + actions[k]] += 1.0f;
    }
    // R of the slots `chosen` picks, from their shares so far, into `out`.
    const auto score = [&](auto chosen, std::span<float> out) {
      std::size_t n = 0;
      for (std::size_t k = 0; k < slots; ++k) {
        if (!chosen(k)) continue;
        float total = 0.0f;
        for (int a = 0; a < K_; ++a) total += counts_[k * K_ + a];
        for (int a = 0; a < K_; ++a) rows_[n * K_ + a] = counts_[k * K_ + a] / std::max(1.0f, total);
        ++n;
      }
      if (n == 0) return;
      statistics_->shares.Apply(rows_.data(), n);
      tape_.Reset();
      const auto r = tape_.Value(linear_->Forward(tape_, tape_.Constant(rows_.data(), static_cast<int>(n), K_)));
      std::size_t j = 0;
      for (std::size_t k = 0; k < slots; ++k) {
        if (chosen(k)) out[k] = r(static_cast<int>(j++), 0);
      }
    };
    score([&](std::size_t k) { return done[k] != 0; }, terminal);
    if (!running.empty()) score([&](std::size_t k) { return alive_[k] && !done[k]; }, running);
    const auto episode_done = env.EpisodeDone();
    for (std::size_t k = 0; k < slots; ++k) {
      if (episode_done[k / P_]) std::fill_n(counts_.begin() + static_cast<std::ptrdiff_t>(k * K_), K_, 0.0f);
    }
    std::copy(env.Alive().begin(), env.Alive().end(), alive_.begin());
  }

 private:
  int P_ = 0, K_ = 0;
  std::unique_ptr<nn::Linear> linear_;
  std::unique_ptr<ActionMixStatistics> statistics_;
  std::vector<float> rows_, counts_;
  std::vector<uint8_t> alive_;
  nn::Tape tape_{nn::Tape::Mode::kInference};
};

}  // namespace
}  // namespace prefmarl

PREFMARL_PLUGIN("action_mix") {
  using namespace prefmarl;
  registrar.Add<RewardModel>("action_mix",
                             "Linear reward of an agent's action shares: the smallest real model (conformance, "
                             "Bradley-Terry optimum checks)",
                             ActionMix::Declare(), [](const Params& p) { return std::make_unique<ActionMix>(p); });
}

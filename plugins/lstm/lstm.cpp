// An LSTM reward model over one agent's own trajectory only (its observations and actions, no
// graph of the others): the architecture the paper's GNN-GRU is compared with. The head reads the
// hidden state at the agent's last step. Observations are standardised with statistics fitted on
// the training split.
#include <algorithm>
#include <cmath>
#include <memory>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/plugin.hpp"
#include "prefmarl/nn/episode_batch.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/reward/reward_model.hpp"

namespace prefmarl {
namespace {

class LstmNetwork final : public nn::Module {
 public:
  LstmNetwork(int input, int hidden, int head_hidden)
      : nn::Module("lstm_reward"), lstm(input, hidden), head({hidden, head_hidden, 1}, nn::Activation::kTanh) {
    AddChild("lstm", lstm);
    AddChild("head", head);
  }
  std::string ShapeText() const override { return lstm.ShapeText() + "/" + head.ShapeText(); }
  nn::Lstm lstm;
  nn::Mlp head;
};

class LstmStatistics final : public nn::Module {
 public:
  explicit LstmStatistics(int obs) : nn::Module("lstm_statistics"), observations(obs) { AddChild("observations", observations); }
  std::string ShapeText() const override { return observations.ShapeText(); }
  nn::Standardizer observations;
};

class LstmReward final : public RewardModel {
 public:
  explicit LstmReward(const Params& p)
      : hidden_(static_cast<int>(p.GetInt("hidden"))), head_hidden_(static_cast<int>(p.GetInt("head_hidden"))) {}

  static ParamSpecs Declare() {
    return {FeedbackLevelSpec("agent"),
            ParamSpec::Int("hidden", 64, "LSTM hidden state per agent").Min(1),
            ParamSpec::Int("head_hidden", 64, "hidden width of the reward head").Min(1)};
  }

 protected:
  bool ReadsObservations() const override { return true; }
  bool DoGivesRunningRewards() const override { return true; }

  void DoConfigure(const RewardModelInputs& inputs, uint64_t seed) override {
    P_ = inputs.num_learning;
    O_ = inputs.obs_size;
    K_ = inputs.num_actions;
    network_ = std::make_unique<LstmNetwork>(O_ + K_, hidden_, head_hidden_);
    statistics_ = std::make_unique<LstmStatistics>(O_);
    Rng rng(seed);
    network_->lstm.Init(rng);
    network_->head.Init(rng, std::sqrt(2.0f), 1.0f);
  }
  nn::Module& DoNetwork() override { return *network_; }
  nn::Module& DoStatistics() override { return *statistics_; }

  void DoEncode(const EpisodeRecord& e, EncodedEpisode& out) const override {
    out.features.assign(e.observation.begin(), e.observation.end());
  }

  void DoFitInputStatistics(std::span<const EncodedEpisode* const> training) override {
    statistics_->observations.Begin();
    const std::size_t stride = std::max<std::size_t>(1, training.size() / 2000);
    for (std::size_t k = 0; k < training.size(); k += stride) {
      const EncodedEpisode& e = *training[k];
      for (int t = 0; t < e.length; ++t) {
        for (int i = 0; i < P_; ++i) {
          if (e.Acted(t, i)) statistics_->observations.Add(&e.features[(static_cast<std::size_t>(t) * P_ + i) * O_]);
        }
      }
    }
    statistics_->observations.Finish();
  }

  nn::Var DoScore(nn::Tape& tape, std::span<const EncodedEpisode* const> batch) override {
    layout_.Begin(P_);
    for (const EncodedEpisode* e : batch) layout_.Add(e->length, e->action);
    layout_.Finish();
    const int rows = layout_.Rows(), R = layout_.Sequences(), width = O_ + K_;
    x_.assign(static_cast<std::size_t>(rows) * width, 0.0f);
    layout_.ForEachValidRow(200.0, [&](int64_t row, int b, int t, int i, int action) {
      Input(&batch[b]->features[(static_cast<std::size_t>(t) * P_ + i) * O_], action, &x_[row * width]);
    });
    state0_.assign(static_cast<std::size_t>(R) * 2 * hidden_, 0.0f);
    const nn::Var states = network_->lstm.Sequence(tape, tape.Constant(x_.data(), rows, width),
                                                   tape.Constant(state0_.data(), R, 2 * hidden_), layout_.Mask(tape),
                                                   layout_.Steps());
    // The hidden half of each agent's state at its last step.
    return network_->head.Forward(tape, nn::SliceCols(nn::LastRows(states, layout_), 0, hidden_));
  }

  void DoBegin(const Environment& env) override {
    const std::size_t slots = static_cast<std::size_t>(env.Spec().num_envs) * P_;
    state_.assign(slots * 2 * hidden_, 0.0f);
    x_online_.assign(slots * (O_ + K_), 0.0f);
    mask_online_.assign(slots, 0.0f);
    done_rows_.reserve(slots);
    going_rows_.reserve(slots);
    observations_.assign(env.Observations().begin(), env.Observations().end());
    alive_.assign(env.Alive().begin(), env.Alive().end());
  }

  void DoObserve(const Environment& env, std::span<const int32_t> actions, std::span<float> terminal,
                 std::span<float> running) override {
    const std::size_t slots = alive_.size();
    const int width = O_ + K_;
    for (std::size_t k = 0; k < slots; ++k) {
      float* row = &x_online_[k * width];
      mask_online_[k] = alive_[k] ? 1.0f : 0.0f;
      if (alive_[k]) {
        Input(&observations_[k * O_], actions[k], row);
      } else {
        std::fill_n(row, width, 0.0f);
      }
    }
    nn::Tape& tape = tape_;
    tape.Reset();
    const nn::Var next = network_->lstm.Step(tape, tape.Constant(x_online_.data(), static_cast<int>(slots), width),
                                             tape.Constant(state_.data(), static_cast<int>(slots), 2 * hidden_),
                                             tape.Constant(mask_online_.data(), static_cast<int>(slots), 1));
    std::copy_n(tape.Value(next).data(), state_.size(), state_.begin());
    const auto done = env.AgentDone();
    done_rows_.clear();
    for (std::size_t k = 0; k < slots; ++k) {
      if (done[k]) done_rows_.push_back(static_cast<int32_t>(k));
    }
    // R of the rows' trajectories: the head on their hidden state.
    const auto score = [&](const std::vector<int32_t>& score_rows, std::span<float> out) {
      if (score_rows.empty()) return;
      const nn::Var h = nn::SliceCols(tape.Constant(state_.data(), static_cast<int>(slots), 2 * hidden_), 0, hidden_);
      const auto r = tape.Value(network_->head.Forward(tape, nn::GatherRows(h, score_rows)));
      for (std::size_t j = 0; j < score_rows.size(); ++j) out[score_rows[j]] = r(static_cast<int>(j), 0);
    };
    score(done_rows_, terminal);
    if (!running.empty()) {
      going_rows_.clear();
      for (std::size_t k = 0; k < slots; ++k) {
        if (alive_[k] && !done[k]) going_rows_.push_back(static_cast<int32_t>(k));
      }
      score(going_rows_, running);
    }
    const auto episode_done = env.EpisodeDone();
    for (int e = 0; e < env.Spec().num_envs; ++e) {
      if (episode_done[e]) std::fill_n(state_.begin() + static_cast<std::ptrdiff_t>(e) * P_ * 2 * hidden_, P_ * 2 * hidden_, 0.0f);
    }
    std::copy(env.Observations().begin(), env.Observations().end(), observations_.begin());
    std::copy(env.Alive().begin(), env.Alive().end(), alive_.begin());
  }

 private:
  // [standardised observation, one-hot action].
  void Input(const float* observation, int action, float* row) const {
    std::copy_n(observation, O_, row);
    statistics_->observations.Apply(row, 1);
    std::fill_n(row + O_, K_, 0.0f);
    row[O_ + action] = 1.0f;
  }

  int hidden_, head_hidden_;
  int P_ = 0, O_ = 0, K_ = 0;
  std::unique_ptr<LstmNetwork> network_;
  std::unique_ptr<LstmStatistics> statistics_;
  nn::EpisodeBatch layout_;
  std::vector<float> x_, state0_;
  nn::Tape tape_{nn::Tape::Mode::kInference};
  std::vector<float> state_, x_online_, mask_online_, observations_;
  std::vector<uint8_t> alive_;
  std::vector<int32_t> done_rows_, going_rows_;  // rows whose trajectory ended / goes on
};

}  // namespace
}  // namespace prefmarl

PREFMARL_PLUGIN("lstm") {
  using namespace prefmarl;
  registrar.Add<RewardModel>("lstm",
                             "LSTM reward model over one agent's own observations and actions (no graph), head at "
                             "its last step",
                             LstmReward::Declare(), [](const Params& p) { return std::make_unique<LstmReward>(p); });
}

// RewardEnsemble: K members of one registered reward model (the same component and parameters,
// each with its own initialisation and training seed) that is itself a RewardModel, so that
// everything taking a reward model (fine-tuning, score-reward, evaluate) takes an ensemble as it is.
//
//   RewardEnsemble ensemble(LoadedRegistry(), "gnn_gru", params, 5);
//   RewardData data = LoadRewardData(episodes_h5, labels_jsonl, labels, ensemble, seed);  // members seed + k
//   RewardEnsembleSummary s = TrainRewardEnsemble(ensemble, data, options);
//   auto rewards = PredictMemberRewards(ensemble, data);                  // [member][episode][agent]
//
// What it is as a RewardModel:
// - Score() and the online TerminalRewards() give the members' mean, (R_0 + ... + R_{K-1}) / K,
//   summed in member order; either costs K times one member's (K forward passes, K recurrent
//   states per agent online). Member(k) scores with one member at the cost of one.
// - Encode() encodes with member 0: an encoding depends only on the component, its parameters and
//   the inputs (datasets are encoded before any fit, so never on fitted state), and every member
//   shares all three, so the members' encodings are equal and any member scores what Encode() gives.
// - FitInputStatistics() fits each member; Network() and Statistics() hold every member's
//   parameters as children "member_<k>".
// - ComponentName() and ResolvedParams() are the members' (the component a file names).
// - Scale() is the ensemble's own (fitted to the mean's predictions); each member keeps its own.
// The model file holds all members (docs/formats.md, "Reward-model ensembles"); RewardModel::Load
// returns a RewardEnsemble for such a file.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/query_selector.hpp"
#include "prefmarl/reward/reward_model.hpp"
#include "prefmarl/reward/reward_training.hpp"

namespace prefmarl {

class RewardEnsemble final : public RewardModel {
 public:
  // `size` members of reward model `component` created by `registry` with `params` (its
  // defaults where null). Throws ConfigError for size < 1, and what the registry throws for the
  // component or its parameters.
  RewardEnsemble(const Registry& registry, const std::string& component, const YAML::Node& params, int size);
  ~RewardEnsemble() override;

  int Size() const { return static_cast<int>(members_.size()); }
  // Member k in [0, Size()) (std::out_of_range otherwise). Configure() configures member k with
  // seed + k, so that member 0 is the model a single fit with the same seed makes.
  RewardModel& Member(int k) { return *members_.at(static_cast<std::size_t>(k)); }
  const RewardModel& Member(int k) const { return *members_.at(static_cast<std::size_t>(k)); }

 protected:
  void DoConfigure(const RewardModelInputs& inputs, uint64_t seed) override;
  void DoEncode(const EpisodeRecord& episode, EncodedEpisode& out) const override;
  void DoFitInputStatistics(std::span<const EncodedEpisode* const> training) override;
  nn::Var DoScore(nn::Tape& tape, std::span<const EncodedEpisode* const> batch) override;
  nn::Module& DoNetwork() override;
  nn::Module& DoStatistics() override;
  void DoBegin(const Environment& env) override;
  void DoObserve(const Environment& env, std::span<const int32_t> actions, std::span<float> terminal,
                 std::span<float> running) override;
  bool DoGivesRunningRewards() const override;
  bool ReadsObservations() const override { return reads_observations_; }

 private:
  class Members;  // an nn::Module whose children are the members' networks or statistics

  std::vector<std::shared_ptr<RewardModel>> members_;
  std::unique_ptr<Members> network_, statistics_;
  bool reads_observations_ = false;
};

// The mean of per-member rewards ([member][episode][agent]) as an ensemble scores it: summed in
// member order, then times 1/K, in float. Episodes a member left empty stay empty.
std::vector<std::vector<float>> MeanOfMembers(const std::vector<std::vector<std::vector<float>>>& member_rewards);

// Every member's rewards of the episodes of `data` at the positions in `subset` (empty: all), as
// PredictRewards gives one model's: [member][episode][agent], the other episodes left empty.
// Costs K times one model's prediction.
std::vector<std::vector<std::vector<float>>> PredictMemberRewards(RewardEnsemble& ensemble, const RewardData& data,
                                                                  std::span<const std::size_t> subset = {});
// The same for any model: an ensemble's members, or a model that is no ensemble as one member.
std::vector<std::vector<std::vector<float>>> MemberRewards(RewardModel& model, const RewardData& data);

// What a query selector ranks of the episodes of `data`: their ids in data order, none labelled
// (the caller marks what is asked), and `member_rewards` ([member][episode][agent], as
// MemberRewards gives them) laid out as SelectionInput::rewards; empty `member_rewards` gives one
// member of zeros (for a selector that reads no rewards, or before there is a model).
SelectionInput SelectionOver(const RewardData& data, FeedbackLevel level,
                             const std::vector<std::vector<std::vector<float>>>& member_rewards);

struct RewardEnsembleSummary {
  // The ensemble's figures: held-out PairScores, scale and rewards of the members' mean, seconds
  // of the whole fit; the counts, epochs, history and training pairs are member 0's.
  RewardTrainingSummary ensemble;
  std::vector<RewardTrainingSummary> members;  // member k trained with seed options.seed + k
};

// Trains member k of `ensemble` (configured, e.g. by LoadRewardData) with TrainRewardModel and
// options.seed + k (its noise, validation carve-out, batch order and, with options.bootstrap, its
// resample), so the members differ in their initialisation and what they see; the held-out 20 %
// is the fixed split of every member. Then fits the ensemble's Scale() to the mean's predictions
// over the training split. options.ensemble is not read (the ensemble's Size() is). on_epoch gets
// each member's epochs with a "member" entry added.
RewardEnsembleSummary TrainRewardEnsemble(RewardEnsemble& ensemble, const RewardData& data,
                                          const RewardTrainingOptions& options);

}  // namespace prefmarl

#include "prefmarl/reward/reward_ensemble.hpp"

#include <algorithm>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl {

class RewardEnsemble::Members final : public nn::Module {
 public:
  explicit Members(std::string kind) : nn::Module(std::move(kind)) {}
  void Add(const std::string& name, nn::Module& child) {
    AddChild(name, child);
    shapes_ += (shapes_.empty() ? "" : ", ") + child.Kind() + " " + child.ShapeText();
  }
  std::string ShapeText() const override { return shapes_; }

 private:
  std::string shapes_;
};

RewardEnsemble::RewardEnsemble(const Registry& registry, const std::string& component, const YAML::Node& params,
                               int size) {
  if (size < 1) {
    throw ConfigError("reward-model ensemble of '" + component + "': size " + std::to_string(size) + " must be >= 1");
  }
  for (int k = 0; k < size; ++k) members_.push_back(registry.Create<RewardModel>(component, params));
  SetIdentity(kInterfaceName, members_.front()->ComponentName(), members_.front()->ResolvedParams());
}

RewardEnsemble::~RewardEnsemble() = default;

void RewardEnsemble::DoConfigure(const RewardModelInputs& inputs, uint64_t seed) {
  network_ = std::make_unique<Members>("reward_ensemble");
  statistics_ = std::make_unique<Members>("reward_ensemble_statistics");
  for (int k = 0; k < Size(); ++k) {
    RewardModel& member = *members_[static_cast<std::size_t>(k)];
    member.Configure(inputs, seed + static_cast<uint64_t>(k));
    network_->Add("member_" + std::to_string(k), member.Network());
    statistics_->Add("member_" + std::to_string(k), member.Statistics());
  }
}

void RewardEnsemble::DoEncode(const EpisodeRecord& episode, EncodedEpisode& out) const {
  // Member 0's Encode() also checks what only it knows: whether the model reads observations.
  out.features = members_.front()->Encode(episode).features;
}

void RewardEnsemble::DoFitInputStatistics(std::span<const EncodedEpisode* const> training) {
  for (const auto& member : members_) member->FitInputStatistics(training);
}

nn::Var RewardEnsemble::DoScore(nn::Tape& tape, std::span<const EncodedEpisode* const> batch) {
  nn::Var sum = members_.front()->Score(tape, batch);
  for (std::size_t k = 1; k < members_.size(); ++k) sum = nn::Add(sum, members_[k]->Score(tape, batch));
  return nn::Scale(sum, 1.0f / static_cast<float>(members_.size()));
}

nn::Module& RewardEnsemble::DoNetwork() { return *network_; }
nn::Module& RewardEnsemble::DoStatistics() { return *statistics_; }

void RewardEnsemble::DoBegin(const Environment& env) {
  for (const auto& member : members_) member->Begin(env, RunningRewardsAsked());
}

bool RewardEnsemble::DoGivesRunningRewards() const {
  return std::all_of(members_.begin(), members_.end(), [](const auto& member) { return member->GivesRunningRewards(); });
}

void RewardEnsemble::DoObserve(const Environment& env, std::span<const int32_t> actions, std::span<float> terminal,
                               std::span<float> running) {
  // The same float sum and scaling as DoScore(), so that online equals offline.
  for (const auto& member : members_) {
    member->Observe(env, actions);
    const std::span<const float> rewards = member->TerminalRewards(), so_far = member->RunningRewards();
    for (std::size_t k = 0; k < terminal.size(); ++k) terminal[k] += rewards[k];
    for (std::size_t k = 0; k < running.size(); ++k) running[k] += so_far[k];
  }
  const float inverse = 1.0f / static_cast<float>(members_.size());
  for (float& r : terminal) r *= inverse;
  for (float& r : running) r *= inverse;
}

std::vector<std::vector<float>> MeanOfMembers(const std::vector<std::vector<std::vector<float>>>& member_rewards) {
  if (member_rewards.empty()) return {};
  std::vector<std::vector<float>> mean = member_rewards.front();
  for (std::size_t k = 1; k < member_rewards.size(); ++k) {
    for (std::size_t e = 0; e < mean.size(); ++e) {
      for (std::size_t i = 0; i < mean[e].size(); ++i) mean[e][i] += member_rewards[k][e][i];
    }
  }
  const float inverse = 1.0f / static_cast<float>(member_rewards.size());
  for (auto& episode : mean) {
    for (float& r : episode) r *= inverse;
  }
  return mean;
}

std::vector<std::vector<std::vector<float>>> PredictMemberRewards(RewardEnsemble& ensemble, const RewardData& data,
                                                                  std::span<const std::size_t> subset) {
  std::vector<std::vector<std::vector<float>>> out;
  for (int k = 0; k < ensemble.Size(); ++k) out.push_back(PredictRewards(ensemble.Member(k), data, 64, subset));
  return out;
}

std::vector<std::vector<std::vector<float>>> MemberRewards(RewardModel& model, const RewardData& data) {
  if (auto* ensemble = dynamic_cast<RewardEnsemble*>(&model)) return PredictMemberRewards(*ensemble, data);
  return {PredictRewards(model, data)};
}

SelectionInput SelectionOver(const RewardData& data, FeedbackLevel level,
                             const std::vector<std::vector<std::vector<float>>>& member_rewards) {
  SelectionInput input;
  input.level = level;
  input.members = member_rewards.empty() ? 1 : static_cast<int>(member_rewards.size());
  input.agents = data.inputs.num_learning;
  for (const auto& e : data.episodes) input.episodes.push_back(e.id);
  input.labelled.assign(input.episodes.size(), 0);
  const std::size_t E = input.episodes.size(), P = static_cast<std::size_t>(input.agents);
  input.rewards.assign(static_cast<std::size_t>(input.members) * E * P, 0.0f);
  for (std::size_t k = 0; k < member_rewards.size(); ++k) {
    for (std::size_t e = 0; e < E; ++e) {
      std::copy(member_rewards[k][e].begin(), member_rewards[k][e].end(), &input.rewards[(k * E + e) * P]);
    }
  }
  return input;
}

}  // namespace prefmarl

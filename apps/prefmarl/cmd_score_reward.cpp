// `prefmarl score-reward --model RM.h5 --episodes E.h5 --labels L.jsonl [--json] [--rewards]`:
// held-out accuracy and NLL of a trained reward model (on a dataset it was not trained on, the
// accuracy over every pair, all unseen), and optionally every agent's reward. For an ensemble the
// figures are the members' mean's, followed by each member's.
#include <iostream>

#include <fmt/format.h>

#include "commands.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"
#include "prefmarl/reward/reward_training.hpp"

namespace prefmarl::cli {
namespace {

struct ScoreRewardArgs {
  std::string model_path, episodes_path, labels_path;
  bool json = false, rewards = false;
};

void ScoreReward(const ScoreRewardArgs& args) {
  auto model = RewardModel::Load(args.model_path, LoadedRegistry());
  const RewardData data = LoadRewardData(args.episodes_path, args.labels_path, ReadLabelFile(args.labels_path), *model);
  auto* const ensemble = dynamic_cast<RewardEnsemble*>(model.get());
  // An ensemble's mean from its members' rewards: one prediction per member, not two.
  std::vector<RewardScores> member_scores;
  if (ensemble) {
    for (auto& rewards : PredictMemberRewards(*ensemble, data)) member_scores.push_back(ScoreRewards(data, std::move(rewards)));
  }
  std::vector<std::vector<std::vector<float>>> member_rewards;
  for (const RewardScores& m : member_scores) member_rewards.push_back(m.rewards);
  const RewardScores scores = ensemble ? ScoreRewards(data, MeanOfMembers(member_rewards)) : ScoreRewardModel(*model, data);
  // On a dataset the model was not trained on every pair is unseen: its own 20 % split is no
  // held-out part of anything. A model file from before the fingerprint was recorded counts as trained here.
  const std::string trained_on = RewardModel::ReadAttribute(args.model_path, "dataset");
  const bool unseen = !trained_on.empty() && trained_on != data.dataset;
  if (args.json) {
    nlohmann::ordered_json j = scores.ToJson(data, args.rewards);
    j["model"] = args.model_path;
    j["dataset"] = data.dataset;
    j["trained_on"] = trained_on;
    j["unseen_dataset"] = unseen;
    if (unseen) j["unseen"] = j["all"];
    if (ensemble) {
      j["ensemble"] = ensemble->Size();
      j["members"] = nlohmann::ordered_json::array();
      for (std::size_t k = 0; k < member_scores.size(); ++k) {
        const nlohmann::ordered_json m = member_scores[k].ToJson(data, false);
        j["members"].push_back({{"member", k}, {"heldout", m["heldout"]}, {"all", m["all"]}});
      }
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  if (unseen) {
    std::cout << fmt::format("{} on {} ('{}', {} episodes): the model was trained on another dataset ({} is {}, the model's "
                             "{}), so every pair is unseen: accuracy on unseen data {:.2f} % over {} pairs (NLL {:.4f})\n",
                             args.model_path, args.episodes_path, data.criterion, data.episodes.size(), args.episodes_path,
                             data.dataset, trained_on, 100.0 * scores.all.accuracy, scores.all.pairs, scores.all.nll);
  } else {
    const auto summary = scores.ToJson(data, false);
    std::cout << fmt::format("{} on {} ('{}', {} episodes): held-out accuracy {:.2f} % over {} pairs (NLL {:.4f}); "
                             "all labelled episodes {:.2f} % over {} pairs; mean reward of held-out good / poor "
                             "pursuers {:.3f} / {:.3f}\n",
                             args.model_path, args.episodes_path, data.criterion, data.episodes.size(),
                             100.0 * scores.heldout.accuracy, scores.heldout.pairs, scores.heldout.nll,
                             100.0 * scores.all.accuracy, scores.all.pairs,
                             summary["heldout_reward_mean"]["good"].get<double>(),
                             summary["heldout_reward_mean"]["poor"].get<double>());
  }
  if (ensemble) {
    // On an unseen dataset every pair is unseen: then each member's accuracy over all pairs.
    std::string line = fmt::format("ensemble of {} (the figures above are the members' mean's); {} accuracy per member:",
                                   ensemble->Size(), unseen ? "unseen-data" : "held-out");
    for (std::size_t k = 0; k < member_scores.size(); ++k) {
      const PairScores& m = unseen ? member_scores[k].all : member_scores[k].heldout;
      line += fmt::format("{} {}: {:.2f} % (NLL {:.4f})", k == 0 ? "" : ",", k, 100.0 * m.accuracy, m.nll);
    }
    std::cout << line << "\n";
  }
  if (args.rewards) {
    for (std::size_t k = 0; k < data.episodes.size(); ++k) {
      std::cout << "episode " << data.episodes[k].id << ":";
      for (const float r : scores.rewards[k]) std::cout << fmt::format(" {:.4f}", r);
      std::cout << "\n";
    }
  }
}

const CommandRegistration kScoreReward("score-reward", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand(
      "score-reward", "Held-out accuracy of a reward model (on another dataset: over every pair), and per-agent rewards");
  auto args = std::make_shared<ScoreRewardArgs>();
  cmd->add_option("--model", args->model_path, "Reward model file (reward_model.h5 of fit-reward)")->required();
  cmd->add_option("--episodes", args->episodes_path, "Episode dataset (HDF5)")->required();
  cmd->add_option("--labels", args->labels_path, "Label records of one criterion (JSON Lines)")->required();
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->add_flag("--rewards", args->rewards, "Also print every agent's predicted reward");
  cmd->callback([args] { ScoreReward(*args); });
});

}  // namespace
}  // namespace prefmarl::cli

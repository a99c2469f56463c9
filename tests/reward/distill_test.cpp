// Distillation (fit-reward --distill-from, TrainRewardModel's targets): the student follows the
// teacher's rewards, not the labels; the run records its teacher; bad input is refused in one line
// before anything is written.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/error.hpp"
#include "prefmarl/reward/reward_model.hpp"
#include "reward_problems.hpp"
#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl {
namespace {

// The rewards standardised over every agent, as DistillationTargets standardises a teacher's.
std::vector<std::vector<float>> Standardised(const RewardData& data, const std::vector<std::vector<float>>& rewards, float sign) {
  std::vector<int64_t> every;
  for (const EncodedEpisode& e : data.episodes) every.push_back(e.id);
  const RewardScale scale = RewardScaleOver(data, rewards, every);
  std::vector<std::vector<float>> out = rewards;
  for (auto& episode : out) {
    for (float& r : episode) r = static_cast<float>(sign * (r - scale.mean) / scale.std);
  }
  return out;
}

TEST(Distillation, TheStudentFollowsTheTeachersRewardsNotTheLabels) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(120, 6);
  auto teacher = LoadedRegistry().Create<RewardModel>("action_mix");
  teacher->Configure(UsvInputs(), 1);
  const RewardData teacher_data = InMemoryData(*teacher, records, LeftTurnLabels(records));
  const RewardTrainingSummary taught = TrainRewardModel(*teacher, teacher_data, SmallProblemOptions(6, 4));
  ASSERT_GT(taught.heldout.accuracy, 0.8) << "the teacher must have learnt the labels for the test to mean anything";

  // A teacher that ranks every pair the other way round: a student that follows it gets the labels
  // wrong about as often as the teacher gets them right, one that read the labels would not.
  const auto reversed = Standardised(teacher_data, taught.rewards, -1.0f);
  auto student = LoadedRegistry().Create<RewardModel>("action_mix");
  student->Configure(UsvInputs(), 2);
  const RewardData data = InMemoryData(*student, records, LeftTurnLabels(records));
  const RewardTrainingSummary distilled = TrainRewardModel(*student, data, SmallProblemOptions(6, 4), &reversed);
  EXPECT_LT(distilled.heldout.accuracy, 1.0 - taught.heldout.accuracy + 0.1);
  // Its squared error to the targets fell well below that of a constant reward (1 in sd units).
  ASSERT_TRUE(std::isfinite(distilled.train_mse));
  EXPECT_LT(distilled.validation_mse, 0.5);
  ASSERT_FALSE(distilled.history.empty());
  EXPECT_TRUE(distilled.history.front().contains("train_mse"));
  EXPECT_FALSE(distilled.history.front().contains("train_nll"));
  EXPECT_LT(distilled.history.back()["train_mse"].get<double>(), distilled.history.front()["train_mse"].get<double>());
  // The training pairs' NLL is still reported, from the final model.
  EXPECT_TRUE(std::isfinite(distilled.train_nll));
  EXPECT_EQ(distilled.ToJson()["validation_mse"].get<double>(), distilled.validation_mse);
  EXPECT_FALSE(taught.ToJson().contains("train_mse"));
}

TEST(Distillation, TargetsOfAnotherShapeOrTheTeamLevelAreRefused) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(40, 7);
  auto student = LoadedRegistry().Create<RewardModel>("action_mix");
  student->Configure(UsvInputs(), 2);
  const RewardData data = InMemoryData(*student, records, LeftTurnLabels(records));
  const std::vector<std::vector<float>> too_few(data.episodes.size() - 1, std::vector<float>(5, 0.0f));
  EXPECT_THROW(TrainRewardModel(*student, data, SmallProblemOptions(6, 4), &too_few), ConfigError);
  RewardTrainingOptions team = SmallProblemOptions(6, 4);
  team.level = FeedbackLevel::kTeam;
  const std::vector<std::vector<float>> targets(data.episodes.size(), std::vector<float>(5, 0.0f));
  EXPECT_THROW(TrainRewardModel(*student, data, team, &targets), ConfigError);
}

}  // namespace
}  // namespace prefmarl

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

// 200 sampled episodes of the base policy with InCircle labels and a teacher fitted on them.
class DistillCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ProcessTempDir("distill_cli");
    episodes_ = dir_ + "/episodes.h5";
    labels_ = dir_ + "/in_circle.jsonl";
    fs::remove(episodes_);
    const std::string base = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
    ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 200 --seed 5 --num-envs 50 --out " + episodes_).exit_code, 0);
    ASSERT_EQ(RunCli("label --episodes " + episodes_ + " --evaluator in_circle --out " + labels_).exit_code, 0);
    fs::remove_all(dir_ + "/teacher");
    const CommandResult fit = RunCli(Fit() + " --out " + dir_ + "/teacher");
    ASSERT_EQ(fit.exit_code, 0) << fit.output;
    teacher_ = dir_ + "/teacher/reward_model.h5";
  }
  static std::string Fit() {
    return "fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model action_mix --set max_epochs=3";
  }
  static std::string dir_, episodes_, labels_, teacher_;
};
std::string DistillCli::dir_, DistillCli::episodes_, DistillCli::labels_, DistillCli::teacher_;

TEST_F(DistillCli, ARunRecordsItsTeacherAndReportsTheSquaredError) {
  const std::string out = dir_ + "/student";
  fs::remove_all(out);
  const CommandResult fit = RunCli(Fit() + " --distill-from " + teacher_ + " --json --out " + out);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const auto config = Lines(out + "/config.yaml");
  EXPECT_NE(std::find(config.begin(), config.end(), "distill_from: " + teacher_), config.end());
  const auto metrics = Lines(out + "/metrics.csv");
  ASSERT_FALSE(metrics.empty());
  EXPECT_EQ(metrics.front().rfind("epoch,train_mse,validation_mse,validation_nll,", 0), 0u) << metrics.front();
  const nlohmann::json summary = ReadJson(out + "/summary.json");
  EXPECT_EQ(summary["distilled_from"], teacher_);
  EXPECT_EQ(RewardModel::ReadAttribute(out + "/reward_model.h5", "distilled_from"), teacher_);
  EXPECT_EQ(RewardModel::ReadAttribute(teacher_, "distilled_from"), "");
  EXPECT_LT(summary["validation_mse"].get<double>(), 1.0);
  const auto report = Lines(out + "/report.md");
  EXPECT_TRUE(std::any_of(report.begin(), report.end(),
                          [](const std::string& line) { return line.find("**Distilled from `") != std::string::npos; }));
  // The student is a reward model like any other: score-reward reads it.
  EXPECT_EQ(RunCli("score-reward --model " + out + "/reward_model.h5 --episodes " + episodes_ + " --labels " + labels_).exit_code, 0);
}

TEST_F(DistillCli, AMissingTeacherAnEnsembleOrABootstrapIsRefusedBeforeAnythingIsWritten) {
  const std::string out = dir_ + "/refused";
  fs::remove_all(out);
  const CommandResult missing = RunCli(Fit() + " --distill-from " + dir_ + "/no_such_model.h5 --out " + out);
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("--distill-from '" + dir_ + "/no_such_model.h5' is not a file"), std::string::npos)
      << missing.output;
  const CommandResult ensemble = RunCli(Fit() + " --distill-from " + teacher_ + " --ensemble 2 --out " + out);
  EXPECT_EQ(ensemble.exit_code, 1) << ensemble.output;
  EXPECT_NE(ensemble.output.find("got ensemble 2, bootstrap false, level agent"), std::string::npos) << ensemble.output;
  const CommandResult bootstrap = RunCli(Fit() + " --distill-from " + teacher_ + " --bootstrap --out " + out);
  EXPECT_EQ(bootstrap.exit_code, 1) << bootstrap.output;
  EXPECT_NE(bootstrap.output.find("got ensemble 1, bootstrap true, level agent"), std::string::npos) << bootstrap.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace prefmarl::testing

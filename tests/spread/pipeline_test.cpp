// The spread game through the whole pipeline as a user runs it, on small budgets: train, rollout,
// render, label with keeps_distance, fit-reward (lstm and action_mix; gnn_gru refuses the game),
// finetune. The spread plugins live in a folder of their own (plugins/spread/CMakeLists.txt), put
// on PREFMARL_PLUGIN_PATH here as a user does.
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/episode_io.hpp"
#include "support/process.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

const std::string kTiny = std::string(PREFMARL_SPREAD_TEST_DIR) + "/tiny.yaml";

nlohmann::json JsonSummary(const CommandResult& result) {
  const auto start = result.output.find("{\n");
  return start == std::string::npos ? nlohmann::json() : nlohmann::json::parse(result.output.substr(start));
}

class SpreadPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("PREFMARL_PLUGIN_PATH", PREFMARL_SPREAD_PLUGIN_DIR, 1);
    dir_ = ProcessTempDir("spread_pipeline");
    fs::remove_all(dir_ + "/runs");
    const auto train = RunCli("train --config " + kTiny + " --set runs_dir=" + dir_ + "/runs");
    ASSERT_EQ(train.exit_code, 0) << train.output;
    policy_ = dir_ + "/runs/tiny_spread/policy.h5";
    episodes_ = dir_ + "/episodes.h5";
    labels_ = dir_ + "/keeps_distance.jsonl";
    fs::remove(episodes_);
    fs::remove(labels_);
    const auto rollout = RunCli("rollout --env spread --policy " + policy_ + " --episodes 600 --seed 7 --num-envs 30 --out " + episodes_);
    ASSERT_EQ(rollout.exit_code, 0) << rollout.output;
    const auto label = RunCli("label --episodes " + episodes_ + " --evaluator keeps_distance --out " + labels_);
    ASSERT_EQ(label.exit_code, 0) << label.output;
  }
  static std::string dir_, policy_, episodes_, labels_;
};
std::string SpreadPipeline::dir_, SpreadPipeline::policy_, SpreadPipeline::episodes_, SpreadPipeline::labels_;

TEST_F(SpreadPipeline, RolloutRecordsTheGameAndRenderDrawsItsLandmarks) {
  const EpisodeReader reader(episodes_);
  ASSERT_EQ(reader.NumEpisodes(), 600);
  const EpisodeRecord first = reader.Read(0);
  EXPECT_EQ(first.environment, "spread");
  EXPECT_EQ(first.length, 25);
  EXPECT_GE(first.FieldIndex("vx"), 0);
  EXPECT_GE(first.EventKind("collision"), 0);
  const std::string svg = dir_ + "/episode0.svg";
  fs::remove(svg);
  const auto render = RunCli("render --episodes " + episodes_ + " --index 0 --evaluator keeps_distance --out " + svg);
  ASSERT_EQ(render.exit_code, 0) << render.output;
  std::ifstream in(svg);
  const std::string picture((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(picture.find("landmark-0"), std::string::npos);
}

TEST_F(SpreadPipeline, LabelsJudgeEveryAgentWithBothVerdicts) {
  std::ifstream in(labels_);
  int records = 0, good = 0, poor = 0;
  for (std::string line; std::getline(in, line);) {
    const auto record = nlohmann::json::parse(line);
    ++records;
    ASSERT_EQ(record["agents"].size(), 3u) << line;
    for (const auto& agent : record["agents"]) (agent["verdict"] == "good" ? good : poor) += 1;
  }
  EXPECT_EQ(records, 600);
  EXPECT_EQ(good + poor, 1800);
  EXPECT_GT(good, 180);  // both verdicts are common, so the labels can teach a reward model
  EXPECT_GT(poor, 180);
}

TEST_F(SpreadPipeline, RewardModelsFitTheLabelsAndFinetuneWritesAPolicy) {
  const std::string lstm = dir_ + "/rm_lstm", mix = dir_ + "/rm_mix", finetuned = dir_ + "/finetuned";
  fs::remove_all(lstm);
  fs::remove_all(mix);
  fs::remove_all(finetuned);
  const auto fit = RunCli("fit-reward --episodes " + episodes_ + " --labels " + labels_ +
                          " --model lstm --set hidden=16 --set head_hidden=16 --json --out " + lstm);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  // Well above chance (0.5) on the held-out pairs of keeps_distance (0.84 when written).
  EXPECT_GT(JsonSummary(fit)["heldout_accuracy"].get<double>(), 0.7) << fit.output;
  const auto fit_mix = RunCli("fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model action_mix --out " + mix);
  ASSERT_EQ(fit_mix.exit_code, 0) << fit_mix.output;
  EXPECT_TRUE(fs::exists(mix + "/reward_model.h5"));

  const auto tuned = RunCli("finetune --config " + kTiny + " --policy " + policy_ + " --reward-model " + lstm +
                            "/reward_model.h5 --lambda 1 --out " + finetuned);
  ASSERT_EQ(tuned.exit_code, 0) << tuned.output;
  EXPECT_TRUE(fs::exists(finetuned + "/policy.h5"));
  EXPECT_TRUE(fs::exists(finetuned + "/evaluation.json"));
}

TEST_F(SpreadPipeline, GnnGruRefusesTheGameNamingTheFieldsItNeeds) {
  const std::string out = dir_ + "/rm_gnn";
  fs::remove_all(out);
  const auto fit = RunCli("fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model gnn_gru --out " + out);
  EXPECT_EQ(fit.exit_code, 1) << fit.output;
  EXPECT_EQ(fit.output,
            "prefmarl: error: reward model 'gnn_gru' reads the state fields theta, v, life (count) of usv_pursuit's "
            "records, in that order; the environment declares vx, vy, contacts (count)\n");
  EXPECT_FALSE(fs::exists(out + "/reward_model.h5"));
}

}  // namespace
}  // namespace prefmarl::testing

// `fit-reward --ensemble K [--bootstrap]`, `score-reward` and `finetune --member k` on an
// ensemble's file, as a user runs them: one model file of K members, each member's figures
// reported, --ensemble 1 the single model's file, and bad input refused in one line.
#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

std::string Dir() { return ProcessTempDir("ensemble_cli"); }

const std::string kBase = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
const std::string kFinetuneConfig = std::string(PREFMARL_SOURCE_DIR) + "/tests/finetune/tiny.yaml";

nlohmann::json JsonOf(const CommandResult& result) {
  const auto start = result.output.find("{\n");
  EXPECT_NE(start, std::string::npos) << result.output;
  return nlohmann::json::parse(result.output.substr(start == std::string::npos ? 0 : start));
}

// 200 sampled episodes of the base policy with InCircle labels, and an ensemble of 3 fitted on
// them (action_mix, bootstrap resamples), made once.
class EnsembleCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    episodes_ = Dir() + "/episodes.h5";
    labels_ = Dir() + "/in_circle.jsonl";
    fs::remove(episodes_);
    ASSERT_EQ(RunCli("rollout --policy " + kBase + " --episodes 200 --seed 5 --num-envs 50 --out " + episodes_).exit_code, 0);
    ASSERT_EQ(RunCli("label --episodes " + episodes_ + " --evaluator in_circle --out " + labels_).exit_code, 0);
    fit_ = Dir() + "/ensemble";
    fs::remove_all(fit_);
    const CommandResult fit = RunCli(FitFlags() + " --ensemble 3 --bootstrap --json --out " + fit_);
    ASSERT_EQ(fit.exit_code, 0) << fit.output;
    fit_json_ = JsonOf(fit);
  }
  static std::string FitFlags() {
    return "fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model action_mix --seed 3 --set max_epochs=3";
  }
  static std::string episodes_, labels_, fit_;
  static nlohmann::json fit_json_;
};
std::string EnsembleCli::episodes_, EnsembleCli::labels_, EnsembleCli::fit_;
nlohmann::json EnsembleCli::fit_json_;

TEST_F(EnsembleCli, FitRewardWritesOneFileAndScoreRewardReportsTheEnsembleAndEachMember) {
  ASSERT_EQ(fit_json_["members"].size(), 3u) << fit_json_.dump(2);
  for (const char* file : {"config.yaml", "metrics.csv", "reward_model.h5", "summary.json", "report.md"}) {
    EXPECT_TRUE(fs::exists(fit_ + "/" + file)) << file;
  }
  const auto config = Lines(fit_ + "/config.yaml");
  EXPECT_NE(std::find(config.begin(), config.end(), "  ensemble: 3"), config.end());
  EXPECT_NE(std::find(config.begin(), config.end(), "  bootstrap: true"), config.end());
  // Every member's epochs, by member.
  const auto metrics = Lines(fit_ + "/metrics.csv");
  ASSERT_FALSE(metrics.empty());
  EXPECT_EQ(metrics.front().rfind("member,epoch,", 0), 0u) << metrics.front();
  EXPECT_EQ(metrics.size(), 1u + 3u * 3u);

  const std::string model = fit_ + "/reward_model.h5";
  const CommandResult score =
      RunCli("score-reward --model " + model + " --episodes " + episodes_ + " --labels " + labels_ + " --json");
  ASSERT_EQ(score.exit_code, 0) << score.output;
  const auto scored = JsonOf(score);
  EXPECT_EQ(scored["ensemble"], 3);
  EXPECT_NEAR(scored["heldout"]["accuracy"].get<double>(), fit_json_["heldout_accuracy"].get<double>(), 1e-12);
  ASSERT_EQ(scored["members"].size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(scored["members"][k]["heldout"]["accuracy"].get<double>(),
                fit_json_["members"][k]["heldout_accuracy"].get<double>(), 1e-12)
        << "member " << k;
  }
  const CommandResult text = RunCli("score-reward --model " + model + " --episodes " + episodes_ + " --labels " + labels_);
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("ensemble of 3 (the figures above are the members' mean's); held-out accuracy per member: 0: "),
            std::string::npos)
      << text.output;
}

TEST_F(EnsembleCli, AnEnsembleOfOneIsTheSingleModelAndZeroMembersAreRefused) {
  const std::string plain = Dir() + "/plain", one = Dir() + "/one";
  fs::remove_all(plain);
  fs::remove_all(one);
  ASSERT_EQ(RunCli(FitFlags() + " --out " + plain).exit_code, 0);
  ASSERT_EQ(RunCli(FitFlags() + " --ensemble 1 --out " + one).exit_code, 0);
  // Every dataset and attribute the same.
  const CommandResult diff = RunCommand("h5diff " + plain + "/reward_model.h5 " + one + "/reward_model.h5");
  EXPECT_EQ(diff.exit_code, 0) << diff.output;
  const CommandResult dump = RunCommand("h5dump -A " + one + "/reward_model.h5");
  EXPECT_EQ(dump.output.find("member_0"), std::string::npos) << "one model has no member groups";
  EXPECT_EQ(dump.output.find("ensemble_size"), std::string::npos);

  ExpectRefusal(FitFlags() + " --ensemble 0 --out " + Dir() + "/zero", "--ensemble 0 must be >= 1", Dir() + "/zero");
  ExpectRefusal(FitFlags() + " --set ensemble=0 --out " + Dir() + "/zero", "ensemble", Dir() + "/zero");
}

TEST_F(EnsembleCli, FinetuneUsesTheMeanOrOneMember) {
  const std::string model = fit_ + "/reward_model.h5";
  auto finetune = [&](const std::string& out, const std::string& flags) {
    fs::remove_all(out);
    return RunCli("finetune --config " + kFinetuneConfig + " --policy " + kBase + " --reward-model " + model +
                  " --lambda 5 --json --out " + out + " " + flags);
  };
  ExpectRefusal("finetune --config " + kFinetuneConfig + " --policy " + kBase + " --reward-model " + model +
                    " --member 3 --out " + Dir() + "/member3",
                "reward_member 3 is not a member of " + model + " (an ensemble of 3, members 0 to 2)", Dir() + "/member3");
  const std::string mean = Dir() + "/mean", member = Dir() + "/member1";
  const CommandResult by_mean = finetune(mean, "");
  ASSERT_EQ(by_mean.exit_code, 0) << by_mean.output;
  const CommandResult by_member = finetune(member, "--member 1");
  ASSERT_EQ(by_member.exit_code, 0) << by_member.output;
  const auto config = Lines(member + "/config.yaml");
  EXPECT_NE(std::find(config.begin(), config.end(), "  reward_member: 1"), config.end());
  // Other rewards, another policy.
  EXPECT_NE(PolicyWeights(mean + "/policy.h5"), PolicyWeights(member + "/policy.h5"));
  std::ifstream report(member + "/report.md");
  const std::string report_text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(report_text.find("member 1 of an ensemble of 3"), std::string::npos) << report_text;
}

}  // namespace
}  // namespace prefmarl::testing

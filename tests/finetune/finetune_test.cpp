// `prefmarl finetune` as a user runs it: lambda = 0 is plain IPPO continuation bitwise, a learned
// reward changes what is learned, the result is scored beside the starting policy, and bad input
// is refused in one line with nothing written.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/hdf5.hpp"
#include "support/file_damage.hpp"
#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

std::string Dir() { return ProcessTempDir("finetune"); }

const std::string kConfig = std::string(PREFMARL_FINETUNE_TEST_DIR) + "/tiny.yaml";
const std::string kBase = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A small InCircle reward model of base-policy episodes, made once.
class Finetune : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string episodes = Dir() + "/episodes.h5", labels = Dir() + "/in_circle.jsonl";
    model_ = Dir() + "/rm";
    fs::remove(episodes);
    fs::remove_all(model_);
    ASSERT_EQ(RunCli("rollout --policy " + kBase + " --episodes 120 --seed 3 --num-envs 40 --out " + episodes).exit_code, 0);
    ASSERT_EQ(RunCli("label --episodes " + episodes + " --evaluator in_circle --out " + labels).exit_code, 0);
    const auto fit = RunCli("fit-reward --episodes " + episodes + " --labels " + labels +
                            " --model lstm --set hidden=8 --set head_hidden=8 --set max_epochs=2 --out " + model_);
    ASSERT_EQ(fit.exit_code, 0) << fit.output;
    model_ += "/reward_model.h5";
  }
  static CommandResult Run(const std::string& out, const std::string& flags) {
    fs::remove_all(out);
    return RunCli("finetune --config " + kConfig + " --policy " + kBase + " --reward-model " + model_ + " --out " + out +
                  " " + flags);
  }
  static std::string model_;
};
std::string Finetune::model_;

TEST_F(Finetune, LambdaZeroIsPlainContinuationAndALearnedRewardChangesTheResult) {
  const std::string zero = Dir() + "/zero", plain = Dir() + "/plain", five = Dir() + "/five";
  const auto r0 = Run(zero, "--lambda 0");
  ASSERT_EQ(r0.exit_code, 0) << r0.output;
  fs::remove_all(plain);
  const auto rp = RunCli("train --config " + kConfig + " --set runs_dir=" + plain + " --set algorithm.params.init_from=" + kBase);
  ASSERT_EQ(rp.exit_code, 0) << rp.output;
  const std::string plain_run = plain + "/tiny_finetune";
  EXPECT_EQ(PolicyWeights(zero + "/policy.h5"), PolicyWeights(plain_run + "/policy.h5"));
  EXPECT_EQ(DeterministicMetrics(zero + "/metrics.csv"), DeterministicMetrics(plain_run + "/metrics.csv"));
  EXPECT_EQ(ReadJson(zero + "/evaluation.json")["evaluations"], ReadJson(plain_run + "/evaluation.json")["evaluations"]);

  const auto r5 = Run(five, "--lambda 5");
  ASSERT_EQ(r5.exit_code, 0) << r5.output;
  EXPECT_NE(PolicyWeights(five + "/policy.h5"), PolicyWeights(zero + "/policy.h5"));
  // The run records the section, scores the base policy on the same episodes and times the hook.
  const auto config = Lines(five + "/config.yaml");
  EXPECT_NE(std::find(config.begin(), config.end(), "  lambda: 5"), config.end());
  const auto evaluation = ReadJson(five + "/evaluation.json");
  ASSERT_EQ(evaluation["baseline_evaluations"].size(), 2u);
  EXPECT_EQ(evaluation["baseline_evaluations"], ReadJson(zero + "/evaluation.json")["baseline_evaluations"]);
  EXPECT_GT(evaluation["phase_seconds"]["reward_hook"].get<double>(), 0.0);
  EXPECT_EQ(ReadJson(zero + "/evaluation.json")["phase_seconds"].size(), 4u);
  std::ifstream report(five + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| base | greedy |"), std::string::npos) << text;
  // Every evaluator's satisfaction before and after, greedy then sampled, and the change.
  EXPECT_NE(text.find("| criterion | base greedy % | trained greedy % | change | base sampled % | trained sampled % | change |"),
            std::string::npos)
      << text;
  const auto percent = [](double share) {
    char out[32];
    std::snprintf(out, sizeof(out), "%.1f", 100.0 * share);
    return std::string(out);
  };
  ASSERT_EQ(evaluation["evaluations"][0]["criteria"].size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) {
    const std::string evaluator = evaluation["evaluations"][0]["criteria"][j]["evaluator"];
    std::string row = "| " + evaluator + " |";
    for (std::size_t k = 0; k < 2; ++k) {
      const double before = evaluation["baseline_evaluations"][k]["criteria"][j]["satisfaction"].get<double>();
      const double after = evaluation["evaluations"][k]["criteria"][j]["satisfaction"].get<double>();
      char change[32];
      std::snprintf(change, sizeof(change), "%+.1f", 100.0 * (after - before));
      row.append(" ").append(percent(before)).append(" | ").append(percent(after)).append(" | ").append(change).append(" |");
    }
    EXPECT_NE(text.find(row + "\n"), std::string::npos) << row << "\n" << text;
  }
  EXPECT_NE(text.find("at lambda 5"), std::string::npos) << text;
}

// delivery potential pays the same learned return along each trajectory (LearnedRewardHook's test
// checks the sums): another learning signal, so another policy; the run records the choice and
// its discount, and the report says how the reward was paid.
TEST_F(Finetune, ThePotentialDeliveryIsRecordedAndLearnsOtherwise) {
  const std::string terminal = Dir() + "/terminal5", potential = Dir() + "/potential5";
  const auto rt = Run(terminal, "--lambda 5");
  ASSERT_EQ(rt.exit_code, 0) << rt.output;
  const auto rp = Run(potential, "--lambda 5 --set finetune.delivery=potential --set finetune.discount=0.99");
  ASSERT_EQ(rp.exit_code, 0) << rp.output;
  EXPECT_NE(PolicyWeights(potential + "/policy.h5"), PolicyWeights(terminal + "/policy.h5"));
  const auto config = Lines(potential + "/config.yaml");
  EXPECT_NE(std::find(config.begin(), config.end(), "  delivery: potential"), config.end());
  EXPECT_NE(std::find(config.begin(), config.end(), "  discount: 0.99"), config.end());
  const auto defaults = Lines(terminal + "/config.yaml");
  EXPECT_NE(std::find(defaults.begin(), defaults.end(), "  delivery: terminal"), defaults.end());
  std::ifstream report(potential + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("as potential-based shaping on the running prediction of R, discount 0.99"), std::string::npos) << text;
}

// A resumed run reads the files it started from: a reward model replaced under the same name is
// refused, naming it; with the original put back the run resumes.
TEST_F(Finetune, AResumeRefusesARewardModelReplacedUnderTheSameName) {
  const std::string out = Dir() + "/replaced", rm = Dir() + "/replaced_rm.h5", other = Dir() + "/other_rm";
  fs::remove_all(out);
  fs::remove_all(other);
  fs::copy_file(model_, rm, fs::copy_options::overwrite_existing);
  const std::string command = "finetune --config " + kConfig + " --policy " + kBase + " --reward-model " + rm +
                              " --lambda 1 --out " + out;
  const auto first = RunCli(command + " --set total_env_steps=2000");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto fit = RunCli("fit-reward --episodes " + Dir() + "/episodes.h5 --labels " + Dir() +
                          "/in_circle.jsonl --model lstm --set hidden=8 --set head_hidden=8 --set max_epochs=1 --seed 2 "
                          "--out " + other);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  fs::copy_file(other + "/reward_model.h5", rm, fs::copy_options::overwrite_existing);
  const auto config_before = Lines(out + "/config.yaml");

  const auto refused = RunCli(command + " --resume");
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find("cannot resume: finetune.reward_model " + rm +
                                " is not the file the run started from: its content changed"),
            std::string::npos)
      << refused.output;
  EXPECT_EQ(Lines(out + "/config.yaml"), config_before);

  fs::copy_file(model_, rm, fs::copy_options::overwrite_existing);
  const auto resumed = RunCli(command + " --resume");
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
}

// A reward model damaged on disk is refused before anything is trained, naming the file and the
// array, instead of rewarding what its damaged weights happen to prefer.
TEST_F(Finetune, ARewardModelWithFlippedBytesIsRefused) {
  const std::string damaged = Dir() + "/flipped_rm.h5", out = Dir() + "/flipped";
  fs::copy_file(model_, damaged, fs::copy_options::overwrite_existing);
  std::string largest;
  std::vector<float> values;
  {
    const h5::File file = h5::File::OpenReadOnly(model_);
    const h5::Group network = file.Root().OpenGroup("network");
    for (const std::string& name : network.Children()) {
      std::vector<float> array = network.Read<float>(name);
      if (array.size() > values.size()) largest = name, values = std::move(array);
    }
  }
  FlipArrayMiddle(damaged, values.data(), values.size());
  ExpectRefusal("finetune --config " + kConfig + " --policy " + kBase + " --reward-model " + damaged + " --out " + out,
                damaged + ":/network/" + largest + ": the array does not match its checksum", out);
}

TEST_F(Finetune, BadInputGivesOneLineAndWritesNothing) {
  const std::string out = Dir() + "/bad", junk = Dir() + "/junk.h5";
  {
    std::ofstream file(junk);
    file << "not a model";
  }
  struct Case {
    std::string args, expected;
  };
  const std::string common = "finetune --config " + kConfig + " --out " + out;
  const std::vector<Case> cases = {
      {common + " --policy " + kBase + " --reward-model " + model_ + " --lambda -1", "lambda"},
      {common + " --policy " + Dir() + "/missing.h5 --reward-model " + model_, "policy '" + Dir() + "/missing.h5' is not a file"},
      {common + " --policy " + kBase, "reward_model '' is not a file"},
      {common + " --policy " + kBase + " --reward-model " + junk, "junk.h5"},
      {common + " --policy " + kBase + " --reward-model " + model_ + " --set environment.params.num_pursuers=3",
       "was made for"},
      {common + " --policy " + kBase + " --reward-model " + model_ + " --set finetune.lamda=2", "lamda"},
      {common + " --policy " + kBase + " --reward-model " + model_ + " --set finetune.delivery=sideways", "delivery"},
      {common + " --policy " + kBase + " --reward-model " + model_ + " --set finetune.discount=1.5", "discount"},
  };
  for (const auto& c : cases) ExpectRefusal(c.args, c.expected, out);
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A run folder is never shared with the run's inputs: a policy under a name the run writes
// (policy.h5), one elsewhere in the folder, or the reward model there, is refused before anything
// is written, and the input is left as it was.
TEST_F(Finetune, AnOutFolderThatHoldsAnInputIsRefusedAndTheInputKept) {
  const std::string out = Dir() + "/holds";
  fs::remove_all(out);
  fs::create_directories(out);
  fs::copy_file(kBase, out + "/policy.h5");
  fs::copy_file(kBase, out + "/start.h5");
  fs::copy_file(model_, out + "/rm.h5");
  const std::string policy = Bytes(kBase);
  const std::string common = "finetune --config " + kConfig + " --out " + out;
  ExpectRefusal(common + " --policy " + out + "/policy.h5 --reward-model " + model_,
                "--out " + out + ": writing " + out + "/policy.h5 would replace --policy " + out +
                    "/policy.h5, an input of the command; a folder a command writes never holds its inputs",
                out + "/config.yaml");
  ExpectRefusal(common + " --resume --policy " + out + "/policy.h5 --reward-model " + model_,
                "writing " + out + "/policy.h5 would replace --policy", out + "/config.yaml");
  ExpectRefusal(common + " --policy " + out + "/start.h5 --reward-model " + model_,
                "--out " + out + " holds --policy " + out + "/start.h5, an input of the command", out + "/config.yaml");
  ExpectRefusal(common + " --policy " + kBase + " --reward-model " + out + "/rm.h5",
                "--out " + out + " holds --reward-model " + out + "/rm.h5", out + "/config.yaml");
  // Through another spelling of the folder.
  ExpectRefusal("finetune --config " + kConfig + " --out " + out + "/../holds/ --policy " + out + "/policy.h5 --reward-model " +
                    model_,
                "would replace --policy " + out + "/policy.h5", out + "/config.yaml");
  EXPECT_EQ(Bytes(out + "/policy.h5"), policy);
  EXPECT_FALSE(fs::exists(out + "/log.txt"));
}

}  // namespace
}  // namespace prefmarl::testing

// IPPO through the CLI: a run folder, exact resume after an interruption, and learning.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/stages/train_stage.hpp"
#include "support/file_damage.hpp"
#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl {
namespace {
namespace fs = std::filesystem;
using testing::DeterministicMetrics;
using testing::Lines;
using testing::PolicyWeights;

std::string Config(const std::string& name) { return std::string(PREFMARL_IPPO_TEST_DIR) + "/" + name; }

std::string RunsDir(const std::string& test) {
  const std::string dir = std::string(PREFMARL_BINARY_DIR) + "/tests/ippo/runs_" + test;
  fs::remove_all(dir);
  return dir;
}

// The weights of `policy`, through a policy file at `path`.
std::map<std::string, std::vector<float>> StateOf(const Policy& policy, const std::string& path) {
  auto file = h5::File::Create(path);
  auto group = file.Root().CreateGroup("policy");
  policy.SaveState(group);
  file.Commit();
  return PolicyWeights(path);
}

TEST(Ippo, WritesARunFolder) {
  const std::string runs = RunsDir("folder");
  const auto r = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string run = runs + "/tiny";
  for (const char* file : {"config.yaml", "log.txt", "metrics.csv", "policy.h5"}) {
    EXPECT_TRUE(fs::exists(run + "/" + file)) << file;
  }
  // 20 iterations of 200 env steps, a checkpoint every 5; the newest 3 (keep_checkpoints) are kept.
  EXPECT_EQ(Lines(run + "/metrics.csv").size(), 21u);
  EXPECT_FALSE(fs::exists(run + "/checkpoints/step_000000001000.h5"));
  for (const char* kept : {"2000", "3000", "4000"}) {
    EXPECT_TRUE(fs::exists(run + "/checkpoints/step_00000000" + std::string(kept) + ".h5")) << kept;
  }
  // The saved config has every default written out.
  const auto config = Lines(run + "/config.yaml");
  const std::string text = [&] { std::string t; for (auto& l : config) t += l + "\n"; return t; }();
  EXPECT_NE(text.find("gae_lambda: 0.98"), std::string::npos) << text;
  EXPECT_NE(text.find("attack_range: 150"), std::string::npos) << text;
  // A second fresh run into the same folder is refused.
  const auto again = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs);
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("a run already exists there"), std::string::npos) << again.output;
}

TEST(Ippo, ResumeAfterAnInterruptionMatchesAnUninterruptedRun) {
  const std::string runs = RunsDir("resume");
  const auto full = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                                    " --set name=full");
  ASSERT_EQ(full.exit_code, 0) << full.output;
  // Simulate a crash after the second checkpoint: the later checkpoints and the final policy are
  // gone, metrics.csv has rows past the checkpoint.
  fs::copy(runs + "/full", runs + "/cut", fs::copy_options::recursive);
  fs::remove(runs + "/cut/policy.h5");
  fs::remove(runs + "/cut/checkpoints/step_000000003000.h5");
  fs::remove(runs + "/cut/checkpoints/step_000000004000.h5");
  // The config names the run; give the copy its own name so the comparison is of the folders.
  {
    auto lines = Lines(runs + "/cut/config.yaml");
    std::ofstream out(runs + "/cut/config.yaml");
    for (auto& line : lines) out << (line == "name: full" ? "name: cut" : line) << "\n";
  }
  const auto resumed = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                                       " --set name=cut --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed from"), std::string::npos) << resumed.output;
  EXPECT_EQ(PolicyWeights(runs + "/full/policy.h5"), PolicyWeights(runs + "/cut/policy.h5"));
  EXPECT_EQ(DeterministicMetrics(runs + "/full/metrics.csv"), DeterministicMetrics(runs + "/cut/metrics.csv"));
  // The resumed invocation trained the 2,000 steps after its checkpoint, and its rate is of those.
  const auto full_figures = testing::ReadJson(runs + "/full/evaluation.json");
  const auto cut_figures = testing::ReadJson(runs + "/cut/evaluation.json");
  EXPECT_EQ(full_figures["env_steps"], 4000);
  EXPECT_EQ(full_figures["trained_env_steps"], 4000);
  EXPECT_EQ(cut_figures["env_steps"], 4000);
  EXPECT_EQ(cut_figures["trained_env_steps"], 2000);
  EXPECT_DOUBLE_EQ(EnvStepsPerSecond(nlohmann::ordered_json::parse(cut_figures.dump())),
                   2000.0 / cut_figures["train_seconds"].get<double>());
}

// The rollout splits the games over the threads; each row's result is computed alone and each
// game samples from its own stream, so the first iteration's episodes (before any update, whose
// weight gradients sum per-thread partials) are bitwise the same for any thread count.
TEST(Ippo, TheRolloutDoesNotDependOnTheThreadCount) {
  const std::string runs = RunsDir("rollout_threads");
  std::vector<std::vector<std::string>> rollouts;
  for (const char* threads : {"1", "3"}) {
    const auto r = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                                   " --set name=t" + threads + " --set total_env_steps=200" +
                                   " --set algorithm.params.threads=" + threads);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto lines = Lines(runs + "/t" + threads + "/metrics.csv");
    ASSERT_EQ(lines.size(), 2u);  // header and one iteration
    std::vector<std::string> cells;
    std::stringstream row(lines[1]);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 15u);
    // env_steps, iteration, episodes, mean_return, success_rate, episode_length, samples
    rollouts.push_back({cells[0], cells[1], cells[3], cells[4], cells[5], cells[6], cells[14]});
  }
  EXPECT_EQ(rollouts[0], rollouts[1]);
}

TEST(Ippo, ResumeRefusesAChangedConfig) {
  const std::string runs = RunsDir("changed");
  ASSERT_EQ(testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs).exit_code, 0);
  const auto r = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                                 " --set algorithm.params.epochs=3 --resume");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("differs from the saved one in algorithm.params.epochs (saved 2, given 3); only "
                          "total_env_steps may change"),
            std::string::npos)
      << r.output;
}

// A checkpoint cut short (the writer killed before its data reached the disk) is reported, and
// the run resumes from the one before it, ending as an uninterrupted run does.
TEST(Ippo, ResumeSkipsACheckpointThatDoesNotRead) {
  const std::string runs = RunsDir("unreadable");
  const std::string train = "train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                            " --set total_env_steps=2000 --set name=";
  ASSERT_EQ(testing::RunCli(train + "full").exit_code, 0);
  ASSERT_EQ(testing::RunCli(train + "cut").exit_code, 0);
  fs::remove(runs + "/cut/policy.h5");
  const std::string newest = runs + "/cut/checkpoints/step_000000002000.h5";
  fs::resize_file(newest, fs::file_size(newest) / 2);
  const auto resumed = testing::RunCli(train + "cut --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("checkpoint " + newest + " does not read"), std::string::npos) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed from " + runs + "/cut/checkpoints/step_000000001000.h5 at 1000 env steps"),
            std::string::npos)
      << resumed.output;
  EXPECT_EQ(PolicyWeights(runs + "/full/policy.h5"), PolicyWeights(runs + "/cut/policy.h5"));
}

// A checkpoint whose bytes changed on disk (16 flipped in the middle of its largest array) is
// refused by its checksum, reported, and the run resumes from the one before it.
TEST(Ippo, ResumeSkipsACheckpointWhoseArraysDoNotMatchTheirChecksums) {
  const std::string runs = RunsDir("flipped");
  const std::string train = "train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                            " --set total_env_steps=2000 --set name=flipped";
  ASSERT_EQ(testing::RunCli(train).exit_code, 0);
  const std::string newest = runs + "/flipped/checkpoints/step_000000002000.h5";
  const std::vector<float> weights = h5::File::OpenReadOnly(newest).Root().Read<float>("policy/actor/layers.0.weight");
  testing::FlipArrayMiddle(newest, weights.data(), weights.size());
  const auto resumed = testing::RunCli(train + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("checkpoint " + newest + " does not read (" + newest +
                                ":/policy/actor/layers.0.weight: the array does not match its checksum"),
            std::string::npos)
      << resumed.output;
  EXPECT_NE(resumed.output.find("resumed from " + runs + "/flipped/checkpoints/step_000000001000.h5"),
            std::string::npos)
      << resumed.output;
}

// A resume starts from the files the run started from: the policy given as init_from, replaced
// under the same name by another policy of the same shape, is refused, naming the key and the file.
TEST(Ippo, ResumeRefusesAStartingPolicyReplacedUnderTheSameName) {
  const std::string runs = RunsDir("replaced_init"), init = runs + "/init.h5";
  fs::create_directories(runs);
  fs::copy_file(std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5", init);
  const std::string train = "train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                            " --set algorithm.params.init_from=" + init;
  ASSERT_EQ(testing::RunCli(train + " --set total_env_steps=2000").exit_code, 0);
  fs::copy_file(runs + "/tiny/policy.h5", init, fs::copy_options::overwrite_existing);
  const auto r = testing::RunCli(train + " --resume");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(runs + "/tiny: cannot resume: algorithm.params.init_from " + init +
                          " is not the file the run started from: its content changed"),
            std::string::npos)
      << r.output;
}

// Found before anything is created: a bad init_from leaves no folder behind. A folder without
// a checkpoint (a run stopped before its first one) starts again, fresh or with --resume.
TEST(Ippo, ARunThatNeverStartedDoesNotBlockTheNextStart) {
  const std::string runs = RunsDir("never_started");
  const std::string train = "train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                            " --set total_env_steps=200";
  const auto missing = testing::RunCli(train + " --set algorithm.params.init_from=" + runs + "/none.h5");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("algorithm 'ippo': parameter 'init_from': " + runs + "/none.h5: no such file"),
            std::string::npos)
      << missing.output;
  EXPECT_FALSE(fs::exists(runs + "/tiny"));
  for (const std::string flag : {"", " --resume"}) {
    fs::create_directories(runs + "/tiny/checkpoints");
    std::ofstream(runs + "/tiny/config.yaml") << "name: tiny\nseed: 5\n";
    const auto r = testing::RunCli(train + flag);
    EXPECT_EQ(r.exit_code, 0) << flag << ": " << r.output;
    EXPECT_EQ(Lines(runs + "/tiny/metrics.csv").size(), 2u) << flag;
    fs::remove_all(runs + "/tiny");
  }
}

TEST(Ippo, ResumeRefusesABudgetBelowTheStepsAlreadyTrained) {
  const std::string runs = RunsDir("budget");
  const std::string train = "train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs;
  ASSERT_EQ(testing::RunCli(train + " --set total_env_steps=2000").exit_code, 0);
  const auto r = testing::RunCli(train + " --set total_env_steps=1000 --resume");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("total_env_steps 1000 is below the 2000 env steps the run has already trained"),
            std::string::npos)
      << r.output;
  const auto config = Lines(runs + "/tiny/config.yaml");
  EXPECT_NE(std::find(config.begin(), config.end(), "total_env_steps: 2000"), config.end());
}

TEST(Ippo, ARunNameIsOneFolderName) {
  const std::string runs = RunsDir("names");
  for (const std::string name : {"../../escaped", "/absolute", "a/b", ".."}) {
    const auto r = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs +
                                   " --set name=" + name);
    EXPECT_EQ(r.exit_code, 1) << name;
    EXPECT_NE(r.output.find("'name' is '" + name + "'; a run name is one folder name"), std::string::npos)
        << r.output;
  }
  EXPECT_FALSE(fs::exists(runs));
  EXPECT_FALSE(fs::exists(fs::path(runs).parent_path().parent_path() / "escaped"));
}

// The lock is held here as a second `train` would hold it; the command must not run beside it.
TEST(Ippo, ASecondProcessOnARunIsRefusedWithTheHoldersPid) {
  const std::string runs = RunsDir("locked");
  const testing::HeldFolderLock lock(runs + "/tiny");
  const auto r = testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(runs + "/tiny: the run is in use by process " + lock.Pid()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(runs + "/tiny/config.yaml"));
}

// A full disk (here a file size limit that a checkpoint does not fit in): one line naming a file
// of the run, exit 1, not a crash in HDF5's shutdown at exit (139).
TEST(Ippo, ACheckpointThatDoesNotFitOnTheDiskIsOneLineAndExitOne) {
  const std::string runs = RunsDir("full");
  const auto r = testing::RunCliWithFileSizeLimit("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs, 16);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("prefmarl: error: " + runs + "/tiny/"), std::string::npos) << r.output;
}

TEST(Ippo, TrainedPolicyLoadsFromItsFileAndActs) {
  const std::string runs = RunsDir("load");
  ASSERT_EQ(testing::RunCli("train --config " + Config("tiny.yaml") + " --set runs_dir=" + runs).exit_code, 0);
  Registry& registry = LoadedRegistry();
  auto policy = MakePolicy(runs + "/tiny/policy.h5", registry);
  EXPECT_EQ(policy->ComponentName(), "ippo");
  // The loaded weights are the saved ones, and not what the same policy holds before loading.
  const auto saved = PolicyWeights(runs + "/tiny/policy.h5");
  EXPECT_EQ(StateOf(*policy, runs + "/loaded.h5"), saved);
  auto unloaded = registry.Create<Policy>(policy->ComponentName(), policy->ResolvedParams().Yaml());
  EXPECT_NE(StateOf(*unloaded, runs + "/unloaded.h5"), saved);
  auto env = registry.Create<Environment>("usv_pursuit", YAML::Load("{num_envs: 3}"));
  CollectOptions options;
  options.episodes = 3;
  options.seed = 5;
  const auto a = CollectEpisodes(*env, *policy, options, {});
  const auto b = CollectEpisodes(*env, *policy, options, {});
  EXPECT_EQ(a.episodes, 3);
  EXPECT_EQ(a.env_steps, b.env_steps);  // same seed, same episodes
  EXPECT_EQ(a.successes, b.successes);
}

TEST(Ippo, ShortTrainingClearlyBeatsTheRandomPolicy) {
  const std::string runs = RunsDir("learning");
  const auto r = testing::RunCli("train --config " + Config("learning.yaml") + " --set runs_dir=" + runs);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Registry& registry = LoadedRegistry();
  auto env = registry.Create<Environment>("usv_pursuit", YAML::Load("{num_envs: 50}"));
  CollectOptions options;
  options.episodes = 200;
  options.seed = 1234;
  options.greedy = true;
  auto trained = MakePolicy(runs + "/learning/policy.h5", registry);
  auto random = MakePolicy("random", registry);
  const CollectSummary learned = CollectEpisodes(*env, *trained, options, {});
  const CollectSummary baseline = CollectEpisodes(*env, *random, options, {});
  // Measured when this test was written: success 19 % vs 0-1 %, mean return -3.2 vs -8.
  EXPECT_GT(learned.SuccessRate(), baseline.SuccessRate() + 0.08)
      << learned.SuccessRate() << " vs " << baseline.SuccessRate();
  EXPECT_GT(learned.mean_return, baseline.mean_return + 2.0) << learned.mean_return << " vs " << baseline.mean_return;
}

// Adds `bonus` to every alive pursuer that took action 0, and counts its calls and the resets.
class ActionZeroBonus final : public RewardHook {
 public:
  explicit ActionZeroBonus(float bonus) : bonus_(bonus) {}
  void OnReset(const Environment& env) override {
    slots_ = static_cast<std::size_t>(env.Spec().num_envs) * env.Spec().num_learning;
    ++resets;
  }
  void AddRewards(const Environment& env, std::span<const int32_t> actions, std::span<float> rewards) override {
    ASSERT_EQ(actions.size(), slots_);
    ASSERT_EQ(rewards.size(), slots_);
    ++calls;
    for (std::size_t k = 0; k < slots_; ++k) {
      if (actions[k] == 0) rewards[k] += bonus_;
    }
  }
  int calls = 0, resets = 0;

 private:
  float bonus_;
  std::size_t slots_ = 0;
};

std::shared_ptr<Algorithm> SmallIppo(const std::string& extra = "") {
  return LoadedRegistry().Create<Algorithm>(
      "ippo", YAML::Load("{batch_size: 1000, minibatch_size: 250, epochs: 4, threads: 1, actor_lr: 0.003" + extra + "}"));
}

// Share of greedy action 0 of `policy` over the first step of 50 seeded episodes.
double ActionZeroShare(Policy& policy) {
  auto env = LoadedRegistry().Create<Environment>("usv_pursuit", YAML::Load("{num_envs: 50}"));
  env->Reset(77);
  std::vector<int32_t> actions(50 * 5);
  policy.Act(*env, true, actions);
  return static_cast<double>(std::count(actions.begin(), actions.end(), 0)) / static_cast<double>(actions.size());
}

TEST(Ippo, TheRewardHookIsCalledEveryStepAndItsRewardIsLearned) {
  auto env = LoadedRegistry().Create<Environment>("usv_pursuit", YAML::Load("{num_envs: 4}"));
  TrainOptions options;
  options.total_env_steps = 6000;  // 30 iterations of 50 steps of 4 games
  options.seed = 3;
  ActionZeroBonus hook(1.0f);
  options.reward_hook = &hook;
  auto with_bonus = SmallIppo();
  with_bonus->Train(*env, options);
  EXPECT_EQ(hook.calls, 30 * 50);
  EXPECT_EQ(hook.resets, 1);  // one checkpoint-free run: the batch is reset once, at the start
  options.reward_hook = nullptr;
  auto without = SmallIppo();
  without->Train(*env, options);
  const double bonus_share = ActionZeroShare(*with_bonus->CurrentPolicy());
  const double plain_share = ActionZeroShare(*without->CurrentPolicy());
  // Measured when written: 0.80 with the bonus, 0.29 without.
  EXPECT_GT(bonus_share, 0.6) << "plain training: " << plain_share;
  EXPECT_LT(plain_share, 0.5);
}

TEST(Ippo, AFrozenActorKeepsItsWeightsWhileTheCriticLearns) {
  auto env = LoadedRegistry().Create<Environment>("usv_pursuit", YAML::Load("{num_envs: 4}"));
  auto ippo = SmallIppo(", freeze_actor_steps: 2000");
  TrainOptions options;
  options.total_env_steps = 1000;
  options.seed = 4;
  ippo->Train(*env, options);  // builds the networks and trains the critic only
  const std::string dir = RunsDir("frozen");
  fs::create_directories(dir);
  const auto before = StateOf(*ippo->CurrentPolicy(), dir + "/before.h5");
  options.total_env_steps = 2000;
  ippo->Train(*env, options);
  const auto after = StateOf(*ippo->CurrentPolicy(), dir + "/after.h5");
  for (const auto& [name, values] : before) {
    if (name.rfind("actor/", 0) == 0) {
      EXPECT_EQ(values, after.at(name)) << name;
    } else {
      EXPECT_NE(values, after.at(name)) << name;
    }
  }
}

}  // namespace
}  // namespace prefmarl

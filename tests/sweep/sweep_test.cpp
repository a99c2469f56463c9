// `prefmarl sweep` as a user runs it, one process (the MPI side is in tests/mpi): a grid of tiny
// runs of each command, one after another, with a summary row each; a rerun skips them; a run is
// the command given the same flags; a failing run fails alone; bad sweep files are refused in one
// line naming the file, key and value, with nothing written.
#include <algorithm>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

const std::string kSource = PREFMARL_SOURCE_DIR;
const std::string kTiny = kSource + "/tests/ippo/tiny.yaml";

std::string Dir() { return ProcessTempDir("sweep"); }

// Writes `text` to Dir()/<name>.yaml and returns its path; `out`, the sweep folder, is removed.
std::string SweepFile(const std::string& name, const std::string& text) {
  const std::string path = Dir() + "/" + name + ".yaml";
  std::ofstream(path) << text;
  fs::remove_all(Dir() + "/" + name);
  return path;
}

// A run's figures without the timing one.
nlohmann::json Deterministic(nlohmann::json figures) {
  figures.erase("env_steps_per_s");
  return figures;
}

std::string Sweep(const std::string& name) {
  return "sweep --config " + Dir() + "/" + name + ".yaml --out " + Dir() + "/" + name;
}

// Two tiny training runs (seeds 1 and 2), scored on 10 episodes.
const std::string kTrainSweep = "command: train\n"
                                "base:\n"
                                "  config: " + kTiny + "\n"
                                "  set: {evaluation.episodes: 10, evaluation.evaluators: [in_circle]}\n"
                                "grid:\n"
                                "  set: {seed: [1, 2]}\n";

TEST(Sweep, TrainRunsOneAfterAnotherAreSkippedOnARerunAndEqualTheCommand) {
  SweepFile("train", kTrainSweep);
  const std::string out = Dir() + "/train";
  const auto first = RunCli(Sweep("train"));
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("summary: " + out + "/summary.md (2 runs: 2 ran, 0 skipped, 0 failed"), std::string::npos)
      << first.output;
  auto rows = SweepRows(out);
  ASSERT_EQ(rows.size(), 2u);
  for (const std::string name : {"seed1", "seed2"}) {
    const auto& row = rows[name];
    EXPECT_EQ(row["status"], "ran") << name;
    EXPECT_EQ(row["settings"]["set.seed"], name == "seed1" ? 1 : 2);
    EXPECT_EQ(row["figures"]["env_steps"], 4000) << row.dump();
    for (const char* figure : {"success_greedy", "in_circle_greedy", "success_sampled", "env_steps_per_s"}) {
      EXPECT_TRUE(row["figures"].contains(figure)) << figure << " " << row.dump();
    }
    EXPECT_TRUE(fs::exists(out + "/runs/" + name + "/policy.h5")) << name;
  }
  EXPECT_EQ(Lines(out + "/summary.csv").size(), 3u);
  EXPECT_NE(Lines(out + "/summary.md").size(), 0u);
  // A run is the command with the same flags, as its command line says.
  EXPECT_EQ(rows["seed2"]["command_line"], "prefmarl train --config " + kTiny +
                                               " --set evaluation.episodes=10 --set 'evaluation.evaluators=[in_circle]'"
                                               " --set seed=2 --out " + out + "/runs/seed2");
  const std::string alone = Dir() + "/train_alone";
  fs::remove_all(alone);
  const auto train = RunCli("train --config " + kTiny + " --set evaluation.episodes=10 --set 'evaluation.evaluators=[in_circle]'"
                            " --set seed=2 --set runs_dir=" + alone);
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_EQ(PolicyWeights(alone + "/tiny/policy.h5"), PolicyWeights(out + "/runs/seed2/policy.h5"));
  EXPECT_EQ(ReadJson(alone + "/tiny/evaluation.json")["evaluations"],
            ReadJson(out + "/runs/seed2/evaluation.json")["evaluations"]);

  // Rerun: both skipped, same figures. With seed1's folder removed, only seed1 runs again.
  const auto again = RunCli(Sweep("train"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("run seed1: finished earlier, skipped"), std::string::npos) << again.output;
  auto rerun = SweepRows(out);
  for (const std::string name : {"seed1", "seed2"}) {
    EXPECT_EQ(rerun[name]["status"], "skipped") << name;
    EXPECT_EQ(rerun[name]["figures"], rows[name]["figures"]) << name;
  }
  fs::remove_all(out + "/runs/seed1");
  const auto redo = RunCli(Sweep("train"));
  ASSERT_EQ(redo.exit_code, 0) << redo.output;
  rerun = SweepRows(out);
  EXPECT_EQ(rerun["seed1"]["status"], "ran");
  EXPECT_EQ(rerun["seed2"]["status"], "skipped");
  EXPECT_EQ(Deterministic(rerun["seed1"]["figures"]), Deterministic(rows["seed1"]["figures"]));
  // A changed setting makes a new run of the same name: it runs again from scratch.
  const auto changed = RunCli(Sweep("train") + " --set base.set.total_env_steps=2000");
  ASSERT_EQ(changed.exit_code, 0) << changed.output;
  for (const auto& [name, row] : SweepRows(out)) {
    EXPECT_EQ(row["status"], "ran") << name;
    EXPECT_EQ(row["figures"]["env_steps"], 2000) << name;
  }
}

TEST(Sweep, ListPrintsTheRunsAndWritesNothing) {
  SweepFile("list", "command: finetune\n"
                    "base: {policy: p.h5, set: [total_env_steps=1000]}\n"
                    "runs:\n"
                    "  - {name: a, reward-model: a.h5}\n"
                    "  - {reward-model: b.h5, set: {seed: 3}}\n"
                    "grid: {lambda: [0, 0.5]}\n");
  const std::string out = Dir() + "/list";
  fs::remove_all(out);
  const auto r = RunCli(Sweep("list") + " --list --set base.config=" + kSource + "/tests/finetune/tiny.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string config = kSource + "/tests/finetune/tiny.yaml";
  EXPECT_EQ(r.output, "a_lambda0: prefmarl finetune --config " + config + " --policy p.h5 --reward-model a.h5 --lambda 0 "
                      "--set total_env_steps=1000 --out " + out + "/runs/a_lambda0\n"
                      "a_lambda0.5: prefmarl finetune --config " + config + " --policy p.h5 --reward-model a.h5 --lambda 0.5 "
                      "--set total_env_steps=1000 --out " + out + "/runs/a_lambda0.5\n"
                      "reward-modelb.h5_seed3_lambda0: prefmarl finetune --config " + config + " --policy p.h5 "
                      "--reward-model b.h5 --lambda 0 --set total_env_steps=1000 --set seed=3 --out " + out +
                      "/runs/reward-modelb.h5_seed3_lambda0\n"
                      "reward-modelb.h5_seed3_lambda0.5: prefmarl finetune --config " + config + " --policy p.h5 "
                      "--reward-model b.h5 --lambda 0.5 --set total_env_steps=1000 --set seed=3 --out " + out +
                      "/runs/reward-modelb.h5_seed3_lambda0.5\n");
  EXPECT_FALSE(fs::exists(out));
}

TEST(Sweep, AFailingRunFailsAloneAndIsRetriedOnTheNextStart) {
  SweepFile("failing", "command: train\n"
                       "base: {config: " + kTiny + ", set: {evaluation.episodes: 0}}\n"
                       "runs:\n"
                       "  - {name: good}\n"
                       "  - {name: bad, set: {algorithm.params.no_such_parameter: 1}}\n");
  const std::string out = Dir() + "/failing";
  for (int attempt = 0; attempt < 2; ++attempt) {
    const auto r = RunCli(Sweep("failing"));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("prefmarl: error: sweep: 1 of 2 runs failed, the first 'bad': "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("no_such_parameter"), std::string::npos) << r.output;
    auto rows = SweepRows(out);
    EXPECT_EQ(rows["good"]["status"], attempt == 0 ? "ran" : "skipped");
    EXPECT_EQ(rows["bad"]["status"], "failed");
    EXPECT_NE(rows["bad"]["error"].get<std::string>().find("no_such_parameter"), std::string::npos);
    EXPECT_FALSE(ReadJson(out + "/stages/bad.json")["done"].get<bool>());
  }
}

// Reward models over two noise levels, then fine-tuning with each (the runs x the grid).
TEST(Sweep, FitRewardAndFinetuneSweeps) {
  const std::string episodes = Dir() + "/episodes.h5", labels = Dir() + "/in_circle.jsonl";
  fs::remove(episodes);
  ASSERT_EQ(RunCli("rollout --policy " + kSource + "/models/base/policy.h5 --episodes 120 --seed 3 --num-envs 40 --out " +
                   episodes).exit_code, 0);
  ASSERT_EQ(RunCli("label --episodes " + episodes + " --evaluator in_circle --out " + labels).exit_code, 0);
  SweepFile("rewards", "command: fit-reward\n"
                       "base: {episodes: " + episodes + ", labels: " + labels + ", model: lstm,\n"
                       "       set: {hidden: 8, head_hidden: 8, max_epochs: 2, threads: 1}}\n"
                       "grid: {noise: [0, 0.2]}\n");
  const auto fit = RunCli(Sweep("rewards"));
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const std::string models = Dir() + "/rewards/runs";
  const auto reward_rows = SweepRows(Dir() + "/rewards");
  ASSERT_EQ(reward_rows.size(), 2u);
  for (const std::string name : {"noise0", "noise0.2"}) {
    EXPECT_TRUE(fs::exists(models + "/" + name + "/reward_model.h5")) << name;
    EXPECT_EQ(reward_rows.at(name)["figures"]["criterion"], "in_circle");
    EXPECT_GT(reward_rows.at(name)["figures"]["heldout_accuracy"].get<double>(), 0.0);
  }
  SweepFile("finetunes", "command: finetune\n"
                         "base: {config: " + kSource + "/tests/finetune/tiny.yaml, policy: " + kSource +
                         "/models/base/policy.h5}\n"
                         "runs:\n"
                         "  - {name: clean, reward-model: " + models + "/noise0/reward_model.h5}\n"
                         "  - {name: noisy, reward-model: " + models + "/noise0.2/reward_model.h5}\n"
                         "grid: {lambda: [2]}\n");
  const auto tune = RunCli(Sweep("finetunes"));
  ASSERT_EQ(tune.exit_code, 0) << tune.output;
  const auto rows = SweepRows(Dir() + "/finetunes");
  ASSERT_EQ(rows.size(), 2u);
  for (const std::string name : {"clean_lambda2", "noisy_lambda2"}) {
    const auto& figures = rows.at(name)["figures"];
    for (const char* figure : {"success_greedy", "in_circle_greedy", "base_success_greedy", "base_in_circle_greedy"}) {
      EXPECT_TRUE(figures.contains(figure)) << name << " " << figure;
    }
    EXPECT_EQ(rows.at(name)["settings"]["lambda"], 2);
  }
  // The starting policy is scored on the same episodes in both runs.
  EXPECT_EQ(rows.at("clean_lambda2")["figures"]["base_success_greedy"], rows.at("noisy_lambda2")["figures"]["base_success_greedy"]);
}

TEST(Sweep, BadSweepFilesAreRefusedInOneLineNamingTheFileKeyAndValue) {
  const std::string tiny = "  config: " + kTiny + "\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"command: evaluate\n", "bad.yaml: 'command': 'evaluate' (line 1) is not a command a sweep runs; expected one of "
                              "train, fit-reward, finetune"},
      {"base: {config: x.yaml}\n", "bad.yaml: missing 'command' (train, fit-reward, finetune)"},
      {"command: train\ngird: {seed: [1]}\n", "bad.yaml: unknown key 'gird' (line 2; did you mean 'grid'?); valid keys: command, base, grid, runs"},
      {"command: train\nbase:\n" + tiny + "  lamda: 2\n", "bad.yaml: 'base': unknown key 'lamda' (line 4); valid keys: config, set"},
      {"command: finetune\ngrid: {lamda: [1]}\n",
       "bad.yaml: 'grid': unknown key 'lamda' (line 2; did you mean 'lambda'?); valid keys: config, policy, reward-model, "
       "lambda, set"},
      {"command: train\nbase:\n" + tiny + "grid: {set: {seed: []}}\n",
       "bad.yaml: 'grid.set.seed' is an empty list (line 4); give it at least one value, or leave the key out"},
      {"command: train\nbase:\n" + tiny + "runs: []\n",
       "bad.yaml: 'runs' is an empty list (line 4); give at least one run, or leave 'runs' out"},
      {"command: finetune\ngrid: {lambda: 2}\n", "bad.yaml: 'grid.lambda' must be a list of values"},
      {"command: finetune\ngrid: {lambda: [1, -1]}\n", "bad.yaml: 'grid.lambda': parameter 'lambda' must be"},
      {"command: fit-reward\nbase: {episodes: e.h5, labels: l.jsonl, model: lstm, level: both}\n",
       "bad.yaml: 'base': 'level' must be agent or team, got 'both' (line 2)"},
      {"command: train\n", "bad.yaml: run 'run' has no 'config'; give it in 'base' (or in every run)"},
      {"command: train\nbase:\n  config: no/such.yaml\n", "bad.yaml: run 'run': no/such.yaml: cannot open the file"},
      {"command: train\nbase:\n" + tiny + "runs: [{name: a, set: {seed: 1}}]\ngrid: {set: {seed: [2]}}\n",
       "bad.yaml: 'set.seed' is varied both in 'runs[0]' and in 'grid'; vary it in one of them"},
      {"command: train\nbase:\n" + tiny + "runs: [{name: a}, {name: a}]\n",
       "bad.yaml: runs[0] and runs[1] are both named 'a'"},
      {"command: train\nbase:\n" + tiny + "runs: [{name: ../up}]\n", "bad.yaml: 'runs[0].name': '../up' (line 4) is not a folder name"},
      {"command: train\nbase:\n" + tiny + "  set: [seed]\n", "bad.yaml: 'base.set': 'seed' (line 4) is not key=value"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string path = SweepFile("bad", text);
    ExpectRefusal("sweep --config " + path + " --out " + Dir() + "/bad", expected, Dir() + "/bad");
  }
}

// One job per sweep folder: a second sweep on a folder whose lock is held (here by this test, as a
// running sweep holds it) is refused naming the folder and the holder, and writes nothing.
TEST(Sweep, ASecondJobOnALockedFolderIsRefusedWithTheHoldersPid) {
  SweepFile("locked", kTrainSweep);
  const std::string out = Dir() + "/locked";
  const HeldFolderLock lock(out);
  const auto r = RunCli(Sweep("locked"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(out + ": the run is in use by process " + lock.Pid()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/sweep.yaml"));
  EXPECT_FALSE(fs::exists(out + "/runs"));
}

// An --out that cannot be a folder is one line naming it, exit 1 (bad input), not an internal error;
// so is a sweep file kept in the sweep folder under a name the sweep writes.
TEST(Sweep, AnOutThatCannotBeAFolderOrHoldsTheSweepFileIsOneLine) {
  ExpectUnusableOutFolderRefused("sweep --config " + SweepFile("plain", kTrainSweep), Dir());
  const std::string out = Dir() + "/holds";
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream(out + "/sweep.yaml") << kTrainSweep;
  ExpectRefusal("sweep --config " + out + "/sweep.yaml --out " + out,
                "--out " + out + ": writing " + out + "/sweep.yaml would replace --config " + out + "/sweep.yaml", out + "/runs");
}

// The sweep files in configs/sweep plan (their paths are relative to the repository).
TEST(Sweep, TheCommittedSweepFilesPlan) {
  for (const auto& [file, runs] : std::vector<std::pair<std::string, std::size_t>>{
           {"seeds", 5}, {"noise", 12}, {"lambdas", 28}}) {
    const std::string out = Dir() + "/committed_" + file;
    const auto r = RunCommand("cd '" + kSource + "' && '" + PREFMARL_CLI + "' sweep --config configs/sweep/" + file +
                              ".yaml --out " + out + " --list");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), static_cast<std::ptrdiff_t>(runs)) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
}

}  // namespace
}  // namespace prefmarl::testing

// The CLI under `mpiexec -n K` (docs/scale-out.md): one rank equals a single process bit for bit;
// two ranks write one run folder, resume exactly and learn; `reproduce` and `sweep` share their
// runs over two ranks (each free rank taking the next), skip them on a rerun, complete after one
// rank was killed, and a sweep on two ranks equals the same sweep one run after another.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;
using testing::DeterministicMetrics;
using testing::Lines;
using testing::PolicyWeights;
using testing::ReadJson;
using testing::StagesRan;
using testing::RunCli;
using testing::RunCommand;

const std::string kIppoTests = std::string(PREFMARL_SOURCE_DIR) + "/tests/ippo/";

// `prefmarl <arguments>` as `ranks` ranks of one job.
testing::CommandResult RunRanks(int ranks, const std::string& arguments) {
  return RunCommand(std::string(PREFMARL_MPIEXEC) + " -n " + std::to_string(ranks) + " '" + PREFMARL_CLI + "' " +
                    arguments);
}

std::string Runs(const std::string& test) {
  const std::string dir = testing::ProcessTempDir("mpi_cli") + "/" + test;
  fs::remove_all(dir);
  return dir;
}

TEST(MpiCli, OneRankEqualsASingleProcessBitForBit) {
  const std::string alone = Runs("alone"), one_rank = Runs("one_rank");
  const std::string args = "train --config " + kIppoTests + "tiny.yaml --set evaluation.episodes=0 --set runs_dir=";
  const auto a = RunCli(args + alone);
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b = RunRanks(1, args + one_rank);
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(PolicyWeights(alone + "/tiny/policy.h5"), PolicyWeights(one_rank + "/tiny/policy.h5"));
  EXPECT_EQ(DeterministicMetrics(alone + "/tiny/metrics.csv"), DeterministicMetrics(one_rank + "/tiny/metrics.csv"));
}

// Threads left to the default: each rank takes its share of the cores and says so.
TEST(MpiCli, EachRanksDefaultThreadsAreItsShareOfTheCores) {
  const auto r = RunRanks(2, "train --config " + kIppoTests +
                                 "tiny.yaml --set evaluation.episodes=0 --set algorithm.params.threads=0 "
                                 "--set environment.params.num_threads=0 --set runs_dir=" + Runs("default_threads"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(" per rank by default, the cores of its affinity mask ("), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(") shared among the ranks on this node (2, OMPI_COMM_WORLD_LOCAL_SIZE)"), std::string::npos) << r.output;
}

TEST(MpiCli, TwoRanksWriteOneRunFolderAndResumeExactly) {
  const std::string whole = Runs("whole"), parts = Runs("parts");
  const std::string args = "train --config " + kIppoTests + "tiny.yaml --set evaluation.episodes=0 --set runs_dir=";
  const auto a = RunRanks(2, args + whole);
  ASSERT_EQ(a.exit_code, 0) << a.output;
  // One progress line per iteration (rank 0's), with the communication share; 4000 env steps of
  // 4 games in 50-step rollouts (1000 samples of 4 games x 5 pursuers) are 20 iterations of 200
  // env steps, one metrics row each.
  std::size_t progress_lines = 0;
  for (std::size_t at = a.output.find(" env steps |"); at != std::string::npos; at = a.output.find(" env steps |", at + 1)) {
    ++progress_lines;
  }
  EXPECT_EQ(progress_lines, 20u) << a.output;
  EXPECT_NE(a.output.find("allreduce"), std::string::npos) << a.output;
  EXPECT_NE(a.output.find("(2 ranks)"), std::string::npos) << a.output;
  EXPECT_EQ(Lines(whole + "/tiny/metrics.csv").size(), 1u + 20u);
  EXPECT_TRUE(fs::exists(whole + "/tiny/policy.h5"));
  EXPECT_TRUE(fs::exists(whole + "/tiny/report.md"));
  // Stopped half-way and resumed, still on two ranks: the same weights and metrics.
  const auto first = RunRanks(2, args + parts + " --set total_env_steps=2000");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto rest = RunRanks(2, args + parts + " --resume");
  ASSERT_EQ(rest.exit_code, 0) << rest.output;
  EXPECT_NE(rest.output.find("resumed from"), std::string::npos) << rest.output;
  EXPECT_EQ(PolicyWeights(whole + "/tiny/policy.h5"), PolicyWeights(parts + "/tiny/policy.h5"));
  EXPECT_EQ(DeterministicMetrics(whole + "/tiny/metrics.csv"), DeterministicMetrics(parts + "/tiny/metrics.csv"));
  // And the two ranks trained on other games than one process does: the split is real.
  const std::string alone = Runs("alone2");
  const auto c = RunCli(args + alone);
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(PolicyWeights(whole + "/tiny/policy.h5"), PolicyWeights(alone + "/tiny/policy.h5"));
}

TEST(MpiCli, TooFewGamesForTheRanksIsRefusedInOneLine) {
  const std::string runs = Runs("few");
  const auto r = RunRanks(2, "train --config " + kIppoTests + "tiny.yaml --set environment.params.num_envs=1 --set runs_dir=" + runs);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("'environment.params.num_envs' is 1, fewer than the 2 ranks"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(runs + "/tiny"));
}

// The IPPO learning test's bar (tests/ippo/ippo_test.cpp), trained on two ranks of 25 games each.
TEST(MpiCli, TwoRanksLearn) {
  const std::string runs = Runs("learning");
  // Greedy success after 400K steps depends on the seed, alone as on two ranks (0 to 19 % over
  // seeds 5-8 for either): like the single-process test, this one fixes a seed that learns.
  const auto r = RunRanks(2, "train --config " + kIppoTests + "learning.yaml --set seed=7 --set evaluation.episodes=0 --set runs_dir=" + runs);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Registry& registry = LoadedRegistry();
  auto env = CreateEnvironment(registry, "usv_pursuit", YAML::Node(YAML::NodeType::Map), {50, 1});
  CollectOptions options;
  options.episodes = 200;
  options.seed = 1234;
  options.greedy = true;
  const CollectSummary baseline = CollectEpisodes(*env, *MakePolicy("random", registry), options, {});
  const CollectSummary learned = CollectEpisodes(*env, *MakePolicy(runs + "/learning/policy.h5", registry), options, {});
  EXPECT_GT(learned.SuccessRate(), baseline.SuccessRate() + 0.08) << learned.SuccessRate() << " vs " << baseline.SuccessRate();
  EXPECT_GT(learned.mean_return, baseline.mean_return + 2.0) << learned.mean_return << " vs " << baseline.mean_return;
}

// The tiny pipeline of tests/reproduce with one reward model per criterion: its runs (reference, four
// fine-tuning runs, two sweep points) are the stages the ranks share.
const std::string kReproduce = "reproduce --config " + std::string(PREFMARL_SOURCE_DIR) +
                               "/tests/reproduce/tiny.yaml --set base_policy=" + std::string(PREFMARL_SOURCE_DIR) +
                               "/models/base/policy.h5 --set finetune.config=" + std::string(PREFMARL_SOURCE_DIR) +
                               "/tests/finetune/tiny.yaml --set reward.levels=[agent] --set reward.noise_percent=[0]";
const std::vector<std::string> kRuns = {"reference", "finetune/in_circle_seed1", "finetune/in_circle_seed2",
                                        "finetune/crossing_seed1", "finetune/crossing_seed2",
                                        "sweep/in_circle_lambda0_seed1", "sweep/in_circle_lambda3_seed1"};

// How often `output` holds `text`.
std::size_t Count(const std::string& output, const std::string& text) {
  std::size_t n = 0;
  for (std::size_t at = output.find(text); at != std::string::npos; at = output.find(text, at + 1)) ++n;
  return n;
}

// Starts `prefmarl <arguments>` on two ranks and kills rank 1 (SIGKILL) once a run it claimed (a
// claim file under `dir`/claims naming rank=1) and has not finished has written a checkpoint into
// its folder, the shell word `folder` (relative to `dir`, from the claim's name in $name); mpiexec
// then ends the job.
// Returns the claim's name ("" when that moment never came), whose record is stages/<name>.json.
std::string KillRankOneMidRun(const std::string& arguments, const std::string& dir, const std::string& folder) {
  // Built by appending (a chain of + here trips a false -Wrestrict of GCC 12).
  std::string script = "(";
  for (const std::string& part :
       {std::string(PREFMARL_MPIEXEC), std::string(" -n 2 '"), std::string(PREFMARL_CLI), std::string("' "), arguments,
        std::string(" > /dev/null 2>&1 & launcher=$!; victim=; for i in $(seq 3000); do for f in "), dir,
        std::string("/claims/*/*; do grep -qs rank=1 \"$f\" || continue; name=$(basename \"$f\"); "
                    "grep -qs '\"done\": false' "),
        dir, std::string("/stages/$name.json && ls "), dir, std::string("/"), folder,
        std::string("/checkpoints/*.h5 > /dev/null 2>&1 && victim=$name && break; done; [ -n \"$victim\" ] && break; "
                    "sleep 0.02; done; for p in $(pgrep -P $launcher); do tr '\\0' '\\n' < /proc/$p/environ | "
                    "grep -qx OMPI_COMM_WORLD_RANK=1 && kill -9 $p; done; wait $launcher; echo \"launcher exit $?\"; "
                    "echo \"victim $victim.\")")}) {
    script += part;
  }
  const auto r = RunCommand(script);
  EXPECT_EQ(r.output.find("launcher exit 0"), std::string::npos) << "the job was not cut: " << r.output;
  const auto at = r.output.find("victim ");
  if (at == std::string::npos) return "";
  return r.output.substr(at + 7, r.output.find(".\n", at) - at - 7);
}

TEST(MpiCli, ReproduceSharesItsRunsOverTwoRanksSkipsThemOnARerunAndSurvivesAKilledRank) {
  const std::string whole = Runs("reproduce_whole"), cut = Runs("reproduce_cut");
  const auto first = RunRanks(2, kReproduce + " --out " + whole);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  // Both ranks ran some of the runs (whichever was free took the next); rank 0's report has every one.
  for (const std::string rank : {"0", "1"}) {
    std::size_t runs = 0;
    for (const auto& run : kRuns) runs += Count(first.output, "stage " + run + ": running on rank " + rank + " of 2");
    EXPECT_GT(runs, 0u) << "rank " << rank << " ran none of the runs: " << first.output;
  }
  std::map<std::string, bool> ran = StagesRan(whole);
  for (const auto& run : kRuns) {
    EXPECT_TRUE(ran.count(run) && ran[run]) << run;
    EXPECT_TRUE(fs::exists(whole + "/" + run + "/evaluation.json")) << run;
    EXPECT_EQ(Count(first.output, "stage " + run + ": running"), 1u) << run << " ran twice: " << first.output;
  }
  EXPECT_EQ(ReadJson(whole + "/results.json")["table3"].size(), 2u);
  const auto again = RunRanks(2, kReproduce + " --out " + whole);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  ran = StagesRan(whole);
  // dataset, four reward models (Table II's two and the fine-tuning two of tiny.yaml's
  // reward.finetune_training), correlation
  EXPECT_EQ(ran.size(), kRuns.size() + 6u);
  for (const auto& [stage, ran_again] : ran) EXPECT_FALSE(ran_again) << stage << " ran again";
  // Each skip is said once (by rank 0), not by every rank.
  EXPECT_EQ(Count(again.output, "finished earlier, skipped"), ran.size()) << again.output;

  // Kill rank 1 (SIGKILL) once a fine-tuning or sweep run it took has written a checkpoint:
  // mpiexec ends the job; the next start redoes what was cut and ends as the uninterrupted run.
  const std::string victim = KillRankOneMidRun(kReproduce + " --out " + cut, cut, "$(echo $name | sed 's|\\.|/|')");
  ASSERT_FALSE(victim.empty()) << "rank 1 was not caught in a training run";
  ASSERT_FALSE(ReadJson(cut + "/stages/" + victim + ".json")["done"].get<bool>()) << victim << " finished before the kill";
  // The record's name back to the stage's ("finetune.crossing_seed1" -> "finetune/crossing_seed1";
  // "reference" has no folder part).
  std::string stage = victim;
  if (const auto dot = stage.find('.'); dot != std::string::npos) stage[dot] = '/';
  const auto resumed = RunRanks(2, kReproduce + " --out " + cut);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("stage " + stage + ": continuing"), std::string::npos) << resumed.output;
  for (const auto& run : kRuns) {
    EXPECT_EQ(PolicyWeights(cut + "/" + run + "/policy.h5"), PolicyWeights(whole + "/" + run + "/policy.h5")) << run;
  }
  EXPECT_EQ(ReadJson(cut + "/results.json")["table3"], ReadJson(whole + "/results.json")["table3"]);
}

// A sweep of 4 tiny training runs of unequal lengths (seeds 1, 2 x 40,000 or 80,000 env steps, a
// second or two each), checkpointed every 4,000 steps.
std::string SweepFile(const std::string& dir) {
  fs::create_directories(dir);
  const std::string path = dir + "/sweep.yaml";
  std::ofstream(path) << "command: train\n"
                         "base:\n"
                         "  config: " << kIppoTests << "tiny.yaml\n"
                         "  set: {checkpoint_interval: 4000, evaluation.episodes: 10, evaluation.evaluators: [in_circle]}\n"
                         "grid:\n"
                         "  set: {seed: [1, 2], total_env_steps: [40000, 80000]}\n";
  return path;
}
const std::vector<std::string> kSweepRuns = {"seed1_total_env_steps40000", "seed1_total_env_steps80000",
                                             "seed2_total_env_steps40000", "seed2_total_env_steps80000"};

TEST(MpiCli, SweepSharesItsRunsOverTwoRanksSkipsThemOnARerunAndEqualsOneAfterAnother) {
  const std::string files = Runs("sweep_files"), ranks = Runs("sweep_ranks"), alone = Runs("sweep_alone");
  const std::string sweep = "sweep --config " + SweepFile(files) + " --out ";
  const auto first = RunRanks(2, sweep + ranks);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_EQ(Count(first.output, "summary: "), 1u) << first.output;  // rank 0's
  auto rows = testing::SweepRows(ranks);
  ASSERT_EQ(rows.size(), kSweepRuns.size());
  std::set<int> used;
  for (const auto& name : kSweepRuns) {
    EXPECT_EQ(rows[name]["status"], "ran") << name;
    used.insert(rows[name]["rank"].get<int>());
    EXPECT_TRUE(rows[name]["figures"].contains("success_greedy")) << rows[name].dump();
    EXPECT_EQ(Count(first.output, "run " + name + ": running on rank "), 1u) << first.output;
  }
  EXPECT_EQ(used, (std::set<int>{0, 1})) << "both ranks take runs";
  EXPECT_EQ(ReadJson(ranks + "/runs/seed2_total_env_steps80000/evaluation.json")["env_steps"], 80000);

  const auto again = RunRanks(2, sweep + ranks);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(Count(again.output, "finished earlier, skipped"), kSweepRuns.size()) << again.output;
  for (const auto& [name, row] : testing::SweepRows(ranks)) {
    EXPECT_EQ(row["status"], "skipped") << name;
    EXPECT_EQ(row["figures"], rows[name]["figures"]) << name;
  }

  // Without MPI: the same runs one after another, the same results.
  const auto serial = RunCli(sweep + alone);
  ASSERT_EQ(serial.exit_code, 0) << serial.output;
  const auto serial_rows = testing::SweepRows(alone);
  for (const auto& name : kSweepRuns) {
    EXPECT_EQ(serial_rows.at(name)["rank"], 0) << name;
    EXPECT_EQ(PolicyWeights(alone + "/runs/" + name + "/policy.h5"), PolicyWeights(ranks + "/runs/" + name + "/policy.h5"))
        << name;
    nlohmann::json a = serial_rows.at(name)["figures"], b = rows[name]["figures"];
    a.erase("env_steps_per_s");
    b.erase("env_steps_per_s");
    EXPECT_EQ(a, b) << name;
  }
}

TEST(MpiCli, SweepCompletesAfterARankIsKilled) {
  const std::string files = Runs("sweep_kill_files"), whole = Runs("sweep_kill_whole"), cut = Runs("sweep_kill_cut");
  const std::string sweep = "sweep --config " + SweepFile(files) + " --out ";
  const auto uninterrupted = RunCli(sweep + whole);
  ASSERT_EQ(uninterrupted.exit_code, 0) << uninterrupted.output;
  const std::string victim = KillRankOneMidRun(sweep + cut, cut, "runs/$name");
  ASSERT_FALSE(victim.empty()) << "rank 1 was not caught in a run";
  ASSERT_FALSE(ReadJson(cut + "/stages/" + victim + ".json")["done"].get<bool>()) << victim << " finished before the kill";
  EXPECT_FALSE(fs::exists(cut + "/summary.json"));
  const auto resumed = RunRanks(2, sweep + cut);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("run " + victim + ": continuing"), std::string::npos) << resumed.output;
  const auto rows = testing::SweepRows(cut);
  ASSERT_EQ(rows.size(), kSweepRuns.size());
  for (const auto& name : kSweepRuns) {
    EXPECT_NE(rows.at(name)["status"], "failed") << name;
    EXPECT_EQ(PolicyWeights(cut + "/runs/" + name + "/policy.h5"), PolicyWeights(whole + "/runs/" + name + "/policy.h5"))
        << name;
  }
  EXPECT_EQ(rows.at(victim)["status"], "ran");
}

TEST(MpiCli, ABadSweepFileIsRefusedOnceInOneLineAndWritesNothing) {
  const std::string files = Runs("sweep_bad"), out = files + "/out";
  fs::create_directories(files);
  std::ofstream(files + "/bad.yaml") << "command: train\nbase: {config: " << kIppoTests << "tiny.yaml}\ngrid: {set: {seed: []}}\n";
  const auto r = RunRanks(2, "sweep --config " + files + "/bad.yaml --out " + out);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_EQ(Count(r.output, "prefmarl: error: " + files + "/bad.yaml: 'grid.set.seed' is an empty list (line 3)"), 1u)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace prefmarl

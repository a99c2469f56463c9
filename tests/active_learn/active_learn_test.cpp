// `prefmarl active-learn` as a user runs it: the schedule of rounds and the run folder, a resume
// (after a stop between rounds and after kill -9) that reaches the curve of a run never stopped,
// the refusal of a held-out set that shares episodes with the pool, and bad inputs refused in one
// line with nothing written.
#include <chrono>
#include <filesystem>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

std::string Dir() { return ProcessTempDir("active_learn"); }

// A small LSTM and few epochs: the tests check the loop, not the model.
constexpr const char* kTiny =
    " --model lstm --evaluator in_circle --set hidden=8 --set head_hidden=8 --set max_epochs=2 --set patience=2"
    " --set batch_episodes=8 --set threads=1";

// rounds.csv without the timings (the columns named *_seconds).
std::vector<std::string> Curve(const std::string& run) {
  std::vector<std::string> out;
  std::vector<bool> timing;
  for (const std::string& line : Lines(run + "/rounds.csv")) {
    std::stringstream cells(line);
    std::string cell, kept;
    for (std::size_t column = 0; std::getline(cells, cell, ','); ++column) {
      if (out.empty()) timing.push_back(cell.size() > 8 && cell.substr(cell.size() - 8) == "_seconds");
      if (!timing.at(column)) kept += cell + ",";
    }
    out.push_back(kept);
  }
  return out;
}

// A pool of 240 base-policy episodes and a held-out set of 80 from another rollout seed, made once.
class ActiveLearnCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string base = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
    pool_ = Dir() + "/pool.h5";
    heldout_ = Dir() + "/heldout.h5";
    for (const std::string& f : {pool_, heldout_}) fs::remove(f);
    ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 240 --seed 11 --num-envs 80 --out " + pool_).exit_code, 0);
    ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 80 --seed 12 --num-envs 80 --out " + heldout_).exit_code, 0);
  }
  static std::string Command(const std::string& extra, const std::string& out) {
    return "active-learn --pool " + pool_ + " --heldout " + heldout_ + kTiny + " " + extra + " --out " + out;
  }
  static std::string pool_, heldout_;
};
std::string ActiveLearnCli::pool_, ActiveLearnCli::heldout_;

TEST_F(ActiveLearnCli, GeometricScheduleWritesARoundPerStepAndARunFolder) {
  const std::string out = Dir() + "/schedule";
  fs::remove_all(out);
  const CommandResult r = RunCli(Command("--initial 20 --batch 10 --growth 1.5 --budget 80 --seed 3", out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // 20, then max(10, 0.5 x 20), max(10, 0.5 x 30), max(10, 0.5 x 45 rounded up), and the 12 left.
  const std::vector<std::string> curve = Curve(out);
  ASSERT_EQ(curve.size(), 6u) << r.output;
  const std::vector<std::string> queries = {"20", "30", "45", "68", "80"};
  for (std::size_t k = 0; k < queries.size(); ++k) {
    std::stringstream cells(curve[k + 1]);
    std::string round, asked, verdicts;
    std::getline(cells, round, ',');
    std::getline(cells, asked, ',');
    std::getline(cells, verdicts, ',');
    EXPECT_EQ(round, std::to_string(k));
    EXPECT_EQ(asked, queries[k]);
    // Agent level: every answered query holds the verdicts of all its pursuers.
    EXPECT_EQ(std::stoi(verdicts) % std::stoi(asked), 0) << curve[k + 1];
    EXPECT_TRUE(fs::exists(out + "/labels/round_00" + std::to_string(k) + ".jsonl")) << k;
    EXPECT_EQ(Lines(out + "/labels/round_00" + std::to_string(k) + ".jsonl").size(), std::stoul(queries[k]));
  }
  for (const char* file : {"config.yaml", "inputs.yaml", "log.txt", "rounds.csv", "state.json", "curve.svg",
                           "reward_model.h5", "summary.json", "report.md", "checkpoints/step_000000000080.h5"}) {
    EXPECT_TRUE(fs::exists(out + "/" + file)) << file;
  }
  EXPECT_EQ(ReadJson(out + "/summary.json")["final"]["queries"], 80);
  // A finished run is not run again.
  const CommandResult again = RunCli(Command("--initial 20 --batch 10 --growth 1.5 --budget 80 --seed 3 --resume", out));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("already holds a finished run"), std::string::npos) << again.output;
}

TEST_F(ActiveLearnCli, ResumeAfterAStopBetweenRoundsGivesTheCurveOfARunNeverStopped) {
  for (const std::string refit : {"", " --warm-start"}) {
    const std::string tag = refit.empty() ? "scratch" : "warm";
    const std::string whole = Dir() + "/whole_" + tag, stopped = Dir() + "/stopped_" + tag;
    fs::remove_all(whole);
    fs::remove_all(stopped);
    const std::string settings = "--initial 20 --batch 15 --budget 65 --seed 4" + refit;
    ASSERT_EQ(RunCli(Command(settings, whole)).exit_code, 0);
    const CommandResult first = RunCli(Command(settings + " --stop-after-rounds 2", stopped));
    ASSERT_EQ(first.exit_code, 0) << first.output;
    ASSERT_EQ(Curve(stopped).size(), 3u) << first.output;
    EXPECT_FALSE(fs::exists(stopped + "/report.md"));
    // Without --resume the started run is refused, not overwritten.
    const CommandResult fresh = RunCli(Command(settings, stopped));
    EXPECT_NE(fresh.exit_code, 0) << fresh.output;
    const CommandResult resumed = RunCli(Command(settings + " --resume", stopped));
    ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
    // It continues: the two rounds done are not done again.
    EXPECT_NE(resumed.output.find("resuming after round 1"), std::string::npos) << resumed.output;
    EXPECT_EQ(resumed.output.find("round   1 |"), std::string::npos) << resumed.output;
    EXPECT_EQ(Curve(stopped), Curve(whole)) << refit;
    EXPECT_EQ(Lines(stopped + "/labels/round_003.jsonl"), Lines(whole + "/labels/round_003.jsonl")) << refit;
  }
}

TEST_F(ActiveLearnCli, ResumeAfterKillGivesTheCurveOfARunNeverStopped) {
  const std::string whole = Dir() + "/kill_whole", killed = Dir() + "/killed";
  fs::remove_all(whole);
  fs::remove_all(killed);
  const std::string settings = "--initial 20 --batch 10 --budget 90 --seed 5";
  ASSERT_EQ(RunCli(Command(settings, whole)).exit_code, 0);
  // Killed once its first round is committed, wherever it is then.
  std::string background = PREFMARL_CLI;
  background += ' ';
  background += Command(settings, killed);
  background += " >/dev/null 2>&1 & echo $!";
  const CommandResult started = RunCommand(background);
  const std::string pid = started.output.substr(0, started.output.find('\n'));
  for (int k = 0; k < 6000 && !fs::exists(killed + "/state.json"); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(fs::exists(killed + "/state.json"));
  RunCommand("kill -9 " + pid + "; while kill -0 " + pid + " 2>/dev/null; do sleep 0.01; done");
  const CommandResult resumed = RunCli(Command(settings + " --resume", killed));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resuming after round"), std::string::npos) << resumed.output;
  EXPECT_EQ(Curve(killed), Curve(whole));
}

TEST_F(ActiveLearnCli, TeamLevelQueriesArePairsAndTheEqualAnswersCountWithoutAPreference) {
  const std::string out = Dir() + "/team";
  fs::remove_all(out);
  const CommandResult r = RunCli(Command("--level team --teacher equal --selector disagreement --ensemble 2 --initial 40 "
                                         "--batch 20 --budget 60 --seed 6 --json",
                                         out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = ReadJson(out + "/summary.json");
  const auto& last = summary["final"];
  EXPECT_EQ(last["queries"], 60);
  // Every query is a pair: answered with one preference, "about the same", or skipped.
  EXPECT_EQ(last["verdicts"].get<int>() + last["equal"].get<int>() + last["skipped"].get<int>(), 60);
  EXPECT_GT(last["equal"].get<int>(), 0) << "the equal teacher calls teams within one pursuer in five about the same";
  EXPECT_EQ(Lines(out + "/labels/round_001.jsonl").size(), last["verdicts"].get<std::size_t>());
  EXPECT_NE(Lines(out + "/labels/round_001.jsonl").front().find("\"better\""), std::string::npos);
}

TEST_F(ActiveLearnCli, RefusesAHeldOutSetThatSharesEpisodesWithThePool) {
  const std::string base = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
  // The pool's first 40 episodes, played again by a rollout with the pool's seed: another file,
  // another fingerprint, the same episodes.
  const std::string replay = Dir() + "/replay.h5";
  fs::remove(replay);
  ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 40 --seed 11 --num-envs 40 --out " + replay).exit_code, 0);
  const std::string out = Dir() + "/overlap";
  fs::remove_all(out);
  ExpectRefusal("active-learn --pool " + pool_ + " --heldout " + replay + kTiny + " --initial 20 --batch 10 --budget 40 --out " + out,
                "starts as episode", out);
  ExpectRefusal("active-learn --pool " + pool_ + " --heldout " + pool_ + kTiny + " --initial 20 --batch 10 --budget 40 --out " + out,
                "holds the same episodes as --pool", out);
}

TEST_F(ActiveLearnCli, BadInputsAreRefusedInOneLineWritingNothing) {
  const std::string out = Dir() + "/bad";
  fs::remove_all(out);
  ExpectRefusal(Command("--initial 20 --batch 10 --budget 10", out), "budget 10 is below the initial set of 20", out);
  ExpectRefusal(Command("--initial 20 --batch 10 --budget 40 --selector nosuch", out), "nosuch", out);
  ExpectRefusal(Command("--initial 20 --batch 10 --budget 40 --teacher nosuch", out), "nosuch", out);
  ExpectRefusal(Command("--initial 20 --batch 10 --budget 40 --growth 0.5", out), "growth 0.5", out);
  ExpectRefusal(Command("--initial 20 --batch 10 --budget 40 --selector disagreement --ensemble 1", out),
                "selector 'disagreement' needs an ensemble of at least 2 members", out);
  const std::string base = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
  const std::string bare = Dir() + "/bare.h5";
  fs::remove(bare);
  ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 40 --seed 13 --num-envs 40 --no-observations --out " + bare).exit_code, 0);
  // The LSTM reads observations; the pool has none.
  ExpectRefusal("active-learn --pool " + bare + " --heldout " + heldout_ + kTiny + " --initial 20 --batch 10 --budget 40 --out " + out,
                "no observations", out);
}

}  // namespace
}  // namespace prefmarl::testing

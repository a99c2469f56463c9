// `prefmarl fit-reward` and `prefmarl score-reward` as a user runs them: a small labelled dataset
// of the base policy, a model that beats chance clearly, its run folder, and every bad input
// refused in one line with nothing written.
#include <filesystem>
#include <fstream>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/label_io.hpp"
#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

// One folder per process: CTest runs the tests of this file in parallel processes.
std::string Dir() { return ProcessTempDir("reward_cli"); }

// 800 sampled episodes of the committed base policy with InCircle labels, made once.
class RewardCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string base = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
    episodes_ = Dir() + "/episodes.h5";
    labels_ = Dir() + "/in_circle.jsonl";
    small_ = Dir() + "/small.h5";
    fs::remove(episodes_);
    fs::remove(small_);
    ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 800 --seed 5 --num-envs 100 --out " + episodes_).exit_code, 0);
    ASSERT_EQ(RunCli("label --episodes " + episodes_ + " --evaluator in_circle --out " + labels_).exit_code, 0);
    ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 40 --seed 6 --num-envs 40 --out " + small_).exit_code, 0);
    small_labels_ = Dir() + "/small_in_circle.jsonl";
    ASSERT_EQ(RunCli("label --episodes " + small_ + " --evaluator in_circle --out " + small_labels_).exit_code, 0);
  }
  static std::string episodes_, labels_, small_, small_labels_;
};
std::string RewardCli::episodes_, RewardCli::labels_, RewardCli::small_, RewardCli::small_labels_;

TEST_F(RewardCli, FitRewardBeatsChanceAndScoreRewardAgreesWithIt) {
  const std::string out = Dir() + "/fit";
  fs::remove_all(out);
  const CommandResult fit = RunCli("fit-reward --episodes " + episodes_ + " --labels " + labels_ +
                                   " --model lstm --seed 3 --set max_epochs=20 --set patience=4 --set learning_rate=0.004 --set batch_episodes=8 --set hidden=16 "
                                   "--set head_hidden=16 --json --out " + out);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const auto json_start = fit.output.find("{\n");
  ASSERT_NE(json_start, std::string::npos) << fit.output;
  const auto summary = nlohmann::json::parse(fit.output.substr(json_start));
  // Chance is 0.5.
  EXPECT_GT(summary["heldout_accuracy"].get<double>(), 0.8) << fit.output;
  EXPECT_EQ(summary["feedback_level"], "agent");
  for (const char* file : {"config.yaml", "log.txt", "metrics.csv", "reward_model.h5", "summary.json", "report.md",
                           "learning_curve.svg", "reward_histogram.svg"}) {
    EXPECT_TRUE(fs::exists(out + "/" + file)) << file;
  }
  const CommandResult score =
      RunCli("score-reward --model " + out + "/reward_model.h5 --episodes " + episodes_ + " --labels " + labels_ + " --json");
  ASSERT_EQ(score.exit_code, 0) << score.output;
  const auto scored = nlohmann::json::parse(score.output.substr(score.output.find("{\n")));
  EXPECT_NEAR(scored["heldout"]["accuracy"].get<double>(), summary["heldout_accuracy"].get<double>(), 1e-9);
  EXPECT_GT(scored["heldout_reward_mean"]["good"].get<double>(), scored["heldout_reward_mean"]["poor"].get<double>());
  EXPECT_FALSE(scored["unseen_dataset"].get<bool>());
  EXPECT_EQ(scored["trained_on"], scored["dataset"]);
  EXPECT_FALSE(scored.contains("unseen"));
  const CommandResult score_text =
      RunCli("score-reward --model " + out + "/reward_model.h5 --episodes " + episodes_ + " --labels " + labels_);
  ASSERT_EQ(score_text.exit_code, 0) << score_text.output;
  EXPECT_NE(score_text.output.find("held-out accuracy"), std::string::npos) << score_text.output;
  // Labels judged by one criterion and pursuers only ever good or poor: no pair can lie in a cycle.
  std::ifstream report(out + "/report.md");
  const std::string report_text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(report_text.find("pairs hold no preference cycles, so all of them can be fitted with NLL -> 0"), std::string::npos)
      << report_text;
  EXPECT_EQ(report_text.find("lie in 0 preference cycles"), std::string::npos) << report_text;

  // On a dataset the model was not trained on, every pair is unseen and said to be.
  const std::string other_dataset = EpisodeReader(small_).Fingerprint();
  const CommandResult other =
      RunCli("score-reward --model " + out + "/reward_model.h5 --episodes " + small_ + " --labels " + small_labels_ + " --json");
  ASSERT_EQ(other.exit_code, 0) << other.output;
  const auto unseen = nlohmann::json::parse(other.output.substr(other.output.find("{\n")));
  EXPECT_TRUE(unseen["unseen_dataset"].get<bool>());
  EXPECT_EQ(unseen["dataset"], other_dataset);
  EXPECT_EQ(unseen["trained_on"], scored["dataset"]);
  EXPECT_EQ(unseen["unseen"], unseen["all"]);
  const CommandResult other_text =
      RunCli("score-reward --model " + out + "/reward_model.h5 --episodes " + small_ + " --labels " + small_labels_);
  ASSERT_EQ(other_text.exit_code, 0) << other_text.output;
  EXPECT_NE(other_text.output.find("the model was trained on another dataset (" + small_ + " is " + other_dataset +
                                   ", the model's " + scored["dataset"].get<std::string>() +
                                   "), so every pair is unseen: accuracy on unseen data "),
            std::string::npos)
      << other_text.output;
  EXPECT_NE(other_text.output.find(" % over " + std::to_string(unseen["all"]["pairs"].get<int64_t>()) + " pairs"),
            std::string::npos)
      << other_text.output;
  EXPECT_EQ(other_text.output.find("held-out"), std::string::npos) << other_text.output;
  // Fitting into a folder that holds a run is refused.
  const CommandResult again = RunCli("fit-reward --episodes " + episodes_ + " --labels " + labels_ +
                                     " --model gnn_gru --out " + out);
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("already holds a run"), std::string::npos) << again.output;
}

TEST_F(RewardCli, BadInputGivesOneLineAndWritesNothing) {
  const std::string out = Dir() + "/bad";
  struct Case {
    std::string args, expected;
  };
  {
    std::ofstream junk(Dir() + "/junk.h5");
    junk << "not a model";
  }
  const std::vector<Case> cases = {
      {"fit-reward --episodes " + small_ + " --labels " + labels_ + " --model gnn_gru --out " + out,
       "the labels judge episode dataset"},
      {"fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model nope --out " + out,
       "unknown reward_model 'nope'"},
      {"fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model gnn_gru --set gru_hiden=3 --out " + out,
       "gru_hiden"},
      {"fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model gnn_gru --noise 1.5 --out " + out,
       "noise 1.5 must lie in [0, 1]"},
      {"fit-reward --episodes " + episodes_ + " --labels " + episodes_ + " --model gnn_gru --out " + out, episodes_},
      {"score-reward --model " + Dir() + "/junk.h5 --episodes " + episodes_ + " --labels " + labels_, "junk.h5"},
  };
  for (const auto& c : cases) ExpectRefusal(c.args, c.expected, out);
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A run folder is never shared with its inputs: labels or episodes under a name fit-reward writes
// (metrics.csv, reward_model.h5), elsewhere in the folder, or linked there under such a name
// (log.txt, appended to), are refused before anything is written, and the inputs are kept.
TEST_F(RewardCli, AnOutFolderThatHoldsAnInputIsRefusedAndTheInputKept) {
  const std::string out = Dir() + "/holds", linked = Dir() + "/holds_linked";
  for (const auto& dir : {out, linked}) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  fs::copy_file(labels_, out + "/metrics.csv");
  fs::copy_file(labels_, out + "/labels.jsonl");
  fs::copy_file(small_, out + "/reward_model.h5");
  const std::string outside = Dir() + "/linked.jsonl";
  fs::remove(outside);
  fs::copy_file(labels_, outside);
  fs::create_hard_link(outside, linked + "/log.txt");
  const std::string labels = Bytes(labels_), episodes = Bytes(small_);
  const std::string fit = "fit-reward --model lstm --set max_epochs=1 ";
  ExpectRefusal(fit + "--episodes " + episodes_ + " --labels " + out + "/metrics.csv --out " + out,
                "--out " + out + ": writing " + out + "/metrics.csv would replace --labels " + out +
                    "/metrics.csv, an input of the command; a folder a command writes never holds its inputs: choose "
                    "another --out (or move the input out of " + out + ")",
                out + "/config.yaml");
  ExpectRefusal(fit + "--episodes " + out + "/reward_model.h5 --labels " + labels_ + " --out " + out,
                "writing " + out + "/reward_model.h5 would replace --episodes " + out + "/reward_model.h5", out + "/config.yaml");
  ExpectRefusal(fit + "--episodes " + episodes_ + " --labels " + out + "/labels.jsonl --out " + out,
                "--out " + out + " holds --labels " + out + "/labels.jsonl, an input of the command", out + "/config.yaml");
  ExpectRefusal(fit + "--episodes " + episodes_ + " --labels " + outside + " --out " + linked,
                "--out " + linked + ": writing " + linked + "/log.txt would replace --labels " + outside +
                    " (the same file, through a link)",
                linked + "/config.yaml");
  EXPECT_EQ(Bytes(out + "/metrics.csv"), labels);
  EXPECT_EQ(Bytes(out + "/reward_model.h5"), episodes);
  EXPECT_EQ(Bytes(outside), labels);
}

// What a fit-reward stopped by kill -9 leaves (config.yaml and some epochs in metrics.csv, no
// report.md, a temporary of the dead process): a rerun says the run is unfinished and offers
// --resume, which fits it again from the start into what an unstopped run writes.
TEST_F(RewardCli, AStoppedFitIsCalledUnfinishedAndResumeFitsItAgain) {
  const std::string out = Dir() + "/stopped";
  fs::remove_all(out);
  const std::string fit = "fit-reward --episodes " + episodes_ + " --labels " + labels_ +
                          " --model lstm --set max_epochs=2 --set hidden=8 --set head_hidden=8 --out " + out;
  const CommandResult first = RunCli(fit);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  // metrics.csv without its last column, the seconds.
  auto epochs = [&] {
    std::vector<std::string> rows;
    for (const auto& line : Lines(out + "/metrics.csv")) rows.push_back(line.substr(0, line.rfind(',')));
    return rows;
  };
  const std::vector<std::string> unstopped = epochs();
  ASSERT_EQ(unstopped.size(), 3u);
  fs::remove(out + "/report.md");
  fs::remove(out + "/reward_model.h5");
  const pid_t gone = ::fork();
  if (gone == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(gone, nullptr, 0), gone);
  const std::string leftover = out + "/config.yaml.tmp." + std::to_string(gone);
  auto leave_temporary = [&] { std::ofstream(leftover) << "episodes: half written"; };
  leave_temporary();

  ExpectRefusal(fit, "fit-reward: " + out + " already holds a run, unfinished (config.yaml but no report.md: it was "
                     "stopped or failed); pass --resume to fit it again from the start with the same settings",
                out + "/report.md");
  ExpectRefusal(fit + " --seed 9 --resume", "seed (saved 1, given 9)", out + "/report.md");
  leave_temporary();
  const CommandResult resumed = RunCli(fit + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_TRUE(fs::exists(out + "/report.md"));
  EXPECT_FALSE(fs::exists(leftover));
  EXPECT_EQ(epochs(), unstopped);
  ExpectRefusal(fit + " --resume", "fit-reward: " + out + " already holds a run, finished (report.md)", Dir() + "/never_made");
}

// A full disk (here a file size limit that the model does not fit in): one line naming the model
// file, exit 1, not a crash in HDF5's shutdown at exit (139).
TEST_F(RewardCli, AModelThatDoesNotFitOnTheDiskIsOneLineAndExitOne) {
  const std::string out = Dir() + "/full";
  fs::remove_all(out);
  const CommandResult r = RunCliWithFileSizeLimit(
      "fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model lstm --set max_epochs=1 --out " + out, 16);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("prefmarl: error: " + out + "/reward_model.h5: cannot write the file (disk full?)"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out + "/reward_model.h5"));
}

// A person's team-level records (what label-server --level team writes): episodes 2k and 2k+1
// compared, the one with the larger InCircle share of good pursuers better; ties left out.
std::string WriteTeamRecords(const std::string& episodes, const std::string& labels, const std::string& path) {
  const std::vector<LabelRecord> records = ReadLabelFile(labels);
  const std::string fingerprint = EpisodeReader(episodes).Fingerprint();
  std::ofstream out(path);
  for (std::size_t k = 0; k + 1 < records.size(); k += 2) {
    const double a = records[k].TeamShare(), b = records[k + 1].TeamShare();
    if (a == b) continue;
    TeamLabelRecord team;
    team.criterion = "in_circle";
    team.source = "human:tester";
    team.dataset = fingerprint;
    team.better = a > b ? records[k].episode : records[k + 1].episode;
    team.worse = a > b ? records[k + 1].episode : records[k].episode;
    out << ToJsonLine(team) << "\n";
  }
  return path;
}

TEST_F(RewardCli, FitRewardTrainsOnTeamLevelRecordsAsGiven) {
  const std::string team = WriteTeamRecords(episodes_, labels_, Dir() + "/team.jsonl");
  const std::size_t given = ReadTeamLabelFile(team).size();
  ASSERT_GT(given, 100u);
  const std::string out = Dir() + "/team_fit";
  fs::remove_all(out);
  const CommandResult fit = RunCli("fit-reward --episodes " + episodes_ + " --labels " + team +
                                   " --model lstm --level team --seed 3 --set max_epochs=12 --set patience=4 "
                                   "--set learning_rate=0.004 --set batch_episodes=8 --set hidden=16 --set head_hidden=16 "
                                   "--json --out " + out);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const auto summary = nlohmann::json::parse(fit.output.substr(fit.output.find("{\n")));
  EXPECT_EQ(summary["feedback_level"], "team");
  // Every given pair is used once, as given: the split keeps both episodes of a pair on one side.
  const auto& pairs = summary["pairs"];
  EXPECT_EQ(pairs["train"].get<std::size_t>() + pairs["validation"].get<std::size_t>() + pairs["heldout"].get<std::size_t>(),
            given)
      << pairs;
  EXPECT_GT(pairs["heldout"].get<std::size_t>(), 0u);
  EXPECT_GT(summary["heldout_accuracy"].get<double>(), 0.6) << fit.output;
  EXPECT_FALSE(fs::exists(out + "/reward_histogram.svg"));  // no pursuer has a verdict
  std::ifstream report(out + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("held-out team-level (the given pairs of held-out episodes)"), std::string::npos) << text;

  // Team records at the agent level, and a file that mixes both kinds, are refused.
  const std::string mixed = Dir() + "/mixed.jsonl";
  {
    std::ifstream agent(labels_), team_in(team);
    std::string first_agent, first_team;
    std::getline(agent, first_agent);
    std::getline(team_in, first_team);
    std::ofstream(mixed) << first_team << "\n" << first_agent << "\n";
  }
  const std::string refused = Dir() + "/team_refused";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"fit-reward --episodes " + episodes_ + " --labels " + team + " --model lstm --out " + refused,
       "holds team-level records (which of two episodes did better), which train at the team level only; add --level team"},
      {"fit-reward --episodes " + episodes_ + " --labels " + mixed + " --model lstm --level team --out " + refused,
       "mixed.jsonl:2: an agent-level label record, but line 1 is a team-level record (better, worse); a label file holds "
       "records of one kind"},
      {"fit-reward --episodes " + small_ + " --labels " + team + " --model lstm --level team --out " + refused,
       "the records judge episode dataset"},
  };
  for (const auto& [args, expected] : cases) ExpectRefusal(args, expected, refused);
}

// A record that names this dataset and an episode it lacks, or another number of pursuers, is
// wrong itself: the message names its line and what is wrong, not another dataset.
TEST_F(RewardCli, AWrongRecordIsNamedByItsLineNotBlamedOnAnotherDataset) {
  std::vector<LabelRecord> records = ReadLabelFile(labels_);
  records.resize(10);
  records[2].episode = 100000;
  records[4].agents.pop_back();
  const std::string wrong = Dir() + "/wrong_records.jsonl";
  {
    std::ofstream out(wrong);
    for (const auto& record : records) out << ToJsonLine(record) << "\n";
  }
  const std::string out = Dir() + "/wrong_records_fit";
  const std::string fit = "fit-reward --episodes " + episodes_ + " --labels " + wrong + " --model lstm --out " + out;
  ExpectRefusal(fit, wrong + ":5: the record of episode " + std::to_string(records[4].episode) + " gives verdicts of " +
                         std::to_string(records[4].agents.size()) + " agents; the episode in " + episodes_ + " has " +
                         std::to_string(records[4].agents.size() + 1),
                out);
  records[4].agents.push_back({});
  {
    std::ofstream out_file(wrong);
    for (const auto& record : records) out_file << ToJsonLine(record) << "\n";
  }
  ExpectRefusal(fit, wrong + ":3: episode 100000 is not in " + episodes_ + " (800 episodes)", out);
  const CommandResult refused = RunCli(fit);
  EXPECT_EQ(refused.output.find("another dataset"), std::string::npos) << refused.output;
  // A record that names no dataset may be another dataset's: the message says so (after the
  // warning that such labels get).
  for (auto& record : records) record.dataset.clear();
  {
    std::ofstream out_file(wrong);
    for (const auto& record : records) out_file << ToJsonLine(record) << "\n";
  }
  const CommandResult unbound = RunCli(fit);
  EXPECT_EQ(unbound.exit_code, 1) << unbound.output;
  EXPECT_NE(unbound.output.find("prefmarl: error: " + wrong + ":3: episode 100000 is not in " + episodes_ +
                                " (800 episodes); the labels name no episode dataset, so they may be another dataset's"),
            std::string::npos)
      << unbound.output;
  EXPECT_FALSE(fs::exists(out));
}

// fit-reward's --set takes the training options and the model's parameters: a key that is neither
// is refused naming them all.
TEST_F(RewardCli, AnUnknownSetKeyListsTheTrainingOptionsAndTheModelParameters) {
  const std::string out = Dir() + "/unknown_set";
  ExpectRefusal("fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model lstm --set hiden=8 --out " + out,
                "fit-reward: unknown --set key 'hiden' (--set 'hiden=8'; did you mean 'hidden'?); valid keys: the "
                "training options max_epochs, patience, min_steps, batch_episodes, learning_rate, final_lr_fraction, "
                "scale_warmup_epochs, max_grad_norm, label_smoothing, cross_episode_weight, weight_average, "
                "validation_fraction, threads, augment, heldout_curve, ensemble, bootstrap; the parameters of reward "
                "model 'lstm' ",
                out);
  const std::string message =
      RunCli("fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model lstm --set hiden=8 --out " + out).output;
  ASSERT_NE(message.find("reward model 'lstm' "), std::string::npos) << message;
  const std::string model_keys = message.substr(message.find("reward model 'lstm' "));
  for (const char* key : {"hidden", "head_hidden"}) EXPECT_NE(model_keys.find(key), std::string::npos) << message;
  ExpectRefusal("fit-reward --episodes " + episodes_ + " --labels " + labels_ + " --model lstm --set max_epoch=8 --out " + out,
                "(--set 'max_epoch=8'; did you mean 'max_epochs'?)", out);
}

}  // namespace
}  // namespace prefmarl::testing

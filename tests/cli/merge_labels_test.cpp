// `prefmarl merge-labels`: the rules for conflicting answers, skips as no vote, the agreement
// (Cohen's and Fleiss' kappa on fixtures whose kappa is worked out by hand below, and agreement
// with an evaluator), and bad input refused in one line with nothing written.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/label_io.hpp"
#include "support/process.hpp"

namespace prefmarl {
namespace {

using testing::RunCli;

class MergeLabels : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::string(PREFMARL_BINARY_DIR) + "/tests/cli/merge_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  // An agent-level file of one annotator: one verdict string ("GGPGP", pursuer 0 first) or "skip"
  // per episode, episode ids from 0.
  std::string Annotator(const std::string& name, const std::vector<std::string>& answers,
                        const std::string& dataset = "d1") const {
    std::string text;
    for (std::size_t e = 0; e < answers.size(); ++e) {
      const std::string head = R"({"schema":2,"episode":)" + std::to_string(e) + R"(,"criterion":"in_circle","source":"human:)" +
                               name + R"(","dataset":")" + dataset + "\"";
      if (answers[e] == "skip") {
        text += head + R"(,"skip":"cant_tell"})" "\n";
        continue;
      }
      LabelRecord record;
      record.episode = static_cast<int64_t>(e);
      record.criterion = "in_circle";
      record.source = "human:" + name;
      record.dataset = dataset;
      for (const char c : answers[e]) record.agents.push_back({c == 'G' ? Verdict::kGood : Verdict::kPoor, {}});
      text += ToJsonLine(record) + "\n";
    }
    const std::string path = Path(name + ".jsonl");
    std::ofstream(path) << text;
    return path;
  }

  std::string dir_;
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void ExpectOneErrorLine(const testing::CommandResult& r, const std::string& part) {
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("prefmarl: error: " + part), std::string::npos) << "'" << part << "' not in: " << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

// Two annotators, 20 pursuers both labelled (episodes 0-3):
//   both good 11, both poor 5, a good and b poor 2, a poor and b good 2.
//   p_o = 16/20 = 0.8; each says good 13 times of 20 (0.65), poor 0.35;
//   p_e = 0.65^2 + 0.35^2 = 0.545; kappa = (0.8 - 0.545) / (1 - 0.545) = 0.255 / 0.455 = 0.5604.
// Episode 4: a labels it, b cannot tell (no unit of the kappa, one vote in the merge); episode 5:
// both cannot tell (no record).
TEST_F(MergeLabels, CohensKappaOfTwoAnnotatorsAndTheRules) {
  const std::string a = Annotator("ana", {"GGGGG", "GGGPP", "GGPPP", "GGPGP", "GGGGG", "skip"});
  const std::string b = Annotator("bo", {"GGGGG", "GGGPP", "GPPPG", "GGPPG", "skip", "skip"});
  const std::string out = Path("merged.jsonl");
  const auto r = RunCli("merge-labels " + a + " " + b + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("merge-labels: 2 annotators (" + a + " human:ana, " + b + " human:bo), agent level, rule majority"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("in_circle: 6 episodes answered; 20 pursuers answered by every annotator: 16 alike (80.0 %), "
                          "Cohen's kappa 0.560"),
            std::string::npos)
      << r.output;
  // Episodes 2 and 3 differ; with two voters every difference is a tie, dropped.
  EXPECT_NE(r.output.find("  merged: 3 records; 3 episodes agreed, 2 in conflict (2 dropped), 1 skipped by all who saw "
                          "them"),
            std::string::npos)
      << r.output;
  auto episodes = [](const std::vector<LabelRecord>& records) {
    std::vector<int64_t> ids;
    for (const auto& record : records) ids.push_back(record.episode);
    return ids;
  };
  const auto majority = ReadLabelFile(out);
  EXPECT_EQ(episodes(majority), (std::vector<int64_t>{0, 1, 4}));
  EXPECT_EQ(majority[0].source, "merge:majority");
  EXPECT_EQ(majority[0].dataset, "d1");

  ASSERT_EQ(RunCli("merge-labels " + a + " " + b + " --out " + out + " --rule first").exit_code, 0);
  const auto first = ReadLabelFile(out);
  EXPECT_EQ(episodes(first), (std::vector<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(first[2].agents[1].verdict, Verdict::kGood);  // ana's, the first file's
  // The other order gives bo's answers, and episode 4 from ana, the only one who gave verdicts.
  ASSERT_EQ(RunCli("merge-labels " + b + " " + a + " --out " + out + " --rule first").exit_code, 0);
  const auto first_bo = ReadLabelFile(out);
  EXPECT_EQ(episodes(first_bo), (std::vector<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(first_bo[2].agents[1].verdict, Verdict::kPoor);

  const auto drop = RunCli("merge-labels " + a + " " + b + " --out " + out + " --rule drop");
  ASSERT_EQ(drop.exit_code, 0) << drop.output;
  EXPECT_EQ(episodes(ReadLabelFile(out)), (std::vector<int64_t>{0, 1, 4}));
}

// Three annotators, 10 pursuers (episodes 0 and 1), ratings per pursuer (good, poor):
//   6 pursuers (3, 0), 2 pursuers (0, 3), 2 pursuers (2, 1).
//   P_i = (sum n^2 - 3) / 6: 1 for the first eight, (4 + 1 - 3) / 6 = 1/3 for the last two;
//   P = (8 + 2/3) / 10 = 13/15. Shares: good 22/30, poor 8/30; P_e = (484 + 64) / 900 = 137/225.
//   kappa = (13/15 - 137/225) / (1 - 137/225) = (58/225) / (88/225) = 29/44 = 0.659.
// The majority decides pursuer 4 of both episodes (2 to 1), so both are written.
TEST_F(MergeLabels, FleissKappaOfThreeAnnotatorsAndTheMajority) {
  const std::string a = Annotator("a", {"GGGGG", "GGPPG"});
  const std::string b = Annotator("b", {"GGGGG", "GGPPP"});
  const std::string c = Annotator("c", {"GGGGP", "GGPPG"});
  const std::string out = Path("merged.jsonl");
  const auto r = RunCli("merge-labels " + a + " " + b + " " + c + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("in_circle: 2 episodes answered; 10 pursuers answered by every annotator: 8 alike (80.0 %), "
                          "Fleiss' kappa 0.659"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("  merged: 2 records; 0 episodes agreed, 2 in conflict (0 dropped)"), std::string::npos) << r.output;
  const auto merged = ReadLabelFile(out);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].agents[4].verdict, Verdict::kGood);
  EXPECT_EQ(merged[1].agents[4].verdict, Verdict::kGood);
  EXPECT_EQ(merged[1].agents[2].verdict, Verdict::kPoor);
}

// Team level, two annotators on pairs (0, 1), (2, 3), (4, 5):
//   ana: 1 better, 2 better, about the same; bo: 1 better, 3 better, about the same.
//   Categories (first better, second better, same): ana (0, 1, 0)+(1, 0, 0)+(0, 0, 1) -> shares
//   1/3 each; bo (0, 1, 0) twice and (0, 0, 1) -> 0, 2/3, 1/3. p_o = 2/3;
//   p_e = 1/3 * 0 + 1/3 * 2/3 + 1/3 * 1/3 = 1/3; kappa = (2/3 - 1/3) / (2/3) = 0.5.
TEST_F(MergeLabels, TeamLevelAboutTheSameIsAnAnswerButNoPreference) {
  const auto team_file = [&](const std::string& name, int64_t better_of_second) {
    const std::string head = R"({"schema":1,"criterion":"in_circle","source":"human:)" + name + R"(","dataset":"d1",)";
    const std::string text = head + R"("better":1,"worse":0})" "\n" + head + R"("better":)" +
                             std::to_string(better_of_second) + R"(,"worse":)" + std::to_string(5 - better_of_second) +
                             "}\n" +
                             R"({"schema":2,"episodes":[4,5],"criterion":"in_circle","source":"human:)" + name +
                             R"(","dataset":"d1","skip":"about_the_same"})" "\n";
    std::ofstream(Path(name + ".jsonl")) << text;
    return Path(name + ".jsonl");
  };
  const std::string a = team_file("ana", 2);
  const std::string b = team_file("bo", 3);
  const std::string out = Path("merged.jsonl");
  const auto r = RunCli("merge-labels " + a + " " + b + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("in_circle: 3 pairs answered; 3 pairs answered by every annotator: 2 alike (66.7 %), "
                          "Cohen's kappa 0.500"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("  merged: 1 records; 2 pairs agreed, 1 in conflict (1 dropped), 0 skipped by all who saw them, "
                          "1 about the same (no preference)"),
            std::string::npos)
      << r.output;
  const auto merged = ReadTeamLabelFile(out);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(merged[0].better, 1);
  EXPECT_EQ(merged[0].worse, 0);
  EXPECT_EQ(merged[0].source, "merge:majority");
  // A team-level file written before is a label file: merging again replaces it.
  EXPECT_EQ(RunCli("merge-labels " + a + " " + b + " --out " + out + " --rule first").exit_code, 0);
  EXPECT_EQ(ReadTeamLabelFile(out).size(), 2u);
}

TEST_F(MergeLabels, AgreementWithAnEvaluatorNeedsTheEpisodes) {
  const std::string episodes = Path("episodes.h5");
  ASSERT_EQ(RunCli("rollout --policy heuristic --episodes 4 --seed 5 --num-envs 1 --no-observations --out " + episodes)
                .exit_code,
            0);
  const std::string a = Path("a.jsonl");
  ASSERT_EQ(RunCli("label --episodes " + episodes + " --evaluator in_circle --out " + a).exit_code, 0);
  // b disagrees with the evaluator on one pursuer of twenty.
  std::vector<LabelRecord> flipped = ReadLabelFile(a);
  for (auto& record : flipped) record.source = "human:bo";
  Verdict& verdict = flipped[0].agents[2].verdict;
  verdict = verdict == Verdict::kGood ? Verdict::kPoor : Verdict::kGood;
  const std::string b = Path("b.jsonl");
  WriteLabelFile(b, flipped);
  const std::string out = Path("merged.jsonl");
  const auto r = RunCli("merge-labels " + a + " " + b + " --out " + out + " --evaluator in_circle --episodes " + episodes);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("  agreement with in_circle: " + a + " 100.0 % (20 of 20 pursuers)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("  agreement with in_circle: " + b + " 95.0 % (19 of 20 pursuers)"), std::string::npos) << r.output;

  // Team level: the evaluator prefers the higher team share of a pair, and calls equal shares
  // about the same. ana answers pairs (0, 1) and (2, 3) as it does; bo reverses pair (2, 3), whose
  // shares differ.
  const auto shares = ReadLabelFile(a);
  ASSERT_NE(shares[2].TeamShare(), shares[3].TeamShare());
  const auto team_file = [&](const std::string& name, bool reverse_second) {
    std::string text;
    for (int64_t first = 0; first < 4; first += 2) {
      const double share_a = shares[first].TeamShare(), share_b = shares[first + 1].TeamShare();
      const std::string head = R"({"schema":2,"criterion":"in_circle","source":"human:)" + name + R"(","dataset":")" +
                               shares[0].dataset + "\",";
      if (share_a == share_b) {
        text += head + R"("episodes":[)" + std::to_string(first) + "," + std::to_string(first + 1) +
                R"(],"skip":"about_the_same"})" "\n";
        continue;
      }
      const int64_t better = (share_a > share_b) != (reverse_second && first == 2) ? first : first + 1;
      text += head + R"("better":)" + std::to_string(better) + R"(,"worse":)" + std::to_string(2 * first + 1 - better) +
              "}\n";
    }
    std::ofstream(Path(name + "_team.jsonl")) << text;
    return Path(name + "_team.jsonl");
  };
  const std::string team_a = team_file("ana", false), team_b = team_file("bo", true);
  const auto team = RunCli("merge-labels " + team_a + " " + team_b + " --out " + Path("team_merged.jsonl") +
                           " --evaluator in_circle --episodes " + episodes);
  ASSERT_EQ(team.exit_code, 0) << team.output;
  EXPECT_NE(team.output.find("  agreement with in_circle: " + team_a + " 100.0 % (2 of 2 pairs)"), std::string::npos)
      << team.output;
  EXPECT_NE(team.output.find("  agreement with in_circle: " + team_b + " 50.0 % (1 of 2 pairs)"), std::string::npos)
      << team.output;

  // Labels of other episodes than --episodes are refused, naming the file and line.
  const std::string other = Annotator("other", {"GGGGG"});
  std::filesystem::remove(out);
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + other + " --out " + out + " --episodes " + episodes),
                     other + ":1: the record judges episode dataset d1, but " + episodes + " is dataset " +
                         EpisodeReader(episodes).Fingerprint() + "; merge the labels of one dataset");
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + b + " --out " + out + " --evaluator in_circle"),
                     "--evaluator needs --episodes, the episode file the labels judge");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(MergeLabels, BadInputIsRefusedInOneLineAndNothingIsWritten) {
  const std::string a = Annotator("ana", {"GGGGG", "GGGPP"});
  const std::string b = Annotator("bo", {"GGGGG", "GGGPP"});
  const std::string foreign = Annotator("cy", {"GGGGG", "GGGPP"}, "d2");
  const std::string out = Path("merged.jsonl");
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + foreign + " --out " + out),
                     foreign + ":1: the record judges episode dataset d2, but " + a +
                         ":1 judges dataset d1; merge the labels of one dataset");
  ExpectOneErrorLine(RunCli("merge-labels " + a + " --out " + out),
                     "merge-labels needs the label files of at least two annotators; got 1");
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + a + " --out " + out),
                     a + " is given twice (as " + a + "); give each annotator's file once");
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + b + " --out " + out + " --rule vote"),
                     "--rule 'vote' is not one of majority, first, drop");
  const std::string pursuers = Path("four.jsonl");
  {
    std::vector<LabelRecord> records = ReadLabelFile(b);
    records[1].agents.pop_back();
    WriteLabelFile(pursuers, records);
  }
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + pursuers + " --out " + out),
                     pursuers + ":2: episode 1 has 4 agents here, 5 in " + a + ":2; the files judge other episodes");
  const std::string team = Path("team.jsonl");
  std::ofstream(team) << R"({"schema":1,"criterion":"in_circle","source":"human:dee","dataset":"d1","better":1,"worse":0})"
                      << "\n";
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + team + " --out " + out),
                     team + " holds team-level records, " + a + " agent-level ones; merge files of one level");
  EXPECT_FALSE(std::filesystem::exists(out));
  // No output lands on an input.
  const std::string before = ReadText(a);
  ExpectOneErrorLine(RunCli("merge-labels " + a + " " + b + " --out " + a),
                     "--out " + a + " is the same file as label file " + a);
  EXPECT_EQ(ReadText(a), before);
}

}  // namespace
}  // namespace prefmarl

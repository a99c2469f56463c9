#include "prefmarl/core/label_io.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;

class LabelIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("prefmarl_label_io_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // The message of the FileError `body` throws (fails the test when it throws none).
  template <typename Body>
  static std::string ErrorOf(Body&& body) {
    try {
      body();
    } catch (const FileError& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected a FileError";
    return "";
  }

  fs::path dir_;
};

LabelRecord Sample(int64_t episode) {
  LabelRecord r;
  r.episode = episode;
  r.criterion = "crossing";
  r.source = "crossing";
  Evidence crossing;
  crossing.kind = "crossing";
  crossing.step = 12;
  crossing.other_step = 15;
  crossing.other = 2;
  crossing.x = 10.5;
  crossing.y = -3.25;
  r.agents.push_back({Verdict::kPoor, {crossing}});
  r.agents.push_back({Verdict::kGood, {}});
  Evidence farthest;
  farthest.kind = "max_distance";
  farthest.value = 812.0;
  r.agents.push_back({Verdict::kGood, {farthest}});
  return r;
}

TEST_F(LabelIoTest, RecordsRoundTripThroughAFile) {
  const std::vector<LabelRecord> records = {Sample(0), Sample(7)};
  const std::string path = (dir_ / "labels.jsonl").string();
  WriteLabelFile(path, records);
  const auto back = ReadLabelFile(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].episode, 7);
  EXPECT_EQ(back[0].criterion, "crossing");
  ASSERT_EQ(back[0].agents.size(), 3u);
  EXPECT_EQ(back[0].agents[0].verdict, Verdict::kPoor);
  const Evidence& e = back[0].agents[0].evidence.at(0);
  EXPECT_EQ(e.kind, "crossing");
  EXPECT_EQ(e.step, 12);
  EXPECT_EQ(e.other_step, 15);
  EXPECT_EQ(e.other, 2);
  EXPECT_DOUBLE_EQ(e.x, 10.5);
  EXPECT_DOUBLE_EQ(e.y, -3.25);
  EXPECT_TRUE(std::isnan(e.value));
  const Evidence& f = back[0].agents[2].evidence.at(0);
  EXPECT_EQ(f.step, -1);
  EXPECT_DOUBLE_EQ(f.value, 812.0);
  // Unset fields are left out of the line, and the team share is written.
  const std::string line = ToJsonLine(records[0]);
  EXPECT_EQ(line.find("NaN"), std::string::npos);
  EXPECT_NE(line.find("\"team_share\":0.6666"), std::string::npos) << line;
  EXPECT_EQ(ToJsonLine(back[0]), line);
}

TEST_F(LabelIoTest, ReaderNamesFileAndLineOfTheFirstBadLine) {
  const std::string good = ToJsonLine(Sample(0));
  struct Case {
    std::string line;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"{not json", "not valid JSON"},
      {"[1, 2]", "expected a JSON object"},
      {R"({"schema":3,"episode":0,"criterion":"c","source":"s","team_share":1,"agents":[{"agent":0,"verdict":"good"}]})",
       "label schema 3 is not supported"},
      {R"({"schema":1,"episode":-1,"criterion":"c","source":"s","team_share":1,"agents":[{"agent":0,"verdict":"good"}]})",
       "'episode' is -1"},
      {R"({"schema":1,"episode":0,"criterion":"c","source":"s","team_share":1,"agents":[{"agent":0,"verdict":"fine"}]})",
       "verdict 'fine' is not one of good, poor"},
      {R"({"schema":1,"episode":0,"criterion":"c","source":"s","team_share":0.5,"agents":[{"agent":0,"verdict":"good"}]})",
       "'team_share' is 0.5 but the verdicts give 1"},
      {R"({"schema":1,"episode":0,"criterion":"c","source":"s","team_share":1,"agents":[{"agent":1,"verdict":"good"}]})",
       "entries must list agents 0, 1, ... in order"},
      {R"({"schema":1,"episode":0,"criterion":"c","source":"s","team_share":1,"agent":[]})", "unknown key 'agent'"},
      {R"({"schema":1,"episode":0,"criterion":"c","team_share":1,"agents":[{"agent":0,"verdict":"good"}]})",
       "has no 'source'"},
      {R"({"schema":1,"episode":0,"criterion":"c","source":"s","team_share":1,"agents":[{"agent":0,"verdict":"good","evidence":[{"step":3}]}]})",
       "evidence has no 'kind'"},
      {R"({"schema":1,"episode":0,"episode":1,"criterion":"c","source":"s","team_share":1,"agents":[{"agent":0,"verdict":"good"}]})",
       "key 'episode' appears twice in one object"},
      {R"({"schema":1,"episode":0,"criterion":"c","source":"s","team_share":1,"agents":[{"agent":0,"verdict":"poor","verdict":"good"}]})",
       "key 'verdict' appears twice in one object"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.line);
    const std::string path = Write("bad.jsonl", good + "\n\n" + c.line + "\n");
    const std::string message = ErrorOf([&] { ReadLabelFile(path); });
    EXPECT_NE(message.find(path + ":3"), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
  }
}

TEST_F(LabelIoTest, ReaderRefusesTwoRecordsForOneEpisodeAndCriterion) {
  const std::string path = Write("dup.jsonl", ToJsonLine(Sample(4)) + "\n" + ToJsonLine(Sample(5)) + "\n" +
                                                  ToJsonLine(Sample(4)) + "\n");
  const std::string message = ErrorOf([&] { ReadLabelFile(path); });
  EXPECT_NE(message.find(":3: a second record for episode 4"), std::string::npos) << message;
  EXPECT_NE(message.find("line 1"), std::string::npos) << message;
  EXPECT_NE(ErrorOf([&] { ReadLabelFile((dir_ / "missing.jsonl").string()); }).find("cannot open"), std::string::npos);
}

// A file of the other level is named by its level, not by the first key that level lacks.
TEST_F(LabelIoTest, ARecordOfTheOtherLevelIsNamedByItsLevel) {
  const std::string team = R"({"schema":1,"criterion":"crossing","source":"human:ana","better":1,"worse":0})";
  const std::string path = Write("team.jsonl", "\n" + team + "\n");
  EXPECT_EQ(ErrorOf([&] { ReadLabelFile(path); }),
            path + ":2: a team-level record (keys 'better'/'worse') where agent-level records are expected; "
                   "team-level files are read by fit-reward and label-server with --level team");
  EXPECT_EQ(ErrorOf([&] { ImportLabels(path, {{0, 3}, {1, 3}}, "crossing"); }),
            path + ":2: a team-level record (keys 'better'/'worse') where agent-level records are expected; "
                   "team-level files are read by fit-reward and label-server with --level team");
  const std::string agent = Write("agent.jsonl", ToJsonLine(Sample(0)) + "\n");
  EXPECT_EQ(ErrorOf([&] { ReadTeamLabelFile(agent); }),
            agent + ":1: an agent-level record (keys 'episode'/'agents') where team-level records are expected; "
                    "agent-level files are read without --level team");
}

TEST_F(LabelIoTest, AnUnknownKeyNamesTheNearestValidOne) {
  const std::string path =
      Write("typo.jsonl", R"({"schema":1,"episode":0,"criterion":"c","source":"s","team_share":1,"agnets":[]})" "\n");
  EXPECT_EQ(ErrorOf([&] { ReadLabelFile(path); }),
            path + ":1: unknown key 'agnets' in a label record (did you mean 'agents'?); valid keys are schema, episode, "
                   "criterion, source, dataset, team_share, agents, comment");
}

// A dataset of three episodes (ids 0, 1, 2) with three pursuers each.
const std::map<int64_t, int> kDataset = {{0, 3}, {1, 3}, {2, 3}};

TEST_F(LabelIoTest, ImportMergesAgentLinesAndRecords) {
  const std::string path = Write("import.jsonl",
                                 R"({"episode": 2, "agent": 1, "verdict": "poor"})"
                                 "\n"
                                 R"({"episode": 2, "agent": 0, "verdict": "good", "criterion": "crossing"})"
                                 "\n"
                                 R"({"episode": 2, "agent": 2, "verdict": "good", "evidence": [{"kind": "note", "step": 4}]})"
                                 "\n"
                                 R"({"episode": 2, "agent": 1, "verdict": "poor"})"
                                 "\n" +
                                     ToJsonLine(Sample(0)) + "\n");
  const auto records = ImportLabels(path, kDataset, "crossing", "human:alice");
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].episode, 0);
  EXPECT_EQ(records[1].episode, 2);
  EXPECT_EQ(records[1].source, "human:alice");
  EXPECT_EQ(records[1].criterion, "crossing");
  ASSERT_EQ(records[1].agents.size(), 3u);
  EXPECT_EQ(records[1].agents[0].verdict, Verdict::kGood);
  EXPECT_EQ(records[1].agents[1].verdict, Verdict::kPoor);
  EXPECT_EQ(records[1].agents[2].evidence.at(0).step, 4);
}

// A verdict line names its agent as "agent", or by the environment's word for its learning agents
// ("pursuer" in the USV game's pictures) when the import is given it: the same labels. Both in one
// line are refused, and without the word the key is unknown.
TEST_F(LabelIoTest, ImportReadsTheAgentUnderEitherKey) {
  const std::string lines = R"({"episode": 1, "KEY": 0, "verdict": "good"})" "\n"
                            R"({"episode": 1, "KEY": 1, "verdict": "poor"})" "\n"
                            R"({"episode": 1, "KEY": 2, "verdict": "good"})" "\n";
  const auto with_key = [&](const std::string& key) {
    std::string text = lines;
    for (std::size_t at = text.find("KEY"); at != std::string::npos; at = text.find("KEY")) text.replace(at, 3, key);
    return ImportLabels(Write(key + ".jsonl", text), kDataset, "crossing", "", "pursuer");
  };
  const auto agent = with_key("agent"), pursuer = with_key("pursuer");
  ASSERT_EQ(agent.size(), 1u);
  ASSERT_EQ(agent[0].agents.size(), 3u);
  EXPECT_EQ(agent[0].agents[1].verdict, Verdict::kPoor);
  EXPECT_EQ(ToJsonLine(agent[0]), ToJsonLine(pursuer.at(0)));
  const std::string both = Write("both.jsonl", R"({"episode": 1, "agent": 1, "pursuer": 1, "verdict": "good"})" "\n");
  EXPECT_NE(ErrorOf([&] { ImportLabels(both, kDataset, "crossing", "", "pursuer"); })
                .find("the line gives both 'agent' and 'pursuer'; give the agent once, as 'agent'"),
            std::string::npos);
  const std::string noun = Write("noun.jsonl", R"({"episode": 1, "pursuer": 1, "verdict": "good"})" "\n");
  EXPECT_NE(ErrorOf([&] { ImportLabels(noun, kDataset, "crossing"); }).find("unknown key 'pursuer'"), std::string::npos);
}

// An import keeps who labelled a record unless --source says otherwise; verdict lines name no one.
TEST_F(LabelIoTest, ImportKeepsTheSourceOfEachRecord) {
  LabelRecord ana = Sample(0);
  ana.source = "human:ana";
  const std::string path = Write("sources.jsonl", ToJsonLine(ana) + "\n" + ToJsonLine(Sample(1)) + "\n" +
                                                      R"({"episode": 2, "agent": 0, "verdict": "good"})" "\n"
                                                      R"({"episode": 2, "agent": 1, "verdict": "good"})" "\n"
                                                      R"({"episode": 2, "agent": 2, "verdict": "poor"})" "\n");
  const auto own = ImportLabels(path, kDataset, "crossing");
  ASSERT_EQ(own.size(), 3u);
  EXPECT_EQ(own[0].source, "human:ana");
  EXPECT_EQ(own[1].source, "crossing");
  EXPECT_EQ(own[2].source, "import");
  for (const auto& record : ImportLabels(path, kDataset, "crossing", "human:bo")) EXPECT_EQ(record.source, "human:bo");
}

TEST_F(LabelIoTest, ImportRefusesEveryInconsistencyWithFileAndLine) {
  const std::string ok = R"({"episode": 1, "agent": 0, "verdict": "good"})";
  struct Case {
    std::string line;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {R"({"episode": 9, "agent": 0, "verdict": "good"})", "episode 9 is not in the dataset"},
      {R"({"episode": 1, "agent": 3, "verdict": "good"})", "agent 3 is out of range; episode 1 has learning agents 0..2"},
      {R"({"episode": 1, "agent": -1, "verdict": "good"})", "agent -1 is out of range"},
      {R"({"episode": 1, "agent": 1, "verdict": "meh"})", "verdict 'meh' is not one of good, poor"},
      {R"({"episode": 1, "agent": 0, "verdict": "poor"})", "is 'poor' here but 'good' on line 1"},
      {R"({"episode": 1, "agent": 1, "verdict": "good", "criterion": "assignment"})", "criterion 'assignment'"},
      {R"({"episode": 1, "agnet": 1, "verdict": "good"})", "(did you mean 'agent'?)"},
      {R"({"episode": 1, "verdict": "good"})", "the line has no 'agent'"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.line);
    const std::string path = Write("bad_import.jsonl", ok + "\n" + c.line + "\n");
    const std::string message = ErrorOf([&] { ImportLabels(path, kDataset, "crossing"); });
    EXPECT_NE(message.find(path + ":2"), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
  }
  // A record whose pursuer count disagrees with the dataset.
  LabelRecord two = Sample(1);
  two.agents.pop_back();
  const std::string path = Write("short.jsonl", ToJsonLine(two) + "\n");
  EXPECT_NE(ErrorOf([&] { ImportLabels(path, kDataset, "crossing"); }).find("the record has 2 agents; episode 1 has 3"),
            std::string::npos);
}

TEST_F(LabelIoTest, ImportRefusesAnEpisodeLabelledOnlyInPart) {
  const std::string path = Write("partial.jsonl",
                                 R"({"episode": 0, "agent": 0, "verdict": "good"})"
                                 "\n"
                                 R"({"episode": 1, "agent": 1, "verdict": "good"})"
                                 "\n"
                                 R"({"episode": 0, "agent": 1, "verdict": "poor"})"
                                 "\n"
                                 R"({"episode": 0, "agent": 2, "verdict": "poor"})"
                                 "\n");
  const std::string message = ErrorOf([&] { ImportLabels(path, kDataset, "crossing"); });
  EXPECT_NE(message.find(path + ":2: episode 1 is labelled only in part; agents 0, 2 have no verdict"),
            std::string::npos)
      << message;
}

// A person's verdict line with a key twice would keep only one of its values.
TEST_F(LabelIoTest, ImportRefusesAKeyGivenTwice) {
  const std::string path = Write("twice.jsonl", R"({"episode": 0, "agent": 0, "verdict": "poor", "verdict": "good"})" "\n");
  const std::string message = ErrorOf([&] { ImportLabels(path, {{0, 1}}, "crossing"); });
  EXPECT_NE(message.find(path + ":1: key 'verdict' appears twice in one object"), std::string::npos) << message;
}

TEST_F(LabelIoTest, TheDatasetOfTheLabelsIsCheckedByFingerprint) {
  std::vector<LabelRecord> records = {Sample(0), Sample(1)};
  for (auto& r : records) r.dataset = "00000000000000aa";
  const std::string path = Write("bound.jsonl", "");
  WriteLabelFile(path, records);
  const auto read = ReadLabelFile(path);
  EXPECT_EQ(read.at(1).dataset, "00000000000000aa");
  EXPECT_EQ(MatchLabelsToDataset(read, path, "00000000000000aa", "e.h5").status, DatasetMatch::Status::kMatch);
  const DatasetMatch other = MatchLabelsToDataset(read, path, "00000000000000bb", "e.h5");
  EXPECT_EQ(other.status, DatasetMatch::Status::kMismatch);
  EXPECT_EQ(other.message, path + ": the labels judge episode dataset 00000000000000aa (record of episode 0), but e.h5 "
                                  "is dataset 00000000000000bb; use the episode file they were made on, or label e.h5");
  EXPECT_THROW(RequireLabelsMatchDataset(read, path, "00000000000000bb", "e.h5"), FileError);
  std::vector<LabelRecord> old = {Sample(0)};
  EXPECT_EQ(MatchLabelsToDataset(old, path, "00000000000000bb", "e.h5").status, DatasetMatch::Status::kUnknown);
  // Lines of one import that name two datasets are refused.
  LabelRecord second = Sample(1);
  second.dataset = "00000000000000bb";
  const std::string mixed = Write("mixed.jsonl", ToJsonLine(records[0]) + "\n" + ToJsonLine(second) + "\n");
  const std::string message = ErrorOf([&] { ImportLabels(mixed, {{0, 3}, {1, 3}}, "crossing"); });
  EXPECT_NE(message.find(mixed + ":2: the line names episode dataset 00000000000000bb, line 1 names 00000000000000aa"),
            std::string::npos)
      << message;
}

}  // namespace
}  // namespace prefmarl

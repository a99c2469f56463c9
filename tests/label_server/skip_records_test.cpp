// Skip records and comments in label files (label_io.hpp): the line format, the schema a record is
// written with, and every reader of labels for training passing skips over without making a
// verdict of them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"

namespace prefmarl {
namespace {

class SkipRecords : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("prefmarl_skip_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::filesystem::path dir_;
};

template <typename Read>
std::string ErrorOf(Read read) {
  try {
    read();
  } catch (const FileError& e) {
    return e.what();
  }
  return "accepted";
}

constexpr const char* kVerdicts =
    R"({"schema":1,"episode":0,"criterion":"in_circle","source":"human:ana","dataset":"d1","team_share":0.5,)"
    R"("agents":[{"agent":0,"verdict":"good","evidence":[]},{"agent":1,"verdict":"poor","evidence":[]}]})";
constexpr const char* kSkip =
    R"({"schema":2,"episode":1,"criterion":"in_circle","source":"human:ana","dataset":"d1","skip":"cant_tell","comment":"fog"})";

TEST_F(SkipRecords, ALineReadsBackAsWrittenAtBothLevels) {
  SkipRecord agent;
  agent.episodes = {1};
  agent.criterion = "in_circle";
  agent.source = "human:ana";
  agent.dataset = "d1";
  agent.comment = "fog";
  EXPECT_EQ(ToJsonLine(agent), kSkip);
  const SkipRecord back = ParseSkipLine(kSkip, "s.jsonl:1");
  EXPECT_EQ(back.episodes, std::vector<int64_t>{1});
  EXPECT_EQ(back.reason, SkipReason::kCantTell);
  EXPECT_EQ(back.comment, "fog");
  EXPECT_FALSE(back.TeamLevel());

  SkipRecord team = agent;
  team.episodes = {5, 4};
  team.reason = SkipReason::kAboutTheSame;
  team.comment.clear();
  const std::string line = ToJsonLine(team);
  EXPECT_EQ(line, R"({"schema":2,"episodes":[5,4],"criterion":"in_circle","source":"human:ana","dataset":"d1",)"
                  R"("skip":"about_the_same"})");
  EXPECT_TRUE(ParseSkipLine(line, "s.jsonl:2").TeamLevel());
}

TEST_F(SkipRecords, BadSkipLinesAreRefusedByName) {
  const auto refusal = [](const std::string& line) { return ErrorOf([&] { ParseSkipLine(line, "s.jsonl:3"); }); };
  EXPECT_EQ(refusal(R"({"schema":2,"episode":1,"criterion":"c","source":"s","skip":"about_the_same"})"),
            "s.jsonl:3: 'skip' is \"about_the_same\"; expected cant_tell (about_the_same compares two episodes)");
  EXPECT_EQ(refusal(R"({"schema":2,"episodes":[4,4],"criterion":"c","source":"s","skip":"cant_tell"})"),
            "s.jsonl:3: 'episodes' names episode 4 twice; a team-level skip is of two episodes");
  EXPECT_EQ(refusal(R"({"schema":2,"episode":1,"episodes":[4,5],"criterion":"c","source":"s","skip":"cant_tell"})"),
            "s.jsonl:3: a skip record names either 'episode' (agent level) or 'episodes' (team level, two ids)");
  EXPECT_EQ(refusal(R"({"schema":1,"episode":1,"criterion":"c","source":"s","skip":"cant_tell"})"),
            "s.jsonl:3: a skip record has schema 2 (skips came with it), not 1");
  EXPECT_EQ(refusal(R"({"schema":3,"episode":1,"criterion":"c","source":"s","skip":"cant_tell"})"),
            "s.jsonl:3: label schema 3 is not supported; this build reads schemas 1 to 2");
  // Where a verdict is expected, a skip is named as one.
  EXPECT_EQ(ErrorOf([] { ParseLabelLine(kSkip, "s.jsonl:4"); }),
            "s.jsonl:4: a skip record (key 'skip', no verdict) where a label record is expected; label files are read "
            "with ReadLabelFile, which passes skips over");
}

TEST_F(SkipRecords, ReadersPassSkipsOverAndNeverMakeAVerdictOfThem) {
  const std::string path = Write("mixed.jsonl", std::string(kVerdicts) + "\n" + kSkip + "\n");
  const auto records = ReadLabelFile(path);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].episode, 0);
  const LabelFileRecords any = ReadAnyLabelFile(path);
  EXPECT_EQ(any.level, FeedbackLevel::kAgent);
  EXPECT_EQ(any.agent.size(), 1u);
  ASSERT_EQ(any.skipped.size(), 1u);
  EXPECT_EQ(any.skipped[0].line, 2);
  // The importer (what label-server files go through) imports episode 0 only: episode 1 has no
  // verdict, and none is made up for it.
  const auto imported = ImportLabels(path, {{0, 2}, {1, 2}}, "in_circle");
  ASSERT_EQ(imported.size(), 1u);
  EXPECT_EQ(imported[0].episode, 0);
  // A file of skips only holds no labels.
  const std::string skips = Write("skips.jsonl", std::string(kSkip) + "\n");
  EXPECT_TRUE(ReadAnyLabelFile(skips).agent.empty());
  EXPECT_EQ(ErrorOf([&] { ImportLabels(skips, {{1, 2}}, "in_circle"); }), skips + ": holds no labels; nothing to import");
}

TEST_F(SkipRecords, OneAnswerPerEpisodeAndLevelAreChecked) {
  const std::string skip_of_0 =
      R"({"schema":2,"episode":0,"criterion":"in_circle","source":"human:ana","dataset":"d1","skip":"cant_tell"})";
  const std::string twice = Write("twice.jsonl", std::string(kVerdicts) + "\n" + skip_of_0 + "\n");
  EXPECT_EQ(ErrorOf([&] { ReadLabelFile(twice); }),
            twice + ":2: a second record for episode 0 and criterion 'in_circle' (the first is on line 1)");
  const std::string team_skip =
      R"({"schema":2,"episodes":[0,1],"criterion":"in_circle","source":"human:ana","skip":"about_the_same"})";
  const std::string mixed = Write("levels.jsonl", std::string(kVerdicts) + "\n" + team_skip + "\n");
  EXPECT_EQ(ErrorOf([&] { ReadLabelFile(mixed); }),
            mixed + ":2: a team-level skip record (key 'episodes') where agent-level records are expected; team-level "
                    "files are read by fit-reward and label-server with --level team");
  EXPECT_EQ(ErrorOf([&] { ReadAnyLabelFile(mixed); }),
            mixed + ":2: a team-level skip record (episodes), but line 1 is an agent-level label record; a label file "
                    "holds records of one kind");
  const std::string team = Write("team.jsonl", team_skip + "\n");
  EXPECT_EQ(ReadAnyLabelFile(team).level, FeedbackLevel::kTeam);
  EXPECT_TRUE(ReadTeamLabelFile(team).empty());
}

TEST_F(SkipRecords, ACommentIsKeptAndRaisesTheSchemaToTwoOnly) {
  LabelRecord record = ParseLabelLine(kVerdicts, "c.jsonl:1");
  EXPECT_EQ(ToJsonLine(record), kVerdicts);  // no comment: schema 1, readable by builds of schema 1
  record.comment = "pursuer 1 never moved";
  const std::string line = ToJsonLine(record);
  EXPECT_EQ(line.rfind(R"({"schema":2,)", 0), 0u) << line;
  EXPECT_NE(line.find(R"(,"comment":"pursuer 1 never moved"})"), std::string::npos) << line;
  EXPECT_EQ(ParseLabelLine(line, "c.jsonl:2").comment, "pursuer 1 never moved");

  TeamLabelRecord choice;
  choice.better = 1;
  choice.worse = 0;
  choice.criterion = "in_circle";
  choice.source = "human:ana";
  choice.comment = "close";
  EXPECT_EQ(ToJsonLine(choice),
            R"({"schema":2,"criterion":"in_circle","source":"human:ana","better":1,"worse":0,"comment":"close"})");
  EXPECT_EQ(ParseTeamLabelLine(ToJsonLine(choice), "c.jsonl:3").comment, "close");
  EXPECT_EQ(ErrorOf([] {
              ParseLabelLine(R"({"schema":2,"episode":0,"criterion":"c","source":"s","team_share":1,)"
                             R"("agents":[{"agent":0,"verdict":"good"}],"comment":""})",
                             "c.jsonl:4");
            }),
            "c.jsonl:4: 'comment' is \"\"; expected a non-empty string");
}

}  // namespace
}  // namespace prefmarl

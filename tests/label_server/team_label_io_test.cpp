// Team-level label records (label_io.hpp): the line format and the checks of the reader.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"

namespace prefmarl {
namespace {

void ExpectRefused(const std::string& line, const std::string& part) {
  try {
    ParseTeamLabelLine(line, "t.jsonl:4");
    ADD_FAILURE() << "accepted: " << line;
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(TeamLabelRecords, ALineReadsBackAsWritten) {
  TeamLabelRecord record;
  record.better = 5;
  record.worse = 4;
  record.criterion = "in_circle";
  record.source = "human:ana";
  const std::string line = ToJsonLine(record);
  EXPECT_EQ(line, R"({"schema":1,"criterion":"in_circle","source":"human:ana","better":5,"worse":4})");
  const TeamLabelRecord back = ParseTeamLabelLine(line, "t.jsonl:1");
  EXPECT_EQ(back.better, 5);
  EXPECT_EQ(back.worse, 4);
  EXPECT_EQ(back.criterion, "in_circle");
  EXPECT_EQ(back.source, "human:ana");
  EXPECT_TRUE(back.dataset.empty());
  record.dataset = "d41d8cd9";
  EXPECT_EQ(ParseTeamLabelLine(ToJsonLine(record), "t.jsonl:2").dataset, "d41d8cd9");
}

TEST(TeamLabelRecords, BadLinesAreRefusedWithTheLine) {
  ExpectRefused(R"({"schema":1,"criterion":"c","source":"s","better":3,"worse":3})",
                "t.jsonl:4: 'better' and 'worse' are both episode 3; a team-level record compares two episodes");
  ExpectRefused(R"({"schema":3,"criterion":"c","source":"s","better":3,"worse":4})", "t.jsonl:4: label schema 3 is not supported");
  ExpectRefused(R"({"schema":1,"criterion":"c","source":"s","better":-1,"worse":4})",
                "t.jsonl:4: 'better' is -1; expected at least 0");
  ExpectRefused(R"({"schema":1,"criterion":"c","source":"s","better":1})", "t.jsonl:4: the record has no 'worse'");
  ExpectRefused(R"({"schema":1,"criterion":"c","source":"s","better":1,"worse":2,"episode":1})",
                "t.jsonl:4: unknown key 'episode' in a team-level label record");
  ExpectRefused("[1]", "t.jsonl:4: expected a JSON object");
}

TEST(TeamLabelRecords, AFileWithOnePairTwiceIsRefusedNamingBothLines) {
  const std::string path = (std::filesystem::temp_directory_path() / "team_label_io_test.jsonl").string();
  std::ofstream(path) << R"({"schema":1,"criterion":"c","source":"s","better":1,"worse":0})" << "\n\n"
                      << R"({"schema":1,"criterion":"d","source":"s","better":0,"worse":1})" << "\n"
                      << R"({"schema":1,"criterion":"c","source":"s","better":0,"worse":1})" << "\n";
  try {
    ReadTeamLabelFile(path);
    ADD_FAILURE() << "a repeated pair was accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":4: a second record for episodes 0 and 1 and criterion 'c' (the first is "
                                                "on line 1)"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(path) << R"({"schema":1,"criterion":"c","source":"s","better":1,"worse":0})" << "\n"
                      << R"({"schema":1,"criterion":"d","source":"s","better":0,"worse":1})" << "\n";
  EXPECT_EQ(ReadTeamLabelFile(path).size(), 2u);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace prefmarl

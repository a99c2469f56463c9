// `prefmarl bt-fit` through the CLI: the text and JSON outputs, the reference and ridge options,
// quoted CSV fields, and one line naming the file and line for every kind of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "support/process.hpp"

namespace prefmarl {
namespace {

using testing::RunCli;

std::string WritePairs(const std::string& name, const std::string& text) {
  const std::filesystem::path folder = std::filesystem::path(PREFMARL_BINARY_DIR) / "tests" / "bradley_terry";
  std::filesystem::create_directories(folder);
  const std::string path = (folder / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

void ExpectOneErrorLine(const testing::CommandResult& r, const std::string& message) {
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output, "prefmarl: error: " + message + "\n");
}

nlohmann::ordered_json FitJson(const std::string& arguments) {
  const auto r = RunCli("bt-fit " + arguments + " --json 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return nlohmann::ordered_json::parse(r.output);
}

// x beats y 30 times and loses 10 times: s_y - s_x = log(1/3), se = sqrt(1/30 + 1/10).
const char kTwoItems[] = "winner,loser,count\nx,y,30\ny,x,10\n";

TEST(BtFitCli, JsonHasTheDocumentedFieldsAndTheClosedForm) {
  const auto json = FitJson("--pairs " + WritePairs("two.csv", kTwoItems));
  std::vector<std::string> keys;
  for (const auto& [key, value] : json.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"items", "log_likelihood", "reference", "comparisons", "iterations",
                                            "converged"}));
  ASSERT_EQ(json["items"].size(), 2u);
  EXPECT_EQ(json["items"][0]["item"], "x");
  EXPECT_EQ(json["items"][0]["score"], 0.0);
  EXPECT_EQ(json["items"][0]["se"], 0.0);
  EXPECT_EQ(json["items"][1]["item"], "y");
  EXPECT_NEAR(json["items"][1]["score"].get<double>(), -std::log(3.0), 1e-6);
  EXPECT_NEAR(json["items"][1]["se"].get<double>(), std::sqrt(1.0 / 30 + 1.0 / 10), 1e-6);
  EXPECT_NEAR(json["log_likelihood"].get<double>(), 30 * std::log(0.75) + 10 * std::log(0.25), 1e-9);
  EXPECT_EQ(json["reference"], "x");
  EXPECT_EQ(json["comparisons"], 2);
  EXPECT_EQ(json["converged"], true);
  EXPECT_GT(json["iterations"].get<int>(), 0);
}

TEST(BtFitCli, TheReferenceOptionMovesTheZero) {
  const auto json = FitJson("--pairs " + WritePairs("two_ref.csv", kTwoItems) + " --reference y");
  EXPECT_EQ(json["reference"], "y");
  EXPECT_NEAR(json["items"][0]["score"].get<double>(), std::log(3.0), 1e-6);
  EXPECT_EQ(json["items"][1]["score"], 0.0);
}

TEST(BtFitCli, PrintsATableOfItemsAndTheLikelihood) {
  const auto r = RunCli("bt-fit --pairs " + WritePairs("table.csv", kTwoItems));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("item        score           se\n"
                           "x        0.000000     0.000000  (reference)\n"
                           "y       -1.098612     0.365148\n"
                           "log-likelihood -22.49340578 over 2 comparisons\n"
                           "Bradley-Terry: 2 items, 2 comparisons (count 40): log-likelihood -22.4934 (mean NLL "
                           "0.562335), ",
                           0),
            0u)
      << r.output;
}

TEST(BtFitCli, CountDefaultsToOneAndItemsMayBeAnyQuotedString) {
  // Items with a comma, a doubled quote and a line break; rows given twice count twice.
  const std::string path = WritePairs("quoted.csv",
                                      "\xEF\xBB\xBFloser, winner\r\n"
                                      "\"a, b\",\"say \"\"hi\"\"\"\r\n"
                                      "\"a, b\",\"say \"\"hi\"\"\"\r\n"
                                      "\"say \"\"hi\"\"\", \"a, b\" \r\n"
                                      "\r\n"
                                      "\"two\nlines\",\"a, b\"\n"
                                      "\"a, b\",\"two\nlines\"\n");
  const auto json = FitJson("--pairs " + path);
  ASSERT_EQ(json["items"].size(), 3u) << json.dump();
  EXPECT_EQ(json["items"][0]["item"], "a, b");
  EXPECT_EQ(json["items"][1]["item"], "say \"hi\"");
  EXPECT_EQ(json["items"][2]["item"], "two\nlines");
  EXPECT_EQ(json["comparisons"], 5);
  // "say "hi"" beat "a, b" twice and lost once: log 2 above it; the other two items tie.
  EXPECT_NEAR(json["items"][1]["score"].get<double>(), std::log(2.0), 1e-6);
  EXPECT_NEAR(json["items"][2]["score"].get<double>(), 0.0, 1e-6);
}

TEST(BtFitCli, RidgeFitsItemsThatOnlyWin) {
  const std::string path = WritePairs("separable.csv", "winner,loser\nboss,a\na,b\nb,a\n");
  const auto json = FitJson("--pairs " + path + " --l2 0.5 --reference a");
  EXPECT_EQ(json["items"][1]["item"], "b");
  EXPECT_NEAR(json["items"][1]["score"].get<double>(), 0.0, 1e-3);  // a and b beat each other once
  EXPECT_GT(json["items"][2]["score"].get<double>(), 0.3);          // boss: finite, above a
  EXPECT_LT(json["items"][2]["score"].get<double>(), 3.0);
  EXPECT_EQ(json["converged"], true);
  const auto no_se = FitJson("--pairs " + path + " --l2 0.5 --no-se");
  EXPECT_TRUE(no_se["items"][1]["se"].is_null());
}

TEST(BtFitCli, BadFilesGiveOneLineNamingTheFileAndLine) {
  auto error = [](const std::string& name, const std::string& text, const std::string& message) {
    const std::string path = WritePairs(name, text);
    SCOPED_TRACE(name);
    ExpectOneErrorLine(RunCli("bt-fit --pairs " + path), path + message);
  };
  error("empty.csv", "", ": empty; expected a header line with the columns winner,loser[,count]");
  error("blank.csv", "\n \n", ": empty; expected a header line with the columns winner,loser[,count]");
  error("header_only.csv", "winner,loser\n", ": no comparisons after the header (line 1)");
  error("no_loser.csv", "winner,count\na,1\n",
        ":1: no column \"loser\" in the header; expected the columns winner, loser and optionally count");
  error("typo.csv", "winner,loser,cout\na,b,1\n",
        ":1: unknown column \"cout\" in the header; expected the columns winner, loser and optionally count");
  error("twice.csv", "winner,loser,winner\na,b,c\n", ":1: column \"winner\" appears twice in the header");
  error("short_row.csv", "winner,loser\na,b\nc\n", ":3: 1 field, expected 2 as in the header");
  error("empty_loser.csv", "winner,loser\na,b\nb, \n", ":3: empty loser");
  error("empty_winner.csv", "winner,loser\n\"\",b\n", ":2: empty winner");
  error("empty_count.csv", "winner,loser,count\na,b,\n", ":2: empty count");
  error("word_count.csv", "winner,loser,count\na,b,1\nb,a,many\n", ":3: count \"many\" is not a number");
  error("partial_count.csv", "winner,loser,count\na,b,2x\n", ":2: count \"2x\" is not a number");
  error("negative_count.csv", "winner,loser,count\na,b,-2\n", ":2: count -2 is negative; expected a number >= 0");
  error("infinite_count.csv", "winner,loser,count\na,b,inf\n", ":2: count \"inf\" is not a finite number");
  error("self.csv", "winner,loser\na,b\nb,a\n\"a\",a\n", ":4: item \"a\" is compared with itself");
  error("open_quote.csv", "winner,loser\n\"a,b\nb,a\n", ":2: a quoted field is never closed");
  error("after_quote.csv", "winner,loser\n\"a\"x,b\n", ":2: unexpected text after a closing quote");
}

TEST(BtFitCli, DataWithoutAnOptimumNamesTheItemsByTheirStrings) {
  auto error = [](const std::string& name, const std::string& text, const std::string& message) {
    const std::string path = WritePairs(name, text);
    SCOPED_TRACE(name);
    ExpectOneErrorLine(RunCli("bt-fit --pairs " + path), path + ": no maximum-likelihood Bradley-Terry scores exist: " +
                                                             message + " (a ridge penalty l2 > 0 makes the fit exist)");
  };
  error("disconnected.csv", "winner,loser\na,b\nb,a\nc,d\nd,c\n",
        "the comparisons fall into 2 groups of items never compared with each other: items \"a\" (line 2), \"b\" "
        "(line 2); items \"c\" (line 4), \"d\" (line 4)");
  error("only_wins.csv", "winner,loser\na,b\nb,a\nboss,a\n",
        "item \"boss\" (line 4) only ever wins; items \"a\" (line 2), \"b\" (line 2) only ever lose to the other items, "
        "so their scores would grow without bound");
  error("only_loses.csv", "winner,loser\na,b\nb,a\nb,zed\n",
        "items \"a\" (line 2), \"b\" (line 2) only ever win against the other items; item \"zed\" (line 4) only ever "
        "loses, so their scores would grow without bound");
}

TEST(BtFitCli, BadOptionsAreNamed) {
  const std::string path = WritePairs("options.csv", kTwoItems);
  ExpectOneErrorLine(RunCli("bt-fit --pairs " + path + " --reference zz"),
                     "--reference \"zz\": no such item in " + path + " (2 items: \"x\", \"y\")");
  ExpectOneErrorLine(RunCli("bt-fit --pairs " + path + " --l2=-1"), "--l2 -1: expected a finite number >= 0");
  ExpectOneErrorLine(RunCli("bt-fit --pairs /nonexistent/pairs.csv"), "/nonexistent/pairs.csv: cannot open");
}

}  // namespace
}  // namespace prefmarl

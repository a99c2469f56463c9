// The CLI's foundation commands, and its behaviour on bad input: one readable line on stderr,
// a non-zero exit code, never an uncaught exception or a crash.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "support/process.hpp"

namespace prefmarl {
namespace {

using testing::RunCli;

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = std::string(PREFMARL_BINARY_DIR) + "/tests/cli/" + name;
  std::ofstream(path) << text;
  return path;
}

void ExpectOneErrorLine(const testing::CommandResult& r, const std::string& part) {
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("prefmarl: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(part), std::string::npos) << "'" << part << "' not in: " << r.output;
  EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(Cli, PrintsVersion) {
  const auto r = RunCli("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("prefmarl 0."), std::string::npos) << r.output;
}

TEST(Cli, PluginsListsEveryInterfaceWithLibraries) {
  const auto r = RunCli("plugins");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("policy:\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\n  random - Uniformly random action"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[<built-in>]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("plugin folders searched:"), std::string::npos) << r.output;
}

TEST(Cli, PluginsJsonIsMachineReadable) {
  const auto r = RunCli("plugins --json 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto json = nlohmann::json::parse(r.output);
  bool found = false;
  for (const auto& c : json.at("components")) found = found || (c.at("name") == "random" && c.at("interface") == "policy");
  EXPECT_TRUE(found) << r.output;
  EXPECT_TRUE(json.at("folders").is_array());
}

TEST(Cli, DescribeUnknownComponentListsAlternativesAndFolders) {
  const auto r = RunCli("describe policy no_such_policy");
  ExpectOneErrorLine(r, "unknown policy 'no_such_policy'. Available policy components: ");
  EXPECT_NE(r.output.find("random"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Plugin folders searched: "), std::string::npos) << r.output;
}

TEST(Cli, BadYamlNamesFileAndLine) {
  const std::string path = WriteTemp("bad.yaml", "a: 1\nb: [1, 2\nc: 3\n");
  ExpectOneErrorLine(RunCli("describe policy random --params " + path), path + ":");
}

TEST(Cli, ARepeatedKeyIsRefusedWithBothLines) {
  const std::string path = WriteTemp("repeated.yaml", "name: a\nalgorithm:\n  params:\n    epochs: 4\n    epochs: 8\n");
  ExpectOneErrorLine(RunCli("train --config " + path),
                     path + ":5:5: key 'epochs' appears twice in one mapping (first on line 4)");
}

TEST(Cli, AValueFromTheCommandLineIsNotGivenAFileLine) {
  const auto r = RunCli("describe environment usv_pursuit --set pursuer_speed_kn=-3");
  ExpectOneErrorLine(r, "parameter 'pursuer_speed_kn' must be > 0, got -3");
  EXPECT_EQ(r.output.find("(line"), std::string::npos) << r.output;
}

TEST(Cli, MissingParameterFileIsNamed) {
  ExpectOneErrorLine(RunCli("describe policy random --params /nonexistent/p.yaml"),
                     "/nonexistent/p.yaml: cannot open the file");
}

TEST(Cli, UnknownParameterNamesTheValidOnes) {
  const std::string path = WriteTemp("unknown.yaml", "speed: 3\n");
  ExpectOneErrorLine(RunCli("describe policy random --params " + path), "unknown parameter 'speed'");
}

TEST(Cli, MalformedOverrideIsNamed) {
  ExpectOneErrorLine(RunCli("describe policy random --set novalue"), "--set 'novalue': expected key=value");
}

TEST(Cli, UnknownCommandIsNamedWithTheCommands) {
  ExpectOneErrorLine(RunCli("no-such-command"), "unknown command 'no-such-command'; commands: ");
  EXPECT_NE(RunCli("no-such-command").output.find("plugins"), std::string::npos);
}

TEST(Cli, BadLogLevelIsRefused) {
  ExpectOneErrorLine(RunCli("--log-level loud plugins"), "unknown log level 'loud'");
}

}  // namespace
}  // namespace prefmarl

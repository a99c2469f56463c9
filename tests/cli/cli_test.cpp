// The CLI's foundation commands, and its behaviour on bad input: one readable line on stderr,
// a non-zero exit code, never an uncaught exception or a crash.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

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

// The exit status of a usage error (main.cpp), documented in --help.
constexpr int kUsageError = 64;

void ExpectOneErrorLine(const testing::CommandResult& r, const std::string& part, int exit_code = 1) {
  EXPECT_EQ(r.exit_code, exit_code) << r.output;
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

// An environment's parameters pass through CreateEnvironment (environment.hpp), which adds the
// batch to them: where each came from is still named.
TEST(Cli, AnEnvironmentParameterIsNamedWhereItCameFrom) {
  const std::string out = std::string(PREFMARL_BINARY_DIR) + "/tests/cli/never_written.h5";
  const auto from_set = RunCli("rollout --policy random --episodes 1 --seed 1 --out " + out + " --set max_steps=abc");
  ExpectOneErrorLine(from_set, "parameter 'max_steps' expects int, got abc (--set 'max_steps=abc')");
  const std::string path = WriteTemp("env_params.yaml", "max_steps: 50\n\nnope: 3\n");
  ExpectOneErrorLine(RunCli("rollout --policy random --episodes 1 --seed 1 --out " + out + " --env-config " + path),
                     "unknown parameter 'nope' (line 3)");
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
  ExpectOneErrorLine(RunCli("describe policy random --set novalue"), "--set: 'novalue': expected key=value", kUsageError);
}

// A --set without '=' is a flag value that does not parse: a usage error, in every command that
// takes --set (found from the commands' --help, so that a new one is covered too).
TEST(Cli, AMalformedOverrideIsAUsageErrorInEveryCommand) {
  const std::string help = RunCli("--help").output;
  std::vector<std::string> commands;
  for (std::size_t at = help.find("Subcommands:"); at != std::string::npos;) {
    const std::size_t start = help.find_first_not_of(' ', help.find('\n', at) + 1);
    if (start == std::string::npos || help[start] == '\n' || help.compare(start, 5, "Exit ") == 0) break;
    commands.push_back(help.substr(start, help.find(' ', start) - start));
    at = start;
  }
  ASSERT_GT(commands.size(), 10u) << help;
  int with_set = 0;
  for (const auto& command : commands) {
    const std::string command_help = RunCli(command + " --help").output;
    for (const std::string flag : {"--set", "--env-set"}) {
      if (command_help.find("  " + flag + " ") == std::string::npos) continue;
      SCOPED_TRACE(command + " " + flag);
      ++with_set;
      ExpectOneErrorLine(RunCli(command + " " + flag + " seed"),
                         flag + ": 'seed': expected key=value (give 'seed' a value: seed=<value>)", kUsageError);
      ExpectOneErrorLine(RunCli(command + " " + flag + " a..b=1"), flag + ": 'a..b=1': empty key in 'a..b'", kUsageError);
    }
  }
  EXPECT_GE(with_set, 11) << help;
}

TEST(Cli, AMissingConfigKeyNamesItsNearMiss) {
  const std::string path = WriteTemp("near_miss.yaml", "name: a\nseed: 1\nruns_dir: runs\ntotal_env_step: 100\n");
  ExpectOneErrorLine(RunCli("train --config " + path),
                     path + ": missing 'total_env_steps' (did you mean 'total_env_step' at line 4?)");
  const std::string no_path = WriteTemp("no_near_miss.yaml", "name: a\nseed: 1\n");
  ExpectOneErrorLine(RunCli("train --config " + no_path + " --set total_env_step=100"),
                     no_path + ": missing 'total_env_steps' (did you mean 'total_env_step' in --set 'total_env_step=100'?)");
  const std::string section = WriteTemp("section.yaml", "name: a\nseed: 1\ntotal_env_steps: 100\nenviroment: usv_pursuit\n");
  ExpectOneErrorLine(RunCli("train --config " + section),
                     section + ": unknown key 'enviroment' (line 4; did you mean 'environment'?); valid keys: name, "
                               "runs_dir, seed, total_env_steps, checkpoint_interval, keep_checkpoints, log_level, "
                               "environment, algorithm, evaluation");
}

TEST(Cli, UnknownCommandIsNamedWithTheCommands) {
  ExpectOneErrorLine(RunCli("no-such-command"), "unknown command 'no-such-command'; commands: ", kUsageError);
  EXPECT_NE(RunCli("no-such-command").output.find("plugins"), std::string::npos);
}

TEST(Cli, BadLogLevelIsRefused) {
  ExpectOneErrorLine(RunCli("--log-level loud plugins"), "unknown log level 'loud'");
}

TEST(Cli, EveryUsageErrorHasOneExitStatusDocumentedInHelp) {
  ExpectOneErrorLine(RunCli("rollout --policy heuristic --episodes 2 --seed 1 --out x.h5 --no-such-flag"),
                     "--no-such-flag", kUsageError);
  ExpectOneErrorLine(RunCli("rollout --policy heuristic --episodes two --seed 1 --out x.h5"), "--episodes",
                     kUsageError);
  const auto help = RunCli("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("Exit status: 0 done; 64 usage error"), std::string::npos) << help.output;
  EXPECT_NE(RunCli("label --help").output.find("64 usage error"), std::string::npos);
}

TEST(Cli, AllMissingFlagsAreNamedAtOnce) {
  ExpectOneErrorLine(RunCli("rollout --episodes 2"), "prefmarl rollout: missing --policy, --seed, --out", kUsageError);
}

TEST(Cli, ASeedOutsideZeroToTwoToTheSixtyFourIsRefusedNotWrapped) {
  for (const std::string seed : {"-1", "18446744073709551616", "1e3", "0x10"}) {
    ExpectOneErrorLine(RunCli("rollout --policy heuristic --episodes 1 --seed " + seed + " --out x.h5"),
                       "'" + seed + "' is not a seed; expected a whole number from 0 to 18446744073709551615",
                       kUsageError);
  }
}

TEST(Cli, APluginPathThatIsNotAFolderIsWarnedAbout) {
  const std::string file = WriteTemp("not_a_folder", "x");
  const auto r = testing::RunCommand("PREFMARL_PLUGIN_PATH=/nonexistent/plugins:" + file + " " + PREFMARL_CLI +
                                     " plugins");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("PREFMARL_PLUGIN_PATH names '/nonexistent/plugins', which is not there"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("PREFMARL_PLUGIN_PATH names '" + file + "', which is a file, not a folder"),
            std::string::npos)
      << r.output;
}

TEST(Cli, AnOverrideWithoutAValueSaysWhichKeyLacksOne) {
  ExpectOneErrorLine(RunCli("describe policy random --set seed"),
                     "--set: 'seed': expected key=value (give 'seed' a value: seed=<value>)", kUsageError);
}

TEST(Cli, PlotOfABinaryFileSaysSoWithoutPrintingItsBytes) {
  const std::string binary = WriteTemp("binary.csv", std::string("\x89HDF\r\n\x1a\n\0\0\x01", 11));
  const auto r = RunCli("plot --csv " + binary + " --y success_rate --out " + WriteTemp("never.svg", ""));
  ExpectOneErrorLine(r, binary + ": not a CSV text file (it holds binary data)");
  EXPECT_EQ(r.output.find("HDF"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace prefmarl

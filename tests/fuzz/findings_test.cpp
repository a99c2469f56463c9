// What the fuzz targets found, each input also kept in its target's corpus (tests/fuzz/corpus):
// the behaviour each module now has for it.
#include <gtest/gtest.h>

#include <fstream>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/params.hpp"
#include "support/process.hpp"

namespace prefmarl {
namespace {

// corpus/config/scalar_config_with_set.yaml: a config that is one value, with a --set override,
// escaped yaml-cpp's "operator[] call on a scalar" (the CLI: "internal error", exit 2); a list
// became a mapping of its indices ("unknown parameter '0'").
TEST(FuzzFindings, OverridesOfAConfigThatIsNotAMappingAreRefused) {
  for (const auto& [text, kind] : {std::pair{"5", "single value"}, std::pair{"[1, 2]", "list"}}) {
    YAML::Node config = ParseYamlText(text, "config.yaml");
    try {
      ApplyOverrides(config, {"seed=3"});
      ADD_FAILURE() << "accepted an override of " << text;
    } catch (const ConfigError& e) {
      EXPECT_EQ(std::string(e.what()), std::string("--set 'seed=3': the config it overrides is a ") + kind +
                                           ", not a mapping of keys to values");
    }
  }
  const std::string params = testing::ProcessTempDir("fuzz_findings") + "/scalar.yaml";
  std::ofstream(params) << "5\n";
  const auto r = testing::RunCli("describe environment usv_pursuit --params " + params + " --set max_steps=3");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output,
            "prefmarl: error: --set 'max_steps=3': the config it overrides is a single value, not a mapping of keys to values\n");
}

// corpus/config/scalar_config.yaml: choosing a component in a config that is one value escaped
// yaml-cpp's "operator[] call on a scalar".
TEST(FuzzFindings, AComponentChoiceInAConfigThatIsNotAMappingIsRefused) {
  try {
    ReadComponentChoice(ParseYamlText("5", "config.yaml"), "component", "config.yaml");
    ADD_FAILURE() << "accepted a config that is one value";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "config.yaml: expected a mapping of key: value");
  }
}

// corpus/config/mapping_as_key.yaml: a key that is a mapping or a list (YAML's "? key" form)
// escaped yaml-cpp's "bad conversion" from every reader of keys (the CLI: "internal error", exit 2).
TEST(FuzzFindings, AKeyThatIsAListOrAMappingIsRefusedNamingItsLine) {
  for (const auto& [text, expected] : {std::pair{"? [a, b]\n: 1\n", "config.yaml:1:3: a key must be a name, not a list"},
                                       std::pair{"seed: 1\nparams:\n  ? {a: 1}\n  : 2\n",
                                                 "config.yaml:3:5: a key must be a name, not a mapping"}}) {
    try {
      ParseYamlText(text, "config.yaml");
      ADD_FAILURE() << "accepted " << text;
    } catch (const ConfigError& e) {
      EXPECT_EQ(std::string(e.what()), expected);
    }
  }
  const std::string params = testing::ProcessTempDir("fuzz_findings") + "/list_key.yaml";
  std::ofstream(params) << "? [a, b]\n: 1\n";
  const auto r = testing::RunCli("describe environment usv_pursuit --params " + params);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output, "prefmarl: error: " + params + ":1:3: a key must be a name, not a list\n");
}

// What `parse` (ParseLabelLine or ParseTeamLabelLine) throws for `line`, or "accepted".
template <typename Parse>
std::string Refusal(Parse parse, const std::string& line) {
  try {
    parse(line, "labels.jsonl:1");
  } catch (const FileError& e) {
    return e.what();
  }
  return "accepted";
}

// corpus/label_records/number_overflow.jsonl: a number too large for a double ("x":1e400) escaped
// nlohmann's out_of_range instead of the file's refusal (import-labels: "internal error", exit 2).
TEST(FuzzFindings, ALabelLineWithANumberTooLargeIsRefusedNamingTheLine) {
  const std::string overflow = "not valid JSON ([json.exception.out_of_range.406] number overflow parsing '1e400')";
  EXPECT_EQ(Refusal(ParseLabelLine, R"({"schema":1,"episode":3,"criterion":"in_circle","source":"import","agents":)"
                                    R"([{"agent":0,"verdict":"good","evidence":[{"kind":"crossing","x":1e400}]}]})"),
            "labels.jsonl:1: " + overflow);
  EXPECT_EQ(Refusal(ParseTeamLabelLine,
                    R"({"schema":1,"criterion":"in_circle","source":"import","better":1e400,"worse":0})"),
            "labels.jsonl:1: " + overflow);

  const std::string corpus = PREFMARL_FUZZ_CORPUS;
  const std::string labels = corpus + "/label_records/number_overflow.jsonl";
  const std::string out = testing::ProcessTempDir("fuzz_findings") + "/imported.jsonl";
  const auto r = testing::RunCli("import-labels --episodes " + corpus + "/episode_file/two_episodes.h5 --in " + labels +
                                 " --criterion in_circle --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output, "prefmarl: error: " + labels + ":1: " + overflow + "\n");
}

// An episode file whose /index dataset claims terabytes in its header (a changed dimension) was
// an allocation of that size, std::bad_alloc, "internal error"; it is refused naming the dataset.
TEST(FuzzFindings, AnEpisodeFileWhoseDimensionsClaimTerabytesIsRefusedNamingTheDataset) {
  const std::string corpus = PREFMARL_FUZZ_CORPUS;
  for (const std::string name : {"index_dims_too_large_1.h5", "index_dims_too_large_2.h5"}) {
    const std::string file = corpus + "/episode_file/" + name;
    const auto r = testing::RunCli("evaluate --episodes " + file + " --evaluator in_circle");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("prefmarl: error: " + file + ":/index/"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("stored bytes can hold (corrupt file?)"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace prefmarl

// What the fuzz targets found, each input also kept in its target's corpus (tests/fuzz/corpus):
// the behaviour each module now has for it.
#include <gtest/gtest.h>

#include <fstream>

#include "prefmarl/config.hpp"
#include "prefmarl/error.hpp"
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
  EXPECT_EQ(r.output, "prefmarl: error: --set 'max_steps=3': the config it overrides is a single value, not a mapping of "
                      "keys to values\n");
}

}  // namespace
}  // namespace prefmarl

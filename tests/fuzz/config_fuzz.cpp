// Experiment configs (config.hpp) and a component's parameters (params.hpp): the input's lines
// starting with "--set " are overrides, the other lines a YAML config whose `component` key
// chooses a component as `prefmarl describe --params FILE --set ...` and every stage resolve one.
// Its parameters are resolved against specs of every type and constraint; the resolved values,
// printed and parsed again, must resolve to the same values (a run saves them and resumes from
// them).
#include <sstream>
#include <vector>

#include "fuzz_target.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl::fuzz {
namespace {

const ParamSpecs& Specs() {
  static const ParamSpecs specs = {
      ParamSpec::Bool("enabled", false, "a switch"),
      ParamSpec::Int("steps", 10, "a count").Min(1),
      ParamSpec::Int("offset", -3, "any whole number"),
      ParamSpec::Double("rate", 0.5, "a fraction").Range(0.0, 1.0),
      ParamSpec::Double("scale", 1.0, "a positive number").Positive(),
      ParamSpec::String("mode", "fast", "one of two").Choices({"fast", "slow"}),
      ParamSpec::String("name", "run", "any string"),
      ParamSpec::DoubleList("weights", {1.0, 2.0}, "two numbers").Size(2),
      ParamSpec::IntList("sizes", {4, 8}, "sizes").NonNegative(),
      ParamSpec::StringList("tags", {}, "tags").Choices({"a", "b", "c"}),
  };
  return specs;
}

}  // namespace
}  // namespace prefmarl::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace prefmarl;
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  std::string line, yaml;
  std::vector<std::string> overrides;
  while (std::getline(lines, line)) {
    if (line.rfind("--set ", 0) == 0) {
      overrides.push_back(line.substr(6));
    } else {
      yaml += line + "\n";
    }
  }
  std::string resolved;
  try {
    YAML::Node config = ParseYamlText(yaml, "fuzz.yaml");
    ApplyOverrides(config, overrides);
    const ComponentChoice choice = ReadComponentChoice(config, "component", "fuzz.yaml");
    resolved = Params::Resolve(fuzz::Specs(), choice.params, "component '" + choice.name + "'").ToYamlString();
  } catch (const Error&) {
    return 0;
  }
  const Params again = Params::Resolve(fuzz::Specs(), ParseYamlText(resolved, "resolved"), "resolved");
  fuzz::Require(again.ToYamlString() == resolved, "resolved parameters printed and parsed again resolve the same");
  return 0;
}

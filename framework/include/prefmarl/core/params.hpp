// Declared parameters of a component, and their resolved values.
//
// A component declares each parameter once (name, type, default, one-line doc, optional range).
// Creating the component from a YAML mapping fills the defaults, rejects unknown keys (naming the
// valid ones), wrong types (naming the key, the expected type and the value found) and values out
// of range. The resolved Params are what the component reads, what a run saves with its config,
// and what `prefmarl describe` prints.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace prefmarl {

enum class ParamType { kBool, kInt, kDouble, kString, kDoubleList, kIntList, kStringList };

// "bool", "int", "double", "string", "list<double>", "list<int>", "list<string>".
const char* ToString(ParamType type);

// One declared parameter. Build with the fluent helpers:
//   ParamSpec::Double("attack_range", 150.0, "m; agents damage others within this distance")
//       .Positive();
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kDouble;
  YAML::Node default_value;  // a scalar or a sequence matching `type`
  std::string doc;
  // Inclusive bounds for numbers (every element of a list); `min_exclusive` makes the lower
  // bound strict (so Positive() is "> 0"). Int parameters are at most 2^31 - 1 unless Max() says
  // less, since components store them in int.
  std::optional<double> min, max;
  bool min_exclusive = false;
  // For strings: the allowed values (empty = any string).
  std::vector<std::string> choices;
  // For lists: required length (0 = any non-empty length).
  std::size_t list_size = 0;
  // For a parameter added after files holding the component were written, what those files were
  // made with when it is not the default (so that they keep loading and behave as they did):
  // StoredParams (checkpoint.hpp) gives it to a component rebuilt from a file without the key.
  std::optional<YAML::Node> in_older_files;

  static ParamSpec Bool(std::string name, bool value, std::string doc);
  static ParamSpec Int(std::string name, int64_t value, std::string doc);
  static ParamSpec Double(std::string name, double value, std::string doc);
  static ParamSpec String(std::string name, std::string value, std::string doc);
  static ParamSpec DoubleList(std::string name, std::vector<double> value, std::string doc);
  static ParamSpec IntList(std::string name, std::vector<int64_t> value, std::string doc);
  // A list of strings; may be empty. Choices() applies to every element.
  static ParamSpec StringList(std::string name, std::vector<std::string> value, std::string doc);

  ParamSpec& Min(double bound);
  ParamSpec& Max(double bound);
  ParamSpec& Range(double lo, double hi);
  ParamSpec& Positive();  // > 0
  ParamSpec& NonNegative();  // >= 0
  ParamSpec& Choices(std::vector<std::string> values);
  ParamSpec& Size(std::size_t n);
  ParamSpec& InOlderFiles(YAML::Node value);

  // The range/choice constraint as text ("> 0", "in [0, 1]", "one of a, b"), empty when none.
  std::string ConstraintText() const;
};

using ParamSpecs = std::vector<ParamSpec>;

// Resolved parameter values: every declared key is present with a value of its declared type.
class Params {
 public:
  Params() = default;

  // Validates `given` (a YAML mapping or null) against `specs`; `context` names the owner in
  // messages, e.g. "environment 'my_game'". Throws ConfigError on the first problem.
  static Params Resolve(const ParamSpecs& specs, const YAML::Node& given, const std::string& context);

  bool GetBool(const std::string& key) const;
  int64_t GetInt(const std::string& key) const;
  double GetDouble(const std::string& key) const;
  std::string GetString(const std::string& key) const;
  std::vector<double> GetDoubles(const std::string& key) const;
  std::vector<int64_t> GetInts(const std::string& key) const;
  std::vector<std::string> GetStrings(const std::string& key) const;
  bool Has(const std::string& key) const;

  // The resolved values as a YAML mapping in declaration order (what a run saves).
  const YAML::Node& Yaml() const { return values_; }
  // One `key: value` line per parameter, in declaration order.
  std::string ToYamlString() const;

 private:
  const YAML::Node Lookup(const std::string& key) const;
  YAML::Node values_ = YAML::Node(YAML::NodeType::Map);
  std::string context_;
};

}  // namespace prefmarl

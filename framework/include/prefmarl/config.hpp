// Experiment configuration files (YAML) and command-line overrides.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace prefmarl {

// Loads a YAML file; ConfigError names the file, line and column on a syntax error, or says the
// file cannot be opened.
YAML::Node LoadYamlFile(const std::string& path);

// Parses YAML text; `what` names its origin in errors ("--set seed=3").
YAML::Node ParseYamlText(const std::string& text, const std::string& what);

// Applies overrides of the form "a.b.c=value" (value parsed as YAML) to `config` in order.
// ConfigError names the override that is malformed.
void ApplyOverrides(YAML::Node& config, const std::vector<std::string>& overrides);

// Writes `node` to `path` atomically (temporary file, then rename).
void SaveYamlFile(const YAML::Node& node, const std::string& path);

// Writes `text` to `path` atomically: a temporary file beside it, synced, then renamed
// (temporary_file.hpp), so a reader never sees a half-written file and a failure leaves any old
// file intact. Throws FileError.
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace prefmarl

namespace prefmarl {

// A component chosen in an experiment config, written `key: {name: NAME, params: {...}}` or just
// `key: NAME`.
struct ComponentChoice {
  std::string name;
  YAML::Node params;  // a mapping (empty when not given)
};

// Reads `config[key]` as a ComponentChoice; ConfigError names `where` (the file) and the key.
ComponentChoice ReadComponentChoice(const YAML::Node& config, const std::string& key, const std::string& where);

// Refuses keys of the mapping `config` that are not in `allowed`, naming them and the valid ones.
void CheckKeys(const YAML::Node& config, const std::vector<std::string>& allowed, const std::string& where);

}  // namespace prefmarl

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
// ConfigError names the override that is malformed. Origin() of a key or value an override put
// in `config` names that override.
void ApplyOverrides(YAML::Node& config, const std::vector<std::string>& overrides);

// What is wrong with the text of an override "a.b.c=value": no '=', an empty key or part of a
// key, a value that is not YAML; "" when nothing is. (The problem ApplyOverrides refuses it for,
// and what the CLI checks each --set for while it reads its flags.)
std::string OverrideProblem(const std::string& item);

// Where a node of a config came from, for messages: "line 4" (of the file it was read from),
// "--set 'a.b=1'" (the override that gave it), or "" (made in code).
std::string Origin(const YAML::Node& node);
// Origin() as a note for a message, " (line 4)" or " (--set 'a.b=1')"; "" when unknown.
std::string OriginNote(const YAML::Node& node);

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

// Refuses keys of the mapping `config` that are not in `allowed`, naming them, where they came
// from, the valid key nearest to them and the valid ones.
void CheckKeys(const YAML::Node& config, const std::vector<std::string>& allowed, const std::string& where);

// The one of `candidates` nearest to `name` by edit distance (a letter added, dropped, changed or
// two swapped), when it is near enough to be a typo of it; "" when none is.
std::string NearestName(const std::string& name, const std::vector<std::string>& candidates);

// " (line 4; did you mean 'seed'?)" for an unknown key of a mapping, from the entry's Origin()
// (the key's, else its value's) and the name of `valid` nearest to it; "" when neither is known.
std::string UnknownKeyDetail(const YAML::Node& key, const YAML::Node& value, const std::vector<std::string>& valid);

}  // namespace prefmarl

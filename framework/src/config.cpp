#include "prefmarl/config.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <unistd.h>

#include "prefmarl/error.hpp"
#include "prefmarl/temporary_file.hpp"

namespace prefmarl {

namespace {

// yaml-cpp keeps every entry of a mapping that repeats a key but looks up only the first, so a
// repeated key would silently lose its second value. A key that is itself a list or a mapping
// (YAML's "? key" form) names nothing, and every reader of a config takes keys as strings.
void RejectRepeatedKeys(const YAML::Node& node, const std::string& path) {
  if (node.IsMap()) {
    std::map<std::string, int> first_line;
    for (const auto& entry : node) {
      if (entry.first.IsMap() || entry.first.IsSequence()) {
        throw ConfigError(path + ":" + std::to_string(entry.first.Mark().line + 1) + ":" +
                          std::to_string(entry.first.Mark().column + 1) + ": a key must be a name, not a " +
                          (entry.first.IsMap() ? "mapping" : "list"));
      }
      if (entry.first.IsScalar()) {
        const int line = entry.first.Mark().line + 1;
        const auto [at, inserted] = first_line.emplace(entry.first.Scalar(), line);
        if (!inserted) {
          throw ConfigError(path + ":" + std::to_string(line) + ":" + std::to_string(entry.first.Mark().column + 1) +
                            ": key '" + entry.first.Scalar() + "' appears twice in one mapping (first on line " +
                            std::to_string(at->second) + ")");
        }
      }
      RejectRepeatedKeys(entry.second, path);
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) RejectRepeatedKeys(item, path);
  }
}

// A copy of `node` built in code, so it carries no line: parameter errors then do not point at
// "line 1" of a config file for a value that came from the command line.
YAML::Node WithoutPositions(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return YAML::Node(node.Scalar());
    case YAML::NodeType::Sequence: {
      YAML::Node copy(YAML::NodeType::Sequence);
      for (const auto& item : node) copy.push_back(WithoutPositions(item));
      return copy;
    }
    case YAML::NodeType::Map: {
      YAML::Node copy(YAML::NodeType::Map);
      for (const auto& entry : node) copy[entry.first.Scalar()] = WithoutPositions(entry.second);
      return copy;
    }
    default:
      return YAML::Node(node.Type());
  }
}

}  // namespace

YAML::Node LoadYamlFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path + ": is a folder, expected a YAML file");
  try {
    YAML::Node node = YAML::LoadFile(path);
    RejectRepeatedKeys(node, path);
    return node;
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open the file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                      ": not valid YAML: " + e.msg);
  }
}

YAML::Node ParseYamlText(const std::string& text, const std::string& what) {
  YAML::Node node;
  try {
    node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(what + ": not valid YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                      std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  RejectRepeatedKeys(node, what);
  return node;
}

void ApplyOverrides(YAML::Node& config, const std::vector<std::string>& overrides) {
  for (const auto& item : overrides) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError("--set '" + item + "': expected key=value" +
                        (eq == std::string::npos ? " (give '" + item + "' a value: " + item + "=<value>)" : " (the key is empty)"));
    }
    const std::string path = item.substr(0, eq);
    const YAML::Node value = WithoutPositions(ParseYamlText(item.substr(eq + 1), "--set '" + item + "'"));
    // Walk a.b.c, creating maps as needed. yaml-cpp nodes are references, so reassigning the
    // cursor moves down without copying.
    std::vector<std::string> keys;
    std::size_t start = 0;
    while (true) {
      const auto dot = path.find('.', start);
      keys.push_back(path.substr(start, dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    if (!config.IsDefined() || config.IsNull()) config = YAML::Node(YAML::NodeType::Map);
    // yaml-cpp throws on a key of a scalar and turns a sequence into a mapping of its indices.
    if (!config.IsMap()) {
      throw ConfigError("--set '" + item + "': the config it overrides is a " +
                        (config.IsSequence() ? "list" : "single value") + ", not a mapping of keys to values");
    }
    YAML::Node cursor = config;
    for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
      if (keys[i].empty()) throw ConfigError("--set '" + item + "': empty key in '" + path + "'");
      YAML::Node child = cursor[keys[i]];
      if (!child.IsDefined() || child.IsNull()) {
        cursor[keys[i]] = YAML::Node(YAML::NodeType::Map);
        child = cursor[keys[i]];
      } else if (!child.IsMap()) {
        throw ConfigError("--set '" + item + "': '" + keys[i] + "' is not a mapping");
      }
      cursor.reset(child);
    }
    if (keys.back().empty()) throw ConfigError("--set '" + item + "': empty key in '" + path + "'");
    cursor[keys.back()] = value;
  }
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  // The pid keeps two processes writing one path from sharing a temporary.
  TemporaryFile file(path, ".tmp." + std::to_string(::getpid()));
  {
    std::ofstream out(file.Temporary(), std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(path + ": cannot write (cannot create " + file.Temporary() + ")");
    out << text;
    out.close();
    if (!out) throw FileError(path + ": write failed");
  }
  file.Commit();
}

void SaveYamlFile(const YAML::Node& node, const std::string& path) {
  YAML::Emitter out;
  out << node;
  WriteFileAtomically(path, std::string(out.c_str()) + "\n");
}

}  // namespace prefmarl

namespace prefmarl {

ComponentChoice ReadComponentChoice(const YAML::Node& config, const std::string& key, const std::string& where) {
  // yaml-cpp throws on a key of a scalar.
  if (!config.IsMap()) throw ConfigError(where + ": expected a mapping of key: value");
  const YAML::Node node = config[key];
  if (!node.IsDefined() || node.IsNull()) throw ConfigError(where + ": missing '" + key + "'");
  ComponentChoice choice;
  if (node.IsScalar()) {
    choice.name = node.Scalar();
    choice.params = YAML::Node(YAML::NodeType::Map);
    return choice;
  }
  if (!node.IsMap() || !node["name"].IsDefined() || !node["name"].IsScalar()) {
    throw ConfigError(where + ": '" + key + "' must be a component name or {name: ..., params: {...}}");
  }
  CheckKeys(node, {"name", "params"}, where + ": '" + key + "'");
  choice.name = node["name"].Scalar();
  choice.params = node["params"].IsDefined() ? node["params"] : YAML::Node(YAML::NodeType::Map);
  return choice;
}

void CheckKeys(const YAML::Node& config, const std::vector<std::string>& allowed, const std::string& where) {
  if (!config.IsMap()) throw ConfigError(where + ": expected a mapping of key: value");
  for (const auto& item : config) {
    const std::string key = item.first.as<std::string>();
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == key;
    if (!ok) {
      std::string valid;
      for (const auto& a : allowed) valid += (valid.empty() ? "" : ", ") + a;
      throw ConfigError(where + ": unknown key '" + key + "' (line " + std::to_string(item.first.Mark().line + 1) +
                        "); valid keys: " + valid);
    }
  }
}

}  // namespace prefmarl

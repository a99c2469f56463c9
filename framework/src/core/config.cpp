#include "prefmarl/core/config.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <fcntl.h>
#include <unistd.h>
#include <utility>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/temporary_file.hpp"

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

// yaml-cpp's complaint about a text as one phrase.
std::string YamlSyntaxProblem(const YAML::Exception& e) {
  return "not valid YAML at line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1) +
         ": " + e.msg;
}

// The keys of an override's "a.b.c" (an empty one where two dots meet).
std::vector<std::string> KeyPath(const std::string& path) {
  std::vector<std::string> keys;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    keys.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) return keys;
    start = dot + 1;
  }
}

// The nodes overrides made, each with its override, for Origin(): yaml-cpp gives a node a
// position only when it parses a file, and has no room for another note. The newest
// kOverrideNodesNoted are kept (each keeps its config alive): a command applies a handful of
// overrides, and the bound keeps a caller that applies them without end (a fuzz driver) from
// growing the list.
constexpr std::size_t kOverrideNodesNoted = 1024;
struct OverrideNodes {
  std::mutex mutex;
  std::deque<std::pair<YAML::Node, std::string>> nodes;
};
OverrideNodes& NotedOverrideNodes() {
  static OverrideNodes noted;
  return noted;
}

void NoteOverrideNodes(const YAML::Node& node, const std::string& item, OverrideNodes& noted) {
  noted.nodes.emplace_back(node, item);
  if (noted.nodes.size() > kOverrideNodesNoted) noted.nodes.pop_front();
  if (node.IsSequence()) {
    for (const auto& element : node) NoteOverrideNodes(element, item, noted);
  } else if (node.IsMap()) {
    for (const auto& entry : node) {
      NoteOverrideNodes(entry.first, item, noted);
      NoteOverrideNodes(entry.second, item, noted);
    }
  }
}

// Notes the entry `key` of the mapping `map` (its key and all of its value) as the override's.
void NoteEntryOf(const YAML::Node& map, const std::string& key, const std::string& item) {
  OverrideNodes& noted = NotedOverrideNodes();
  const std::lock_guard<std::mutex> lock(noted.mutex);
  for (const auto& entry : map) {
    if (entry.first.IsScalar() && entry.first.Scalar() == key) {
      NoteOverrideNodes(entry.first, item, noted);
      NoteOverrideNodes(entry.second, item, noted);
    }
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
    throw ConfigError(what + ": " + YamlSyntaxProblem(e));
  }
  RejectRepeatedKeys(node, what);
  return node;
}

std::string OverrideProblem(const std::string& item) {
  const auto eq = item.find('=');
  if (eq == std::string::npos) return "expected key=value (give '" + item + "' a value: " + item + "=<value>)";
  if (eq == 0) return "expected key=value (the key is empty)";
  const std::string path = item.substr(0, eq);
  for (const auto& key : KeyPath(path)) {
    if (key.empty()) return "empty key in '" + path + "'";
  }
  try {
    YAML::Load(item.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    return YamlSyntaxProblem(e);
  }
  return "";
}

void ApplyOverrides(YAML::Node& config, const std::vector<std::string>& overrides) {
  for (const auto& item : overrides) {
    if (const std::string problem = OverrideProblem(item); !problem.empty()) {
      throw ConfigError("--set '" + item + "': " + problem);
    }
    const auto eq = item.find('=');
    const std::vector<std::string> keys = KeyPath(item.substr(0, eq));
    const YAML::Node value = WithoutPositions(ParseYamlText(item.substr(eq + 1), "--set '" + item + "'"));
    // Walk a.b.c, creating maps as needed. yaml-cpp nodes are references, so reassigning the
    // cursor moves down without copying.
    if (!config.IsDefined() || config.IsNull()) config = YAML::Node(YAML::NodeType::Map);
    // yaml-cpp throws on a key of a scalar and turns a sequence into a mapping of its indices.
    if (!config.IsMap()) {
      throw ConfigError("--set '" + item + "': the config it overrides is a " +
                        (config.IsSequence() ? "list" : "single value") + ", not a mapping of keys to values");
    }
    YAML::Node cursor = config;
    for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
      YAML::Node child = cursor[keys[i]];
      if (!child.IsDefined() || child.IsNull()) {
        cursor[keys[i]] = YAML::Node(YAML::NodeType::Map);
        child = cursor[keys[i]];
        NoteEntryOf(cursor, keys[i], item);
      } else if (!child.IsMap()) {
        throw ConfigError("--set '" + item + "': '" + keys[i] + "' is not a mapping");
      }
      cursor.reset(child);
    }
    cursor[keys.back()] = value;
    NoteEntryOf(cursor, keys.back(), item);
  }
}

std::string Origin(const YAML::Node& node) {
  if (!node.IsDefined()) return "";
  if (node.Mark().line >= 0) return "line " + std::to_string(node.Mark().line + 1);
  OverrideNodes& noted = NotedOverrideNodes();
  const std::lock_guard<std::mutex> lock(noted.mutex);
  for (auto it = noted.nodes.rbegin(); it != noted.nodes.rend(); ++it) {
    if (it->first.is(node)) return "--set '" + it->second + "'";
  }
  return "";
}

std::string OriginNote(const YAML::Node& node) {
  const std::string origin = Origin(node);
  return origin.empty() ? "" : " (" + origin + ")";
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  // The pid keeps two processes writing one path from sharing a temporary.
  TemporaryFile file(path, ".tmp." + std::to_string(::getpid()));
  // Plain system calls, so that a failure names its cause (a full disk, a file size limit).
  const int fd = ::open(file.Temporary().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) {
    throw FileError(path + ": cannot write (cannot create " + file.Temporary() + ": " + std::strerror(errno) + ")");
  }
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t written = ::write(fd, text.data() + done, text.size() - done);
    if (written < 0 && errno == EINTR) continue;
    if (written < 0) {
      const int error = errno;
      ::close(fd);
      throw FileError(path + ": write failed: " + std::strerror(error));
    }
    done += static_cast<std::size_t>(written);
  }
  if (::close(fd) != 0) throw FileError(path + ": write failed: " + std::strerror(errno));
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
      throw ConfigError(where + ": unknown key '" + key + "'" + UnknownKeyDetail(item.first, item.second, allowed) +
                        "; valid keys: " + valid);
    }
  }
}

std::string NearestName(const std::string& name, const std::vector<std::string>& candidates) {
  // Up to a third of the letters may differ, one at least; names under three letters are too
  // short to tell a typo from another name.
  const std::size_t limit = name.size() < 3 ? 0 : std::max<std::size_t>(1, name.size() / 3);
  std::string nearest;
  std::size_t best = limit + 1;
  for (const auto& candidate : candidates) {
    // Optimal string alignment distance: insertions, deletions, substitutions, adjacent swaps.
    const std::size_t n = name.size(), m = candidate.size();
    std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
    for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= n; ++i) {
      for (std::size_t j = 1; j <= m; ++j) {
        const std::size_t change = name[i - 1] == candidate[j - 1] ? 0 : 1;
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + change});
        if (i > 1 && j > 1 && name[i - 1] == candidate[j - 2] && name[i - 2] == candidate[j - 1]) {
          d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
        }
      }
    }
    if (d[n][m] > 0 && d[n][m] < best) {
      best = d[n][m];
      nearest = candidate;
    }
  }
  return nearest;
}

std::string UnknownKeyDetail(const YAML::Node& key, const YAML::Node& value, const std::vector<std::string>& valid) {
  std::string origin = Origin(key);
  if (origin.empty()) origin = Origin(value);
  const std::string nearest = NearestName(key.IsScalar() ? key.Scalar() : "", valid);
  const std::string guess = nearest.empty() ? "" : "did you mean '" + nearest + "'?";
  if (origin.empty() && guess.empty()) return "";
  return " (" + origin + (origin.empty() || guess.empty() ? "" : "; ") + guess + ")";
}

}  // namespace prefmarl

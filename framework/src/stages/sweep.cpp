#include "prefmarl/stages/sweep.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>

#include <fmt/format.h>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/params.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/stages/stage_commands.hpp"
#include "prefmarl/stages/stages.hpp"
#include "prefmarl/stages/train_stage.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

// What a sweep writes in its folder: the sweep file, the stage runner's files, the runs and the
// summaries.
const std::vector<std::string> kSweepNames = {"sweep.yaml", "lock",         "stages",      "claims",
                                              "runs",       "summary.json", "summary.csv", "summary.md"};

// ---- The sweep file ----

// The flags a sweep file may give each command (the command's own flags without "--"; not --out,
// --resume or --json, which the sweep decides), with their types and ranges; the defaults are the
// command's (its flags' struct, stage_commands.hpp).
ParamSpecs FlagSpecs(const std::string& command) {
  if (command == "train") return {ParamSpec::String("config", "", "the experiment config (train_stage.hpp)")};
  if (command == "finetune") {
    return {ParamSpec::String("config", FinetuneFlags{}.config, "the fine-tuning config (finetune.hpp)"),
            ParamSpec::String("policy", "", "the policy to fine-tune (default: the config's finetune.policy)"),
            ParamSpec::String("reward-model", "", "the learned reward (default: the config's finetune.reward_model)"),
            LambdaSpec()};
  }
  return {ParamSpec::String("episodes", "", "episode dataset (HDF5)"),
          ParamSpec::String("labels", "", "label records of one criterion (JSON Lines)"),
          ParamSpec::String("model", "", "reward model component, e.g. gnn_gru"),
          ParamSpec::String("level", "", "agent or team (default: the model's)"),
          ParamSpec::Double("noise", FitRewardFlags{}.noise, "label noise of the training split").Range(0.0, 1.0),
          ParamSpec::Int("seed", static_cast<int64_t>(FitRewardFlags{}.seed),
                         "seed of noise, validation carve-out, batch order and weights")
              .NonNegative()};
}

std::vector<std::string> RequiredFlags(const std::string& command) {
  if (command == "train") return {"config"};
  if (command == "fit-reward") return {"episodes", "labels", "model"};
  return {};
}

std::string Joined(const std::vector<std::string>& items) {
  std::string text;
  for (const auto& item : items) text += (text.empty() ? "" : ", ") + item;
  return text;
}

// A value as YAML text on one line: what `--set key=<text>` reads back as the same value.
std::string YamlText(const YAML::Node& value) {
  if (value.IsScalar()) return value.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << value;
  return out.c_str();
}

// One setting: a flag ("lambda") or a config override ("set.seed", "set.algorithm.params.threads").
struct Setting {
  std::string key;
  YAML::Node value;
};
constexpr std::string_view kSetPrefix = "set.";
bool IsOverride(const std::string& key) { return key.rfind(kSetPrefix, 0) == 0; }

// Replaces the setting with the same key, or appends.
void Put(std::vector<Setting>& settings, const Setting& setting) {
  for (auto& s : settings) {
    if (s.key == setting.key) {
      s.value = setting.value;
      return;
    }
  }
  settings.push_back(setting);
}

// Reads and checks the parts of a sweep file, each error naming the file, the key and the value.
class SweepFile {
 public:
  SweepFile(const YAML::Node& root, std::string where) : root_(root), where_(std::move(where)) {}

  std::string command;
  ParamSpecs specs;
  std::vector<std::string> flag_names;

  void ReadCommand() {
    if (!root_.IsMap()) throw ConfigError(where_ + ": expected a mapping of key: value (command, base, grid, runs)");
    CheckKeys(root_, {"command", "base", "grid", "runs"}, where_);
    const YAML::Node node = root_["command"];
    if (!node.IsDefined() || node.IsNull()) {
      throw ConfigError(where_ + ": missing 'command' (" + Joined(SweepCommands()) + ")");
    }
    const auto& commands = SweepCommands();
    if (!node.IsScalar() || std::find(commands.begin(), commands.end(), node.Scalar()) == commands.end()) {
      throw ConfigError(where_ + ": 'command': '" + YamlText(node) + "'" + OriginNote(node) +
                        " is not a command a sweep runs; expected one of " + Joined(commands));
    }
    command = node.Scalar();
    specs = FlagSpecs(command);
    for (const auto& spec : specs) flag_names.push_back(spec.name);
  }

  // `base` or a `runs` entry: flags and `set`, one value each.
  std::vector<Setting> ReadSettings(const YAML::Node& node, const std::string& what, bool with_name) const {
    std::vector<std::string> allowed = flag_names;
    allowed.push_back("set");
    if (with_name) allowed.push_back("name");
    CheckKeys(node, allowed, where_ + ": '" + what + "'");
    std::vector<Setting> settings;
    YAML::Node flags(YAML::NodeType::Map);
    for (const auto& item : node) {
      const std::string key = item.first.as<std::string>();
      if (key == "name") continue;
      if (key == "set") {
        ReadOverrides(item.second, what + ".set", "", settings);
      } else {
        flags[key] = item.second;
        settings.push_back({key, item.second});
      }
    }
    Params::Resolve(specs, flags, where_ + ": '" + what + "'");  // types and ranges, naming the key and value
    CheckLevel(flags, what);
    return settings;
  }

  // `grid`: flags and `set`, a non-empty list of values each, in the file's order.
  std::vector<std::pair<std::string, std::vector<YAML::Node>>> ReadGrid(const YAML::Node& node) const {
    std::vector<std::string> allowed = flag_names;
    allowed.push_back("set");
    CheckKeys(node, allowed, where_ + ": 'grid'");
    std::vector<std::pair<std::string, std::vector<YAML::Node>>> grid;
    for (const auto& item : node) {
      const std::string key = item.first.as<std::string>();
      if (key == "set") {
        ReadGridOverrides(item.second, "", grid);
        continue;
      }
      const std::vector<YAML::Node> values = ListOf(item.second, "grid." + key);
      for (const auto& value : values) {
        YAML::Node flags(YAML::NodeType::Map);
        flags[key] = value;
        Params::Resolve(specs, flags, where_ + ": 'grid." + key + "'");
        CheckLevel(flags, "grid." + key);
      }
      grid.emplace_back(key, values);
    }
    return grid;
  }

  const YAML::Node& Root() const { return root_; }

 private:
  std::vector<YAML::Node> ListOf(const YAML::Node& node, const std::string& what) const {
    if (!node.IsSequence()) {
      throw ConfigError(where_ + ": '" + what + "' must be a list of values (every combination of the grid's lists is a run), got " +
                        (node.IsMap() ? std::string("a mapping") : "'" + YamlText(node) + "'") + OriginNote(node));
    }
    if (node.size() == 0) {
      throw ConfigError(where_ + ": '" + what + "' is an empty list" + OriginNote(node) +
                        "; give it at least one value, or leave the key out");
    }
    return std::vector<YAML::Node>(node.begin(), node.end());
  }

  void CheckLevel(const YAML::Node& flags, const std::string& what) const {
    const YAML::Node level = flags["level"];
    if (command == "fit-reward" && level.IsDefined() && level.Scalar() != "agent" && level.Scalar() != "team") {
      throw ConfigError(where_ + ": '" + what + "': 'level' must be agent or team, got '" + YamlText(level) + "'" +
                        OriginNote(level));
    }
  }

  // `set` of base or a run: a mapping (nested mappings flattened to dotted keys) or a list of
  // "key=value" strings.
  void ReadOverrides(const YAML::Node& node, const std::string& what, const std::string& prefix,
                     std::vector<Setting>& settings) const {
    if (node.IsSequence() && prefix.empty()) {
      for (const auto& item : node) {
        const std::string text = item.IsScalar() ? item.Scalar() : "";
        const auto eq = text.find('=');
        if (eq == std::string::npos || eq == 0) {
          throw ConfigError(where_ + ": '" + what + "': '" + YamlText(item) + "'" + OriginNote(item) +
                            " is not key=value (or give 'set' as a mapping of key: value)");
        }
        Put(settings, {std::string(kSetPrefix) + text.substr(0, eq),
                       ParseYamlText(text.substr(eq + 1), where_ + ": '" + what + "': '" + text + "'")});
      }
      return;
    }
    if (!node.IsMap()) {
      throw ConfigError(where_ + ": '" + what + "' must be a mapping of config key: value or a list of key=value, got '" +
                        YamlText(node) + "'" + OriginNote(node));
    }
    for (const auto& item : node) {
      const std::string key = prefix + item.first.as<std::string>();
      if (item.second.IsMap() && item.second.size() > 0) {
        ReadOverrides(item.second, what, key + ".", settings);
      } else {
        Put(settings, {std::string(kSetPrefix) + key, item.second});
      }
    }
  }

  void ReadGridOverrides(const YAML::Node& node, const std::string& prefix,
                         std::vector<std::pair<std::string, std::vector<YAML::Node>>>& grid) const {
    if (!node.IsMap()) {
      throw ConfigError(where_ + ": 'grid.set" + (prefix.empty() ? "" : "." + prefix.substr(0, prefix.size() - 1)) +
                        "' must be a mapping of config key: [values], got '" + YamlText(node) + "'" + OriginNote(node));
    }
    for (const auto& item : node) {
      const std::string key = prefix + item.first.as<std::string>();
      if (item.second.IsMap()) {
        ReadGridOverrides(item.second, key + ".", grid);
      } else {
        grid.emplace_back(std::string(kSetPrefix) + key, ListOf(item.second, "grid.set." + key));
      }
    }
  }

  YAML::Node root_;
  std::string where_;
};

// A name part: "lambda2", "seed1", "learning_rate0.001" (a `set` key by its last part).
std::string NamePart(const std::string& key, const YAML::Node& value) {
  std::string label = key;
  if (IsOverride(key)) label = key.substr(key.find_last_of('.') + 1);
  std::string text = label + YamlText(value);
  for (char& c : text) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-' && c != '+') c = '-';
  }
  return text;
}

bool IsFolderName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.size() > 200) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == '+';
  });
}

// A word of a command line, quoted for a POSIX shell when it needs to be.
std::string ShellWord(const std::string& word) {
  const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("_./:=,+-@%").find(c) != std::string_view::npos;
  });
  if (plain) return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// A setting's value for summary.json: a number where the text is one, else the text.
Json JsonOf(const YAML::Node& value) {
  const std::string text = YamlText(value);
  if (value.IsScalar() && !text.empty()) {
    const char* begin = text.c_str();
    char* end = nullptr;
    errno = 0;
    const long long whole = std::strtoll(begin, &end, 10);
    if (errno == 0 && *end == '\0') return whole;
    errno = 0;
    const double number = std::strtod(begin, &end);
    if (errno == 0 && *end == '\0' && std::isfinite(number)) return number;
  }
  return text;
}

// One planned run: what it is, and how its stage runs.
struct PlannedRun {
  SweepRun run;
  std::vector<NamedInput> inputs;  // the files it reads, with their flags
  std::string key;
  bool continues = false;
  std::function<void(bool resume)> body;
};

struct Plan {
  std::string command;
  std::vector<std::string> varied;  // the keys that runs or grid vary, in order
  std::vector<PlannedRun> runs;
};

// The stage of one run from its merged settings; throws ConfigError naming `where`.
PlannedRun MakeRunStage(Registry& registry, const std::string& command, const std::vector<Setting>& settings,
                        const ParamSpecs& specs, const std::string& where, const std::string& name,
                        const std::string& folder) {
  YAML::Node flag_nodes(YAML::NodeType::Map);
  std::vector<std::string> overrides;
  for (const Setting& s : settings) {
    if (IsOverride(s.key)) {
      overrides.push_back(s.key.substr(kSetPrefix.size()) + "=" + YamlText(s.value));
    } else {
      flag_nodes[s.key] = s.value;
    }
  }
  for (const auto& flag : RequiredFlags(command)) {
    if (!flag_nodes[flag].IsDefined() || flag_nodes[flag].Scalar().empty()) {
      throw ConfigError(where + ": run '" + name + "' has no '" + flag + "'; give it in 'base' (or in every run)");
    }
  }
  const Params flags = Params::Resolve(specs, flag_nodes, where + ": run '" + name + "'");
  // The equivalent command line: the flags given, in the command's order, then the overrides.
  std::string line = "prefmarl " + command;
  for (const auto& spec : specs) {
    if (flag_nodes[spec.name].IsDefined()) line += " --" + spec.name + " " + ShellWord(YamlText(flag_nodes[spec.name]));
  }
  for (const auto& o : overrides) line += " --set " + ShellWord(o);
  PlannedRun planned;
  planned.run.name = name;
  planned.run.folder = folder;
  planned.run.command_line = line + " --out " + ShellWord(folder);
  planned.continues = command != "fit-reward";
  const std::string settings_text = "sweep " + line + "\n";
  if (command == "train") {
    TrainStageOptions options = TrainStageOptionsFrom({flags.GetString("config"), overrides});
    options.registry = &registry;
    planned.inputs = {{"--config", flags.GetString("config")}};
    planned.key = StageKey(settings_text + YAML::Dump(options.config));
    planned.body = [options, folder](bool resume) {
      TrainStageOptions run = options;
      run.config = YAML::Clone(options.config);
      run.run_dir = folder;
      run.resume = resume;
      Log().info("{}", RunTrainStage(run).BriefReport());
    };
  } else if (command == "finetune") {
    FinetuneFlags f;
    f.config = flags.GetString("config");
    f.policy = flags.GetString("policy");
    f.reward_model = flags.GetString("reward-model");
    if (flag_nodes["lambda"].IsDefined()) f.lambda = flags.GetDouble("lambda");
    f.overrides = overrides;
    FinetuneOptions options = FinetuneOptionsFrom(f);
    options.registry = &registry;
    const YAML::Node section = options.config["finetune"];
    planned.inputs = {{"--config", f.config}};
    for (const auto& [flag, key] : {std::pair<const char*, const char*>{"--policy", "policy"}, {"--reward-model", "reward_model"}}) {
      if (section[key].IsScalar()) planned.inputs.push_back({flag, section[key].Scalar()});
    }
    planned.key = StageKey(settings_text + YAML::Dump(options.config));
    planned.body = [options, folder](bool resume) {
      FinetuneOptions run = options;
      run.config = YAML::Clone(options.config);
      run.run_dir = folder;
      run.resume = resume;
      Log().info("{}", RunFinetuneStage(run).train.BriefReport());
    };
  } else {
    FitRewardFlags f;
    f.episodes = flags.GetString("episodes");
    f.labels = flags.GetString("labels");
    f.model = flags.GetString("model");
    f.level = flags.GetString("level");
    f.noise = flags.GetDouble("noise");
    f.seed = static_cast<uint64_t>(flags.GetInt("seed"));
    f.overrides = overrides;
    const FitRewardOptions options = FitRewardOptionsFrom(f, registry);
    planned.inputs = {{"--episodes", f.episodes}, {"--labels", f.labels}};
    planned.key = StageKey(settings_text);
    planned.body = [options, folder](bool) {
      FitRewardOptions run = options;
      run.model_params = YAML::Clone(options.model_params);
      run.out_dir = folder;
      FitRewardStage(run);
    };
  }
  return planned;
}

// The same, with what the stage options refused (a config file, an override) named by the run.
PlannedRun MakeRun(Registry& registry, const std::string& command, const std::vector<Setting>& settings,
                   const ParamSpecs& specs, const std::string& where, const std::string& name, const std::string& folder) {
  try {
    return MakeRunStage(registry, command, settings, specs, where, name, folder);
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    if (what.rfind(where + ":", 0) == 0) throw;
    throw ConfigError(where + ": run '" + name + "': " + what);
  }
}

Plan MakePlan(Registry& registry, const YAML::Node& spec, const std::string& where, const std::string& out_dir) {
  SweepFile file(spec, where);
  file.ReadCommand();
  const YAML::Node& root = file.Root();
  Plan plan;
  plan.command = file.command;
  const std::vector<Setting> base =
      root["base"].IsDefined() && !root["base"].IsNull() ? file.ReadSettings(root["base"], "base", false)
                                                         : std::vector<Setting>{};
  // The listed runs: (name or "", settings).
  std::vector<std::pair<std::string, std::vector<Setting>>> entries;
  if (root["runs"].IsDefined() && !root["runs"].IsNull()) {
    const YAML::Node runs = root["runs"];
    if (!runs.IsSequence()) {
      throw ConfigError(where + ": 'runs' must be a list of runs (each a mapping of settings)" + OriginNote(runs));
    }
    if (runs.size() == 0) {
      throw ConfigError(where + ": 'runs' is an empty list" + OriginNote(runs) + "; give at least one run, or leave 'runs' out");
    }
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const std::string what = fmt::format("runs[{}]", i);
      if (!runs[i].IsMap()) {
        throw ConfigError(where + ": '" + what + "' must be a mapping of settings, got '" + YamlText(runs[i]) + "'" +
                          OriginNote(runs[i]));
      }
      std::string name;
      if (const YAML::Node n = runs[i]["name"]; n.IsDefined()) {
        name = n.IsScalar() ? n.Scalar() : "";
        if (!IsFolderName(name)) {
          throw ConfigError(where + ": '" + what + ".name': '" + YamlText(n) + "'" + OriginNote(n) +
                            " is not a folder name (letters, digits, '.', '_', '-', '+'; at most 200)");
        }
      }
      entries.emplace_back(name, file.ReadSettings(runs[i], what, true));
    }
  } else {
    entries.emplace_back("", std::vector<Setting>{});
  }
  const auto grid = root["grid"].IsDefined() && !root["grid"].IsNull()
                        ? file.ReadGrid(root["grid"])
                        : std::vector<std::pair<std::string, std::vector<YAML::Node>>>{};
  // A key varied by both would make the names and the precedence guesswork.
  for (std::size_t i = 0; i < entries.size(); ++i) {
    for (const Setting& s : entries[i].second) {
      for (const auto& [key, values] : grid) {
        if (key == s.key) {
          const std::string shown = IsOverride(key) ? "set." + key.substr(kSetPrefix.size()) : key;
          throw ConfigError(where + ": '" + shown + "' is varied both in 'runs[" + std::to_string(i) +
                            "]' and in 'grid'; vary it in one of them");
        }
      }
      if (std::find(plan.varied.begin(), plan.varied.end(), s.key) == plan.varied.end()) plan.varied.push_back(s.key);
    }
  }
  for (const auto& [key, values] : grid) plan.varied.push_back(key);

  std::size_t points = 1;
  for (const auto& [key, values] : grid) points *= values.size();
  std::map<std::string, std::string> named;  // name -> where it came from
  for (std::size_t e = 0; e < entries.size(); ++e) {
    for (std::size_t p = 0; p < points; ++p) {
      std::vector<Setting> settings = base;
      std::vector<Setting> varied;
      for (const Setting& s : entries[e].second) varied.push_back(s);
      std::vector<Setting> point;
      std::size_t rest = p;
      for (std::size_t k = grid.size(); k-- > 0;) {
        const auto& values = grid[k].second;
        point.insert(point.begin(), Setting{grid[k].first, values[rest % values.size()]});
        rest /= values.size();
      }
      for (const Setting& s : varied) Put(settings, s);
      for (const Setting& s : point) Put(settings, s);
      std::vector<std::string> parts;
      if (!entries[e].first.empty()) {
        parts.push_back(entries[e].first);
      } else {
        for (const Setting& s : varied) parts.push_back(NamePart(s.key, s.value));
      }
      for (const Setting& s : point) parts.push_back(NamePart(s.key, s.value));
      std::string name;
      for (const auto& part : parts) name += (name.empty() ? "" : "_") + part;
      if (name.empty()) name = "run";
      const std::string origin = entries.size() > 1 || root["runs"].IsDefined()
                                     ? fmt::format("runs[{}]", e) + (grid.empty() ? "" : fmt::format(" x grid point {}", p))
                                     : fmt::format("grid point {}", p);
      if (!IsFolderName(name)) {
        throw ConfigError(where + ": " + origin + " would be named '" + name +
                          "', which is not a folder name of at most 200 characters; give its 'runs' entry a 'name'");
      }
      if (const auto [at, inserted] = named.emplace(name, origin); !inserted) {
        throw ConfigError(where + ": " + at->second + " and " + origin + " are both named '" + name +
                          "'; give the runs entries a 'name' of their own");
      }
      PlannedRun planned = MakeRun(registry, plan.command, settings, file.specs, where, name, out_dir + "/runs/" + name);
      for (const std::string& key : plan.varied) {
        for (const Setting& s : settings) {
          if (s.key == key) planned.run.settings[key] = JsonOf(s.value);
        }
      }
      plan.runs.push_back(std::move(planned));
    }
  }
  return plan;
}

// ---- Results ----

// A run's headline figures, from what its command wrote.
Json Figures(const std::string& command, const std::string& folder) {
  Json f = Json::object();
  if (command == "fit-reward") {
    const Json s = ReadJsonFile(folder + "/summary.json");
    f["criterion"] = s["criterion"];
    for (const char* key : {"heldout_accuracy", "heldout_nll", "train_nll", "validation_nll", "epochs", "best_epoch"}) {
      f[key] = s[key];
    }
    f["train_seconds"] = s["seconds"];
    return f;
  }
  const Json e = ReadJsonFile(folder + "/evaluation.json");
  f["env_steps"] = e["env_steps"];
  f["env_steps_per_s"] = EnvStepsPerSecond(e);
  auto scores = [&](const Json& evaluations, const std::string& prefix) {
    for (const Json& ev : evaluations) {
      const std::string actions = ev["actions"].get<std::string>();
      f[prefix + "success_" + actions] = ev["success_rate"];
      f[prefix + "return_" + actions] = ev["mean_return"];
      for (const Json& c : ev["criteria"]) f[prefix + c["evaluator"].get<std::string>() + "_" + actions] = c["satisfaction"];
    }
  };
  scores(e["evaluations"], "");
  if (e.contains("baseline_evaluations")) scores(e["baseline_evaluations"], "base_");
  return f;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string ValueText(const Json& value, bool brief) {
  if (value.is_null()) return "";
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_float()) {
    const double x = value.get<double>();
    if (!brief) return fmt::format("{}", x);
    return std::abs(x) >= 1e4 ? fmt::format("{:.0f}", x) : fmt::format("{:.4g}", x);
  }
  return value.dump();
}

// summary.csv and summary.md: one row per run.
std::pair<std::string, std::string> Tables(const SweepSummary& summary, const std::string& dir) {
  std::vector<std::string> settings, figures;
  for (const SweepRun& run : summary.runs) {
    for (const auto& [key, value] : run.settings.items()) {
      if (std::find(settings.begin(), settings.end(), key) == settings.end()) settings.push_back(key);
    }
    for (const auto& [key, value] : run.figures.items()) {
      if (std::find(figures.begin(), figures.end(), key) == figures.end()) figures.push_back(key);
    }
  }
  std::vector<std::string> header = {"run", "status", "rank", "seconds"};
  header.insert(header.end(), settings.begin(), settings.end());
  header.insert(header.end(), figures.begin(), figures.end());
  std::string csv, md;
  for (std::size_t i = 0; i < header.size(); ++i) {
    csv += (i ? "," : "") + CsvField(header[i]);
    md += "| " + header[i] + " ";
  }
  csv += "\n";
  md += "|\n";
  for (std::size_t i = 0; i < header.size(); ++i) md += "|---";
  md += "|\n";
  for (const SweepRun& run : summary.runs) {
    std::vector<Json> row = {run.name, run.status, run.rank >= 0 ? Json(run.rank) : Json(), run.seconds};
    for (const auto& key : settings) row.push_back(run.settings.contains(key) ? run.settings[key] : Json());
    for (const auto& key : figures) row.push_back(run.figures.contains(key) ? run.figures[key] : Json());
    for (std::size_t i = 0; i < row.size(); ++i) {
      csv += fmt::format("{}{}", i ? "," : "", CsvField(ValueText(row[i], false)));
      md += fmt::format("| {} ", i == 3 ? fmt::format("{:.1f}", run.seconds) : ValueText(row[i], true));
    }
    csv += "\n";
    md += "|\n";
  }
  std::string doc = fmt::format("# Sweep of `{}`: {} runs ({} ran, {} skipped as finished earlier, {} failed)\n\n",
                                summary.command, summary.runs.size(), summary.ran, summary.skipped, summary.failed);
  doc += fmt::format("Folder `{}`; each run's folder is `runs/<run>`, its command line in `summary.json`. Seconds: "
                     "the wall time of the invocation that ran it.\n\n",
                     dir);
  doc += md;
  bool first = true;
  for (const SweepRun& run : summary.runs) {
    if (run.error.empty()) continue;
    if (first) doc += "\nFailed (run the sweep again to retry them):\n\n";
    first = false;
    doc += "- `" + run.name + "`: " + run.error + "\n";
  }
  return {csv, doc};
}

}  // namespace

const std::vector<std::string>& SweepCommands() {
  static const std::vector<std::string> commands = {"train", "fit-reward", "finetune"};
  return commands;
}

Json SweepSummary::ToJson() const {
  Json j = {{"command", command}, {"runs", Json::array()}, {"ran", ran}, {"skipped", skipped}, {"failed", failed},
            {"seconds", seconds}};
  for (const SweepRun& run : runs) {
    Json r = {{"name", run.name},
              {"status", run.status},
              {"rank", run.rank >= 0 ? Json(run.rank) : Json()},
              {"seconds", run.seconds},
              {"folder", run.folder},
              {"command_line", run.command_line},
              {"settings", run.settings},
              {"figures", run.figures}};
    if (!run.error.empty()) r["error"] = run.error;
    j["runs"].push_back(r);
  }
  return j;
}

SweepSummary PlanSweep(const YAML::Node& spec, const std::string& source, const std::string& out_dir, Registry* registry) {
  const Plan plan = MakePlan(GivenOrLoaded(registry), spec, source, out_dir);
  SweepSummary summary;
  summary.command = plan.command;
  for (const PlannedRun& run : plan.runs) summary.runs.push_back(run.run);
  return summary;
}

SweepSummary RunSweep(const SweepOptions& options) {
  const auto start = Clock::now();
  if (options.out_dir.empty()) throw ConfigError("sweep: no output folder (--out)");
  Communicator& comm = options.communicator != nullptr ? *options.communicator : ThisProcessOnly();
  const std::string& dir = options.out_dir;
  // Everything is checked, on every rank, before rank 0 writes anything.
  const Plan plan = MakePlan(GivenOrLoaded(options.registry), options.spec, options.source, dir);
  std::vector<NamedInput> inputs = {{"--config", options.source}};
  for (const PlannedRun& run : plan.runs) inputs.insert(inputs.end(), run.inputs.begin(), run.inputs.end());
  CheckOutputFolder(dir, inputs, kSweepNames);
  StageRunner stages(dir, comm, "run");
  if (comm.Rank() == 0) {
    CreateOutputFolder(dir + "/runs");
    SaveYamlFile(options.spec, dir + "/sweep.yaml");
    Log().info("sweep of {}: {} runs{}", plan.command, plan.runs.size(),
               comm.Size() > 1 ? fmt::format(" on {} ranks", comm.Size()) : "");
  }
  std::vector<Stage> list;
  for (const PlannedRun& run : plan.runs) list.push_back({run.run.name, run.key, run.run.folder, run.continues, run.body});
  stages.RunIndependent(list, StageErrors::kRecord);

  SweepSummary summary;
  summary.command = plan.command;
  for (const PlannedRun& run : plan.runs) summary.runs.push_back(run.run);
  if (comm.Rank() > 0) return summary;  // rank 0 collects the results
  const std::vector<StageTiming>& timings = stages.Timings();
  for (std::size_t i = 0; i < summary.runs.size(); ++i) {
    SweepRun& run = summary.runs[i];
    const StageTiming& t = timings.at(i);
    run.rank = t.rank;
    run.seconds = t.seconds;
    run.error = t.error;
    run.status = !t.ran ? "skipped" : t.error.empty() ? "ran" : "failed";
    if (run.status == "failed") {
      ++summary.failed;
      continue;
    }
    ++(t.ran ? summary.ran : summary.skipped);
    try {
      run.figures = Figures(plan.command, run.folder);
    } catch (const Error& e) {
      Log().warn("run {}: no figures: {}", run.name, e.what());
    }
  }
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  const auto [csv, md] = Tables(summary, dir);
  WriteFileAtomically(dir + "/summary.json", summary.ToJson().dump(2) + "\n");
  WriteFileAtomically(dir + "/summary.csv", csv);
  summary.summary_path = dir + "/summary.md";
  WriteFileAtomically(summary.summary_path, md);
  return summary;
}

}  // namespace prefmarl

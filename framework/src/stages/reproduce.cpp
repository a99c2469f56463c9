#include "prefmarl/stages/reproduce.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <cstdlib>
#include <map>
#include <numeric>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hash.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/params.hpp"
#include "prefmarl/core/plot.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/render.hpp"
#include "prefmarl/core/statistics.hpp"
#include "prefmarl/reward/reward_training.hpp"
#include "prefmarl/stages/finetune.hpp"
#include "prefmarl/stages/labeling.hpp"
#include "prefmarl/stages/paper.hpp"
#include "prefmarl/stages/rollout.hpp"
#include "prefmarl/stages/stage_commands.hpp"
#include "prefmarl/stages/stages.hpp"
#include "prefmarl/stages/train_stage.hpp"

namespace prefmarl {
namespace {

// What a reproduction writes in its folder: its config, the stage runner's files, one folder per
// stage, the figures and the report.
const std::vector<std::string> kReproductionNames = {
    "config.yaml", "lock", "stages", "claims", "base", "dataset", "finetune_dataset", "reward", "reference",
    "finetune", "sweep", "correlation", "figures", "results.json", "report.md"};

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The key of a stage's settings.
std::string Hash(const std::string& text) { return StageKey(text); }

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---- The config ----

ParamSpecs TopSpecs() {
  return {ParamSpec::String("base_policy", "models/base/policy.h5",
                            "the base policy (policy.h5 of a train run); ignored with base_training"),
          ParamSpec::StringList("criteria", {"in_circle", "crossing", "assignment"}, "evaluators (criteria) of the study")};
}
ParamSpecs BaseTrainingSpecs() {
  return {ParamSpec::String("config", "", "train config of a new base policy (\"\" = use base_policy)"),
          ParamSpec::StringList("set", {}, "key=value overrides of that config")};
}
ParamSpecs DatasetSpecs() {
  return {ParamSpec::Int("episodes", 10000, "episodes of the base policy (sampled actions) to label").Positive(),
          ParamSpec::Int("seed", 101, "seed of the dataset's episodes").NonNegative()};
}
ParamSpecs FinetuneDatasetSpecs() {
  return {ParamSpec::Int("episodes", 0,
                         "episodes of a dataset of their own for the fine-tuning models (0: they train on 'dataset')")
              .NonNegative(),
          ParamSpec::Int("seed", 101, "seed of its episodes").NonNegative()};
}
ParamSpecs RewardSpecs() {
  return {ParamSpec::StringList("models", {"gnn_gru", "lstm"},
                                "reward-model architectures (Table II); the first is fine-tuned with and has Table V"),
          ParamSpec::StringList("levels", {"agent", "team"}, "feedback levels of Table II").Choices({"agent", "team"}),
          ParamSpec::IntList("noise_percent", {0, 1, 5, 10}, "label noise levels of Table V, in %").Range(0, 100)};
}
ParamSpecs FinetuneSpecs() {
  return {ParamSpec::String("config", FinetuneFlags{}.config, "fine-tuning config (finetune.hpp)"),
          ParamSpec::StringList("set", {}, "key=value overrides of it (e.g. total_env_steps=4000000)"),
          LambdaSpec(),
          ParamSpec::StringList("criterion_lambdas", {}, "criterion=lambda: another lambda for that criterion"),
          DeliverySpec(), DiscountSpec(),
          ParamSpec::IntList("seeds", {1, 2, 3}, "fine-tuning seeds per criterion (Table III: mean +- std)").NonNegative()};
}
ParamSpecs SweepSpecs() {
  return {ParamSpec::StringList("criteria", {"in_circle", "assignment"}, "criteria of the lambda sweep (Fig. 5)"),
          ParamSpec::DoubleList("lambdas", {0, 1, 2, 5, 10, 25, 50}, "lambdas of the sweep")
              .Range(*LambdaSpec().min, *LambdaSpec().max),
          ParamSpec::IntList("seeds", {1}, "seeds per lambda").NonNegative(),
          ParamSpec::StringList("set", {}, "key=value overrides of the fine-tuning config for the sweep runs")};
}
ParamSpecs EvaluationSpecs() {
  return {ParamSpec::Int("episodes", 1000, "evaluation episodes of every policy, greedy and sampled").Positive(),
          ParamSpec::Int("seed", 20260000, "seed of the evaluation episodes").NonNegative()};
}
ParamSpecs CorrelationSpecs() {
  return {ParamSpec::Int("episodes", 1000, "episodes of the base policy for Table IV").Min(3),
          ParamSpec::Int("seed", 20260000, "their seed").NonNegative(),
          ParamSpec::Bool("greedy", false, "most likely actions instead of samples")};
}

struct Cell {
  std::string criterion, level, model;
  int noise = 0;
  // A model of its own for fine-tuning (trained with reward.finetune_training), not a table's.
  bool finetune = false;
  std::string Name() const {
    return fmt::format("{}_{}_{}_noise{}{}", criterion, level, model, noise, finetune ? "_finetune" : "");
  }
};

YAML::Node Section(const YAML::Node& config, const std::string& key) {
  return config[key].IsDefined() ? config[key] : YAML::Node(YAML::NodeType::Map);
}

struct Config {
  std::string where;
  Registry* registry = nullptr;  // where every component comes from (ReproduceOptions::registry)
  std::vector<std::string> criteria;
  std::string base_policy;
  Params base_training;
  ComponentChoice environment;
  Params dataset, finetune_dataset, reward, finetune, sweep, evaluation, correlation;
  Params training;             // fit-reward's training options
  Params finetune_training;    // those of the models fine-tuning uses
  Params team_training;        // those of the team-level models (a team pair scores two episodes)
  YAML::Node model_params;     // model name -> parameters
  YAML::Node finetune_config;  // the fine-tuning config, its overrides applied
  std::vector<Cell> cells;
  std::map<std::string, double> lambdas;  // Table III's lambda per criterion

  std::string FirstModel() const { return reward.GetStrings("models").front(); }
  bool separate_finetune_models = false;  // reward.finetune_training given
  bool HasFinetuneDataset() const { return finetune_dataset.GetInt("episodes") > 0; }
  // reward.online_params given: fine-tuning's online reward is the first model with these
  // parameters over its own, distilled from the fine-tuning model (fit-reward --distill-from) with
  // reward.online_training's options over reward.training.
  bool distil_online = false;
  YAML::Node online_params;
  Params online_training;

  // The model fine-tuning is given the rewards of (and Table IV scores): the fitted one, or its
  // distilled student.
  Cell FinetuneCell(const std::string& criterion) const { return {criterion, "agent", FirstModel(), 0, separate_finetune_models}; }
  std::string TeacherPath(const std::string& dir, const std::string& criterion) const {
    return dir + "/reward/" + FinetuneCell(criterion).Name() + "/reward_model.h5";
  }
  std::string OnlineFolder(const std::string& dir, const std::string& criterion) const {
    return dir + "/reward/" + FinetuneCell(criterion).Name() + "_online";
  }
  std::string RewardModelPath(const std::string& dir, const std::string& criterion) const {
    return distil_online ? OnlineFolder(dir, criterion) + "/reward_model.h5" : TeacherPath(dir, criterion);
  }
  // The first model's parameters with reward.online_params over them.
  YAML::Node OnlineModelParams() const {
    YAML::Node merged = YAML::Clone(Section(model_params, FirstModel()));
    for (const auto& entry : online_params) merged[entry.first.as<std::string>()] = entry.second;
    return merged;
  }
};

Config ReadConfig(const ReproduceOptions& options) {
  const std::string& where = options.source;
  const YAML::Node& root = options.config;
  if (!root.IsMap()) throw ConfigError(where + ": expected a mapping of key: value");
  CheckKeys(root, {"base_policy", "criteria", "base_training", "environment", "dataset", "finetune_dataset", "reward",
                   "finetune", "sweep", "evaluation", "correlation"},
            where);
  Config c;
  c.where = where;
  c.registry = &GivenOrLoaded(options.registry);
  YAML::Node top(YAML::NodeType::Map);
  for (const char* key : {"base_policy", "criteria"}) {
    if (root[key].IsDefined()) top[key] = root[key];
  }
  const Params top_params = Params::Resolve(TopSpecs(), top, where);
  c.criteria = top_params.GetStrings("criteria");
  c.base_policy = top_params.GetString("base_policy");
  c.base_training = Params::Resolve(BaseTrainingSpecs(), Section(root, "base_training"), where + ": 'base_training'");
  c.environment = root["environment"].IsDefined()
                      ? ReadComponentChoice(root, "environment", where)
                      : ComponentChoice{DefaultEnvironment(*c.registry, where + ": 'environment'"),
                                        YAML::Node(YAML::NodeType::Map)};
  c.dataset = Params::Resolve(DatasetSpecs(), Section(root, "dataset"), where + ": 'dataset'");
  c.finetune_dataset =
      Params::Resolve(FinetuneDatasetSpecs(), Section(root, "finetune_dataset"), where + ": 'finetune_dataset'");
  // Copies of the sections that share their values, so that messages name each value's line or
  // --set.
  const YAML::Node reward_given = Section(root, "reward");
  if (!reward_given.IsMap() && !reward_given.IsNull()) {
    throw ConfigError(where + ": 'reward' must be a mapping of key: value" + OriginNote(reward_given));
  }
  const YAML::Node training = Section(reward_given, "training"), model_params = Section(reward_given, "params");
  // The fine-tuning models' options, when they are trained apart from Table II's: reward.training
  // with reward.finetune_training's keys over it.
  c.separate_finetune_models = reward_given["finetune_training"].IsDefined();
  // The team-level models' likewise, with reward.team_training's keys: a team-level epoch scores
  // two episodes per pair, as many pairs as the agent level has, so it may want fewer epochs.
  auto over_training = [&](const char* section_key) {
    YAML::Node merged(YAML::NodeType::Map);
    for (const YAML::Node& section : {training, Section(reward_given, section_key)}) {
      for (const auto& entry : section) merged[entry.first.as<std::string>()] = entry.second;
    }
    return merged;
  };
  const YAML::Node finetune_training = over_training("finetune_training"), team_training = over_training("team_training"),
                   online_training = over_training("online_training");
  c.distil_online = reward_given["online_params"].IsDefined();
  if (!c.distil_online && reward_given["online_training"].IsDefined()) {
    throw ConfigError(where + ": 'reward.online_training' needs 'reward.online_params' (the distilled model's parameters)" +
                      OriginNote(reward_given["online_training"]));
  }
  c.online_params = Section(reward_given, "online_params");
  if (!c.online_params.IsMap()) {
    throw ConfigError(where + ": 'reward.online_params' must be a mapping of parameter: value" + OriginNote(c.online_params));
  }
  YAML::Node reward(YAML::NodeType::Map);
  for (const auto& entry : reward_given) {
    const std::string key = entry.first.as<std::string>();
    if (key != "training" && key != "finetune_training" && key != "team_training" && key != "params" &&
        key != "online_params" && key != "online_training") {
      reward[key] = entry.second;
    }
  }
  c.reward = Params::Resolve(RewardSpecs(), reward, where + ": 'reward'");
  c.training = Params::Resolve(RewardTrainingSpecs(), training, where + ": 'reward.training'");
  c.finetune_training =
      Params::Resolve(RewardTrainingSpecs(), finetune_training, where + ": 'reward.finetune_training'");
  c.team_training = Params::Resolve(RewardTrainingSpecs(), team_training, where + ": 'reward.team_training'");
  c.online_training = Params::Resolve(RewardTrainingSpecs(), online_training, where + ": 'reward.online_training'");
  if (c.distil_online && (c.online_training.GetInt("ensemble") != 1 || c.online_training.GetBool("bootstrap"))) {
    throw ConfigError(where + ": 'reward.online_training': ensemble must be 1 and bootstrap false; the distilled model "
                      "is one model fitted on every training episode");
  }
  if (c.HasFinetuneDataset() && !c.separate_finetune_models) {
    throw ConfigError(where + ": 'finetune_dataset' needs 'reward.finetune_training': without it the fine-tuning "
                      "models are Table II's, trained on 'dataset'");
  }
  c.model_params = model_params;
  c.finetune = Params::Resolve(FinetuneSpecs(), Section(root, "finetune"), where + ": 'finetune'");
  c.sweep = Params::Resolve(SweepSpecs(), Section(root, "sweep"), where + ": 'sweep'");
  c.evaluation = Params::Resolve(EvaluationSpecs(), Section(root, "evaluation"), where + ": 'evaluation'");
  c.correlation = Params::Resolve(CorrelationSpecs(), Section(root, "correlation"), where + ": 'correlation'");

  // Every component and file named, checked now rather than an hour into the run.
  Registry& registry = *c.registry;
  for (const auto& name : c.criteria) registry.Create<Evaluator>(name);
  for (const auto& name : c.sweep.GetStrings("criteria")) {
    if (std::find(c.criteria.begin(), c.criteria.end(), name) == c.criteria.end()) {
      throw ConfigError(where + ": 'sweep.criteria': '" + name + "' is not one of 'criteria'");
    }
  }
  for (const auto& model : c.reward.GetStrings("models")) {
    registry.Create<RewardModel>(model, Section(c.model_params, model));
  }
  if (c.distil_online) registry.Create<RewardModel>(c.FirstModel(), c.OnlineModelParams());
  if (c.base_training.GetString("config").empty() && !fs::is_regular_file(c.base_policy)) {
    throw ConfigError(where + ": 'base_policy': '" + c.base_policy + "' is not a file");
  }
  for (const auto& criterion : c.criteria) c.lambdas[criterion] = c.finetune.GetDouble("lambda");
  const ParamSpec lambda_spec = LambdaSpec();
  for (const auto& entry : c.finetune.GetStrings("criterion_lambdas")) {
    const std::size_t eq = entry.find('=');
    const std::string criterion = entry.substr(0, eq);
    char* end = nullptr;
    const double lambda = eq == std::string::npos ? -1.0 : std::strtod(entry.c_str() + eq + 1, &end);
    if (eq == std::string::npos || end == entry.c_str() + eq + 1 || *end != '\0' ||
        !(lambda >= *lambda_spec.min && lambda <= *lambda_spec.max) || !c.lambdas.contains(criterion)) {
      throw ConfigError(where + ": 'finetune.criterion_lambdas': '" + entry +
                        "' is not criterion=lambda with one of 'criteria' and a lambda " + lambda_spec.ConstraintText());
    }
    c.lambdas[criterion] = lambda;
  }
  c.finetune_config = LoadYamlFile(c.finetune.GetString("config"));
  ApplyOverrides(c.finetune_config, c.finetune.GetStrings("set"));
  if (!c.finetune_config.IsMap()) throw ConfigError(c.finetune.GetString("config") + ": expected a mapping of key: value");

  const auto models = c.reward.GetStrings("models");
  for (const auto& criterion : c.criteria) {
    for (const auto& model : models) {
      for (const auto& level : c.reward.GetStrings("levels")) c.cells.push_back({criterion, level, model, 0});
    }
    for (const int64_t noise : c.reward.GetInts("noise_percent")) {
      if (noise != 0) c.cells.push_back({criterion, "agent", models.front(), static_cast<int>(noise)});
    }
  }
  // Fine-tuning needs the first model's agent-level, noise-free cell of every criterion.
  for (const auto& criterion : c.criteria) {
    const Cell needed = c.FinetuneCell(criterion);
    if (std::none_of(c.cells.begin(), c.cells.end(), [&](const Cell& k) { return k.Name() == needed.Name(); })) {
      c.cells.push_back(needed);
    }
  }
  return c;
}

// ---- Stage bodies ----

// A fit-reward run of `model` on the episodes and `criterion` labels of the dataset folder `data`.
FitRewardOptions FitOptions(Registry* registry, const std::string& data, const std::string& criterion,
                            const std::string& model, const YAML::Node& params, const std::string& level,
                            const Params& training, const std::string& folder) {
  FitRewardOptions fit;
  fit.registry = registry;
  fit.episodes_path = data + "/episodes.h5";
  fit.labels_path = data + "/" + criterion + ".jsonl";
  fit.model = model;
  fit.model_params = params;
  fit.level = level;
  fit.training = RewardTrainingOptionsFrom(training);
  fit.out_dir = folder;
  return fit;
}

// Plays `episodes` of `policy` into `path` (atomically) and writes one label file per criterion
// beside it (`<criterion>.jsonl`).
CollectSummary CollectAndLabel(const Config& c, const std::string& policy_path, const std::string& folder,
                               int64_t episodes, uint64_t seed, bool greedy) {
  RolloutOptions rollout;
  rollout.registry = c.registry;
  rollout.environment = c.environment.name;
  rollout.env_params = c.environment.params;
  rollout.env_source = c.where + ": 'environment'";
  // 250 games on both cores unless the config's environment asks for another batch.
  rollout.default_batch = {250, 2};
  rollout.policy = policy_path;
  rollout.episodes = episodes;
  rollout.seed = seed;
  rollout.greedy = greedy;
  fs::create_directories(folder);
  const std::string path = folder + "/episodes.h5";
  rollout.out = path;
  rollout.progress = [&path](const CollectProgress& p) { Log().debug("{}: {}/{} episodes", path, p.done, p.total); };
  const CollectSummary summary = RolloutStage(rollout).collect;
  LabelingOptions labeling;
  labeling.registry = c.registry;
  labeling.episodes_path = path;
  labeling.evaluators = c.criteria;
  for (const auto& criterion : c.criteria) labeling.out_paths.push_back(folder + "/" + criterion + ".jsonl");
  for (const CriterionLabeling& labeled : LabelDatasetStage(labeling).criteria) {
    Log().info("{} of {}: {}", labeled.criterion, path, labeled.clean.BriefReport());
  }
  return summary;
}

// Fig. 4: the same initial state played (greedy) by the base policy and by each criterion's first
// fine-tuned policy, drawn with the criteria's evidence: the base panel with every criterion's,
// each fine-tuned panel with its own. The state is the first of `candidates` evaluation episodes
// on which the base policy satisfies the criteria least, so that there is something to improve.
std::string Fig4(const Config& c, const std::string& dir, const std::string& base_policy, int64_t seed) {
  constexpr int64_t kCandidates = 20;
  Registry& registry = *c.registry;
  const EnvironmentBatch batch{static_cast<int>(kCandidates), 1};
  auto env = CreateEnvironment(registry, c.environment.name, c.environment.params, batch);
  std::vector<std::shared_ptr<Evaluator>> evaluators;
  for (const auto& name : c.criteria) evaluators.push_back(registry.Create<Evaluator>(name));
  auto play = [&](const std::string& policy_path) {
    auto policy = MakePolicy(policy_path, registry);
    CollectOptions options;
    options.episodes = kCandidates;
    options.seed = static_cast<uint64_t>(c.evaluation.GetInt("seed"));
    options.greedy = true;
    options.with_observations = false;
    std::vector<EpisodeRecord> records;
    CollectEpisodes(*env, *policy, options, [&](EpisodeRecord&& r) { records.push_back(std::move(r)); });
    return records;
  };
  const std::vector<EpisodeRecord> base = play(base_policy);
  std::size_t chosen = 0;
  double lowest = 2.0;
  for (std::size_t k = 0; k < base.size(); ++k) {
    double share = 0.0;
    for (const auto& evaluator : evaluators) share += evaluator->Evaluate(base[k]).TeamShare();
    if (share < lowest - 1e-12) lowest = share, chosen = k;
  }
  auto draw = [&](const EpisodeRecord& record, const std::vector<std::size_t>& judged, const std::string& file) {
    Scene scene = RecordedScene(registry, record.environment, record.params_yaml);
    std::vector<LabelRecord> labels;
    for (const std::size_t k : judged) {
      labels.push_back(evaluators[k]->Evaluate(record));
      for (SceneShape& shape : evaluators[k]->Overlay()) scene.push_back(std::move(shape));
    }
    RenderOptions options;
    options.style = RecordedStyle(registry, record.environment, record.params_yaml);
    WriteEpisodeSvg(dir + "/" + file, record, scene, labels, options);
  };
  fs::create_directories(dir + "/figures");
  std::vector<std::size_t> all(evaluators.size());
  std::iota(all.begin(), all.end(), 0);
  std::string md = fmt::format("\n## Fig. 4: one initial state (evaluation episode {}), base and fine-tuned (greedy)\n\n"
                               "| policy | picture |\n|---|---|\n| base (every criterion's evidence) | "
                               "[figures/fig4_base.svg](figures/fig4_base.svg) |\n",
                               chosen);
  draw(base[chosen], all, "figures/fig4_base.svg");
  for (std::size_t k = 0; k < c.criteria.size(); ++k) {
    const std::string policy = dir + "/finetune/" + c.criteria[k] + "_seed" + std::to_string(seed) + "/policy.h5";
    const std::string file = "figures/fig4_" + c.criteria[k] + ".svg";
    draw(play(policy)[chosen], {k}, file);
    md += "| fine-tuned for " + c.criteria[k] + " | [" + file + "](" + file + ") |\n";
  }
  return md;
}

// A fine-tuning (or, without a reward model, a plain continuation) config of one run.
YAML::Node RunConfig(const Config& c, const std::string& name, int64_t seed, const std::vector<std::string>& extra) {
  YAML::Node config = YAML::Clone(c.finetune_config);
  ApplyOverrides(config, extra);
  config.remove("finetune");  // the caller's to set
  config["name"] = Slug(name);
  config["seed"] = seed;
  config["evaluation"] = YAML::Node(YAML::NodeType::Map);
  config["evaluation"]["episodes"] = c.evaluation.GetInt("episodes");
  config["evaluation"]["seed"] = c.evaluation.GetInt("seed");
  config["evaluation"]["evaluators"] = c.criteria;
  return config;
}

// The criterion's satisfaction and the success rate of an evaluation entry of evaluation.json.
double Success(const Json& evaluation) { return evaluation["success_rate"].get<double>(); }
double Satisfaction(const Json& evaluation, const std::string& criterion) {
  for (const auto& r : evaluation["criteria"]) {
    if (r["evaluator"] == criterion) return r["satisfaction"].get<double>();
  }
  throw FileError("evaluation has no criterion '" + criterion + "'");
}

std::string Pct(double share) { return fmt::format("{:.1f}", 100.0 * share); }
std::string PctPm(const MeanStd& m) { return fmt::format("{:.1f} ± {:.1f}", 100.0 * m.mean, 100.0 * m.std); }

// Table IV of one criterion: per episode of the base policy, its original return (sum over the
// learning agents of their returns) against its learned reward (sum over the agents of the
// standardised R).
Json CorrelationOf(const Config& c, const std::string& dir, const std::string& criterion) {
  const std::string folder = dir + "/correlation";
  const auto model = RewardModel::Load(c.RewardModelPath(dir, criterion), *c.registry);
  const std::string labels = folder + "/" + criterion + ".jsonl";
  const RewardData data = LoadRewardData(folder + "/episodes.h5", labels, ReadLabelFile(labels), *model);
  const auto rewards = PredictRewards(*model, data);
  const EpisodeReader reader(folder + "/episodes.h5");
  std::vector<double> original, learned;
  for (int64_t k = 0; k < reader.NumEpisodes(); ++k) {
    const EpisodeRecord e = reader.Read(k);
    double ret = 0.0;
    for (float r : e.reward) ret += r;
    double sum = 0.0;
    for (float r : rewards[data.index.at(e.id)]) sum += (r - model->Scale().mean) / model->Scale().std;
    original.push_back(ret);
    learned.push_back(sum);
  }
  const Correlation r = PearsonCorrelation(original, learned);
  return Json{{"criterion", criterion}, {"n", r.n}, {"r", r.r}, {"p_value", r.p_value}};
}

// The 95 % interval of an evaluation entry's success rate, or of its satisfaction under `criterion`.
std::pair<double, double> Interval(const Json& evaluation, const std::string& criterion = "") {
  const Json* ci = &evaluation["success_ci95"];
  for (const auto& r : evaluation["criteria"]) {
    if (!criterion.empty() && r["evaluator"] == criterion) ci = &r["ci95"];
  }
  if (!(*ci)[0].is_number() || !(*ci)[1].is_number()) return {0.0, 0.0};
  return {(*ci)[0].get<double>(), (*ci)[1].get<double>()};
}

// Fig. 5 of one criterion: success and satisfaction (greedy) against lambda, the base policy's
// 95 % intervals as bands.
std::string SweepFigure(const std::string& criterion, const std::vector<double>& lambdas,
                        const std::vector<MeanStd>& success, const std::vector<MeanStd>& satisfaction,
                        const Json& base) {
  Series s{"task success (fine-tuned)", lambdas, {}, {}}, p{"preference satisfaction (fine-tuned)", lambdas, {}, {}};
  for (std::size_t k = 0; k < lambdas.size(); ++k) {
    s.y.push_back(success[k].mean);
    p.y.push_back(satisfaction[k].mean);
  }
  ChartOptions chart;
  chart.title = "Fig. 5: " + criterion + ", success and preference against lambda (greedy)";
  chart.x_label = "lambda";
  chart.y_label = "share";
  chart.y_min = 0.0;
  chart.y_max = 1.0;
  const auto success_band = Interval(base), satisfaction_band = Interval(base, criterion);
  chart.bands = {{"base policy: task success, 95 % interval", success_band.first, success_band.second, 0},
                 {"base policy: preference satisfaction, 95 % interval", satisfaction_band.first,
                  satisfaction_band.second, 1}};
  const std::vector<Series> series = {s, p};
  return LinePlotSvg(series, chart);
}

// The report's first section: per criterion, in words, how well the first model's agent-level
// rewards rank held-out pairs and whether fine-tuning raised greedy satisfaction, each beside the
// paper's figure. "Raised" means by more than the seeds' spread above both the base policy and the
// continued control; "lowered" more than the spread below the base.
// The environment's word for its learning agents (EpisodeStyle::learning_agent), as its pictures name them.
std::string LearningAgentWord(const Config& c) {
  return RecordedStyle(*c.registry, c.environment.name, YAML::Dump(c.environment.params)).learning_agent;
}

std::string Findings(const Config& c, const Json& results, const std::string& model) {
  std::string text = "## What this run shows\n\n";
  int raised_count = 0;
  for (const Json& row : results["table3"]) {
    const std::string criterion = row["criterion"].get<std::string>();
    double accuracy = 0.0;
    for (const Json& cell : results["table2"]) {
      if (cell["model"] == model && cell["level"] == "agent" && cell["criterion"] == criterion) {
        accuracy = cell["heldout_accuracy"].get<double>();
      }
    }
    const double base = row["base"]["preference_greedy"].get<double>();
    const double continued = row["continued"]["preference_greedy"].get<double>();
    const double tuned = row["finetuned"]["preference_greedy"]["mean"].get<double>();
    const double spread = row["finetuned"]["preference_greedy"]["std"].get<double>();
    const double base_success = row["base"]["success_greedy"].get<double>();
    const double tuned_success = row["finetuned"]["success_greedy"]["mean"].get<double>();
    const bool raised = tuned - spread > std::max(base, continued), lowered = tuned + spread < base;
    raised_count += raised ? 1 : 0;
    text += fmt::format("- **{}**: the agent-level {} model orders {} % of held-out {} pairs rightly", criterion,
                        model, Pct(accuracy), LearningAgentWord(c));
    if (const auto paper = paper::kTable2.find(criterion); paper != paper::kTable2.end()) {
      text += fmt::format(" (the paper: {:.1f} %)", paper->second.second);
    }
    text += fmt::format("; fine-tuning with it (lambda {:g}) {} greedy satisfaction, {} → {} % ({:+.1f} points; the "
                        "continued control {} %",
                        c.lambdas.at(criterion), raised ? "raised" : lowered ? "lowered" : "did not clearly change",
                        Pct(base), Pct(tuned), 100.0 * (tuned - base), Pct(continued));
    if (const auto paper = paper::kTable3.find(criterion); paper != paper::kTable3.end()) {
      text += fmt::format("; the paper: {:+.1f}", paper->second.tuned_preference - paper->second.base_preference);
    }
    text += fmt::format("), with success {} → {} %.\n", Pct(base_success), Pct(tuned_success));
  }
  text += fmt::format("\nFine-tuning raised the criterion's greedy satisfaction above the base policy and the control on "
                      "{} of {} criteria.\n\n",
                      raised_count, results["table3"].size());
  return text;
}

std::string Report(const Config& c, const std::string& dir, const std::string& base_policy,
                   const std::vector<StageTiming>& timings, Json& results) {
  std::string md = "# The paper, reproduced\n\nEvery table and figure of the paper from one `prefmarl reproduce` run "
                   "(`config.yaml` of this folder); the paper's figures in parentheses. Episodes of the base policy: " +
                   std::to_string(c.dataset.GetInt("episodes")) + " (sampled actions). Evaluations: " +
                   std::to_string(c.evaluation.GetInt("episodes")) + " episodes from seed " +
                   std::to_string(c.evaluation.GetInt("seed")) + ".\n\n";
  const std::size_t summary_at = md.size();  // "What this run shows" goes here once Table III is known
  const auto models = c.reward.GetStrings("models");
  auto cell_summary = [&](const Cell& cell) { return ReadJsonFile(dir + "/reward/" + cell.Name() + "/summary.json"); };
  auto has = [&](const Cell& cell) {
    return std::any_of(c.cells.begin(), c.cells.end(), [&](const Cell& k) { return k.Name() == cell.Name(); });
  };
  // "| a | b | <criteria> |" and its rule.
  auto header = [&](const std::string& first_columns, std::size_t count) {
    std::string text = "| " + first_columns + " |", rule = "|";
    for (const auto& k : c.criteria) text += " " + k + " |";
    for (std::size_t k = 0; k < count + c.criteria.size(); ++k) rule += "---|";
    return text + "\n" + rule + "\n";
  };
  // Table II.
  md += "## Table II: preference prediction accuracy (%), held-out agent-level pairs\n\n" + header("model | level", 2);
  results["table2"] = Json::array();
  for (const auto& model : models) {
    for (const auto& level : c.reward.GetStrings("levels")) {
      md += "| " + model + " | " + level + " |";
      for (const auto& criterion : c.criteria) {
        const Json s = cell_summary({criterion, level, model, 0});
        const double acc = s["heldout_accuracy"].get<double>();
        const auto reported = paper::kTable2.find(criterion);
        md += fmt::format(" {}", Pct(acc));
        if (model == models.front() && reported != paper::kTable2.end()) {
          md += fmt::format(" ({:.1f})", level == "team" ? reported->second.first : reported->second.second);
        }
        md += " |";
        results["table2"].push_back({{"model", model}, {"level", level}, {"criterion", criterion},
                                     {"heldout_accuracy", acc}, {"train_seconds", s["seconds"]},
                                     {"epochs", s["epochs"]}});
      }
      md += "\n";
    }
  }
  // Table V.
  const auto noises = c.reward.GetInts("noise_percent");
  if (noises.size() > 1) {
    md += "\n## Table V: " + models.front() + " agent-level accuracy (%) under label noise\n\n" + header("noise", 1);
    results["table5"] = Json::array();
    for (const int64_t noise : noises) {
      md += fmt::format("| {} % |", noise);
      for (const auto& criterion : c.criteria) {
        const Cell cell{criterion, "agent", models.front(), static_cast<int>(noise)};
        if (!has(cell)) {
          md += " |";
          continue;
        }
        const double acc = cell_summary(cell)["heldout_accuracy"].get<double>();
        const auto reported = paper::kTable5.find({criterion, static_cast<int>(noise)});
        md += " " + Pct(acc) + (reported != paper::kTable5.end() ? fmt::format(" ({:.1f})", reported->second) : "") + " |";
        results["table5"].push_back({{"criterion", criterion}, {"noise_percent", noise}, {"heldout_accuracy", acc}});
      }
      md += "\n";
    }
  }
  if (c.separate_finetune_models) {
    md += "\nThe reward models fine-tuning uses were trained apart (`reward.finetune_training`)";
    if (c.HasFinetuneDataset()) {
      md += fmt::format(", on {} episodes of their own (`finetune_dataset`, seed {})",
                        c.finetune_dataset.GetInt("episodes"), c.finetune_dataset.GetInt("seed"));
    }
    md += "; held-out accuracy:";
    for (const auto& criterion : c.criteria) {
      const Cell cell{criterion, "agent", models.front(), 0, true};
      const Json summary = cell_summary(cell);
      md += fmt::format(" {} {} (best epoch {} of {});", criterion, Pct(summary["heldout_accuracy"].get<double>()),
                        summary["best_epoch"].get<int>(), summary["epochs"].get<int>());
      results["finetune_models"].push_back({{"criterion", criterion}, {"heldout_accuracy", summary["heldout_accuracy"]}});
    }
    md.back() = '\n';
  }
  if (c.distil_online) {
    std::string online_params;
    for (const auto& entry : c.online_params) {
      online_params += (online_params.empty() ? "" : ", ") + entry.first.as<std::string>() + " " + entry.second.as<std::string>();
    }
    md += fmt::format("\nFine-tuning's online reward is `{}` with `reward.online_params` {}, distilled from each fine-tuning "
                      "model (`fit-reward --distill-from`; Table IV scores it too); held-out accuracy, the distilled model "
                      "against its teacher:",
                      c.FirstModel(), online_params);
    for (const auto& criterion : c.criteria) {
      const Json online = ReadJsonFile(c.OnlineFolder(dir, criterion) + "/summary.json");
      const Json teacher = cell_summary(c.FinetuneCell(criterion));
      md += fmt::format(" {} {} against {} ({} against {} parameters);", criterion, Pct(online["heldout_accuracy"].get<double>()),
                        Pct(teacher["heldout_accuracy"].get<double>()), online["parameters"].get<int64_t>(),
                        teacher["parameters"].get<int64_t>());
      results["online_models"].push_back({{"criterion", criterion},
                                          {"heldout_accuracy", online["heldout_accuracy"]},
                                          {"teacher_heldout_accuracy", teacher["heldout_accuracy"]},
                                          {"parameters", online["parameters"]}});
    }
    md.back() = '\n';
  }
  // Table III, with the plain continuation as a control.
  const auto seeds = c.finetune.GetInts("seeds");
  const Json reference = ReadJsonFile(dir + "/reference/evaluation.json");
  std::string table3_lambdas;
  for (const auto& criterion : c.criteria) {
    table3_lambdas += fmt::format("{}{} {:g}", table3_lambdas.empty() ? "" : ", ", criterion, c.lambdas.at(criterion));
  }
  const std::string delivery = c.finetune.GetString("delivery") == "terminal"
                                   ? ""
                                   : fmt::format("; the learned reward paid as potential-based shaping, discount {:g}",
                                                 c.finetune.GetDouble("discount"));
  md += fmt::format("\n## Table III: task success and preference satisfaction (%), base vs fine-tuned "
                    "(lambda: {}{}; mean ± std over {} seeds)\n\n",
                    table3_lambdas, delivery, seeds.size());
  md += "Columns: success and the criterion's satisfaction, greedy then sampled actions. \"continued\" is the base "
        "policy trained for the same steps without the learned reward (the control).\n\n"
        "| criterion | policy | success greedy | preference greedy | success sampled | preference sampled |\n"
        "|---|---|---|---|---|---|\n";
  results["table3"] = Json::array();
  // Fine-tuning for one criterion moves the others: every evaluator's satisfaction, before and after.
  std::string every_criterion;
  for (const auto& criterion : c.criteria) {
    std::vector<double> values[4];
    std::map<std::string, std::vector<double>> tuned_greedy;  // per evaluator, one value per seed
    Json base;
    for (const int64_t seed : seeds) {
      const Json e = ReadJsonFile(dir + "/finetune/" + criterion + "_seed" + std::to_string(seed) + "/evaluation.json");
      base = e["baseline_evaluations"];
      for (int mode = 0; mode < 2; ++mode) {
        values[2 * mode].push_back(Success(e["evaluations"][mode]));
        values[2 * mode + 1].push_back(Satisfaction(e["evaluations"][mode], criterion));
      }
      for (const auto& r : e["evaluations"][0]["criteria"]) {
        tuned_greedy[r["evaluator"].get<std::string>()].push_back(r["satisfaction"].get<double>());
      }
    }
    if (every_criterion.empty()) {
      every_criterion = "| fine-tuned for |";
      std::string rule = "|---|";
      for (const auto& r : base[0]["criteria"]) {
        every_criterion += " " + r["evaluator"].get<std::string>() + " |";
        rule += "---|";
      }
      every_criterion += "\n" + rule + "\n";
    }
    every_criterion += "| " + criterion + " |";
    Json trade = Json::array();
    for (const auto& r : base[0]["criteria"]) {
      const std::string evaluator = r["evaluator"].get<std::string>();
      const MeanStd tuned = MeanAndStd(tuned_greedy.at(evaluator));
      every_criterion += " " + Pct(r["satisfaction"].get<double>()) + " → " + PctPm(tuned) + " |";
      trade.push_back({{"evaluator", evaluator}, {"base_greedy", r["satisfaction"]},
                       {"finetuned_greedy", {{"mean", tuned.mean}, {"std", tuned.std}}}});
    }
    every_criterion += "\n";
    const auto reported = paper::kTable3.find(criterion);
    md += "| " + criterion + " | base |";
    for (int mode = 0; mode < 2; ++mode) {
      md += " " + Pct(Success(base[mode])) + " | " + Pct(Satisfaction(base[mode], criterion)) + " |";
    }
    md += "\n| | continued |";
    for (int mode = 0; mode < 2; ++mode) {
      md += " " + Pct(Success(reference["evaluations"][mode])) + " | " +
            Pct(Satisfaction(reference["evaluations"][mode], criterion)) + " |";
    }
    md += "\n| | fine-tuned |";
    Json row = {{"criterion", criterion},
                {"base", {{"success_greedy", Success(base[0])}, {"preference_greedy", Satisfaction(base[0], criterion)},
                          {"success_sampled", Success(base[1])}, {"preference_sampled", Satisfaction(base[1], criterion)}}},
                {"finetuned", Json::object()}};
    const char* names[4] = {"success_greedy", "preference_greedy", "success_sampled", "preference_sampled"};
    for (int k = 0; k < 4; ++k) {
      const MeanStd m = MeanAndStd(values[k]);
      md += " " + PctPm(m) + " |";
      row["finetuned"][names[k]] = {{"mean", m.mean}, {"std", m.std}, {"values", values[k]}};
    }
    md += "\n";
    if (reported != paper::kTable3.end()) {
      md += fmt::format("| | paper: base → fine-tuned | {:.1f} → {:.1f} | {:.1f} → {:.1f} | | |\n",
                        reported->second.base_success, reported->second.tuned_success, reported->second.base_preference,
                        reported->second.tuned_preference);
    }
    row["every_criterion"] = trade;
    row["continued"] = {{"success_greedy", Success(reference["evaluations"][0])},
                        {"preference_greedy", Satisfaction(reference["evaluations"][0], criterion)}};
    results["table3"].push_back(row);
  }
  md += fmt::format("\nEvery criterion's satisfaction (%, greedy actions), base → fine-tuned (mean ± std over {} seeds): "
                    "what fine-tuning for one criterion does to the others.\n\n",
                    seeds.size()) +
        every_criterion;
  md.insert(summary_at, Findings(c, results, models.front()));
  // Table IV.
  const Json correlations = ReadJsonFile(dir + "/correlation/correlations.json");
  md += fmt::format("\n## Table IV: Pearson correlation of the original return and the learned reward\n\n"
                    "Per episode of the base policy ({} episodes, {} actions): the sum of the {}s' returns "
                    "against the sum of their standardised learned rewards ({} agent-level models).\n\n"
                    "| criterion | r (paper) | p-value (paper) | n |\n|---|---|---|---|\n",
                    c.correlation.GetInt("episodes"), c.correlation.GetBool("greedy") ? "greedy" : "sampled",
                    LearningAgentWord(c), models.front());
  for (const auto& r : correlations) {
    const auto reported = paper::kTable4.find(r["criterion"].get<std::string>());
    md += fmt::format("| {} | {:+.4f}{} | {:.3g}{} | {} |\n", r["criterion"].get<std::string>(), r["r"].get<double>(),
                      reported != paper::kTable4.end() ? fmt::format(" ({:+.4f})", reported->second.first) : "",
                      r["p_value"].get<double>(),
                      reported != paper::kTable4.end() ? fmt::format(" ({:.4f})", reported->second.second) : "",
                      r["n"].get<int64_t>());
  }
  results["table4"] = correlations;
  // Fig. 5.
  const auto lambdas = c.sweep.GetDoubles("lambdas");
  if (!c.sweep.GetStrings("criteria").empty()) {
    md += "\n## Fig. 5: the lambda sweep (greedy; the base policy as a band)\n";
    results["fig5"] = Json::array();
    fs::create_directories(dir + "/figures");
    for (const auto& criterion : c.sweep.GetStrings("criteria")) {
      md += "\n### " + criterion + "\n\n| lambda | success | preference |\n|---|---|---|\n";
      std::vector<MeanStd> success, satisfaction;
      Json base;
      for (const double lambda : lambdas) {
        std::vector<double> s, p;
        for (const int64_t seed : c.sweep.GetInts("seeds")) {
          const Json e = ReadJsonFile(dir + "/sweep/" + fmt::format("{}_lambda{}_seed{}", criterion, lambda, seed) +
                                  "/evaluation.json");
          base = e["baseline_evaluations"][0];
          s.push_back(Success(e["evaluations"][0]));
          p.push_back(Satisfaction(e["evaluations"][0], criterion));
        }
        success.push_back(MeanAndStd(s));
        satisfaction.push_back(MeanAndStd(p));
        md += fmt::format("| {} | {} | {} |\n", lambda, PctPm(success.back()), PctPm(satisfaction.back()));
        results["fig5"].push_back({{"criterion", criterion}, {"lambda", lambda}, {"success", success.back().mean},
                                   {"preference", satisfaction.back().mean}});
      }
      const std::string figure = "figures/fig5_" + criterion + ".svg";
      WriteFileAtomically(dir + "/" + figure, SweepFigure(criterion, lambdas, success, satisfaction, base));
      md += fmt::format("| base | {} | {} |\n\n![Fig. 5, {}]({})\n", Pct(Success(base)), Pct(Satisfaction(base, criterion)),
                        criterion, figure);
    }
  }
  md += Fig4(c, dir, base_policy, seeds.front());
  // Fine-tuning speed against plain training, measured in this run.
  const double reference_rate = EnvStepsPerSecond(reference);
  std::vector<double> rates, hook_share;
  for (const auto& criterion : c.criteria) {
    for (const int64_t seed : seeds) {
      const Json e = ReadJsonFile(dir + "/finetune/" + criterion + "_seed" + std::to_string(seed) + "/evaluation.json");
      rates.push_back(EnvStepsPerSecond(e));
      double total = 0.0;
      for (const auto& [phase, seconds] : e["phase_seconds"].items()) total += seconds.get<double>();
      hook_share.push_back(e["phase_seconds"].value("reward_hook", 0.0) / std::max(total, 1e-9));
    }
  }
  const MeanStd rate = MeanAndStd(rates), share = MeanAndStd(hook_share);
  md += fmt::format("\n## Fine-tuning speed\n\nFine-tuning: {:.0f} ± {:.0f} env steps/s ({} runs); the same training "
                    "without the learned reward: {:.0f} env steps/s; ratio {:.0f} %. The online reward model took "
                    "{:.0f} % of the fine-tuning time.\n",
                    rate.mean, rate.std, rates.size(), reference_rate, 100.0 * rate.mean / reference_rate,
                    100.0 * share.mean);
  // The machine's speed drifts between runs (shared cores); within one run every phase sees the
  // same machine, and the phases other than the hook are those of plain training.
  md += fmt::format("Within each run, where the machine's drift between runs does not enter, the phases other than the "
                    "reward model (those of plain training) took {:.0f} % of the time: the ratio against plain "
                    "training at the same moment.\n",
                    100.0 * (1.0 - share.mean));
  results["finetune_speed"] = {{"finetune_env_steps_per_s", rate.mean},
                               {"reference_env_steps_per_s", reference_rate},
                               {"reward_hook_share", share.mean},
                               {"within_run_ratio", 1.0 - share.mean}};
  // Stages.
  md += "\n## Stages (wall time of the invocation that finished each)\n\n| stage | this invocation | seconds |\n|---|---|---|\n";
  double total = 0.0;
  for (const auto& t : timings) {
    md += fmt::format("| {} | {} | {:.1f} |\n", t.stage, t.ran ? "ran" : "skipped (finished earlier)", t.seconds);
    total += t.seconds;
  }
  md += fmt::format("\nSum of the stage times: {:.0f} s.\n", total);
  results["stages"] = Json::array();
  for (const auto& t : timings) results["stages"].push_back({{"stage", t.stage}, {"ran", t.ran}, {"seconds", t.seconds}});
  return md;
}

}  // namespace

ReproduceSummary RunReproduction(const ReproduceOptions& options) {
  const auto start = Clock::now();
  if (options.out_dir.empty()) throw ConfigError("reproduce: no output folder");
  Communicator& comm = options.communicator != nullptr ? *options.communicator : ThisProcessOnly();
  const Config c = ReadConfig(options);
  const std::string dir = options.out_dir;
  std::vector<NamedInput> inputs = {{"--config", options.source}, {"finetune.config", c.finetune.GetString("config")}};
  if (const std::string train_config = c.base_training.GetString("config"); !train_config.empty()) {
    inputs.push_back({"base_training.config", train_config});
  } else {
    inputs.push_back({"base_policy", c.base_policy});
  }
  CheckOutputFolder(dir, inputs, kReproductionNames);
  StageRunner stages(dir, comm);
  if (comm.Rank() == 0) SaveYamlFile(options.config, dir + "/config.yaml");

  // Base policy.
  std::string base_policy = c.base_policy, base_key;
  if (const std::string train_config = c.base_training.GetString("config"); !train_config.empty()) {
    YAML::Node config = LoadYamlFile(train_config);
    ApplyOverrides(config, c.base_training.GetStrings("set"));
    base_policy = dir + "/base/policy.h5";
    base_key = stages.Run("base", Hash("base " + YAML::Dump(config)), dir + "/base", true, [&](bool resume) {
      TrainStageOptions train;
      train.registry = c.registry;
      train.config = config;
      train.source = train_config;
      train.run_dir = dir + "/base";
      train.resume = resume;
      RunTrainStage(train);
    });
  } else {
    base_key = Hash("policy " + FileBytes(base_policy));
  }
  const std::string criteria_text = YAML::Dump(YAML::Node(c.criteria));
  const std::string env_text = c.environment.name + " " + YAML::Dump(c.environment.params);

  // The datasets: episodes of the base policy labelled by every criterion, in DIR/<name>; the
  // stage's key is that of the base policy, the environment, the criteria and `settings`.
  auto dataset_stage = [&](const std::string& name, const Params& settings) {
    const std::string folder = dir + "/" + name;
    return stages.Run(name, Hash(name + " " + base_key + env_text + criteria_text + YAML::Dump(settings.Yaml())), folder,
                      false, [&](bool) {
                        CollectAndLabel(c, base_policy, folder, settings.GetInt("episodes"),
                                        static_cast<uint64_t>(settings.GetInt("seed")), false);
                      });
  };
  const std::string dataset_key = dataset_stage("dataset", c.dataset);
  // The fine-tuning models' own dataset, when they have one (more episodes than the tables' models).
  const std::string finetune_dataset_dir = dir + (c.HasFinetuneDataset() ? "/finetune_dataset" : "/dataset");
  const std::string finetune_dataset_key =
      c.HasFinetuneDataset() ? dataset_stage("finetune_dataset", c.finetune_dataset) : dataset_key;

  // Reward models, independent of one another.
  std::map<std::string, std::string> reward_keys;  // criterion -> key of the fine-tuning model
  std::vector<Stage> reward_stages;
  for (const Cell& cell : c.cells) {
    const YAML::Node params = Section(c.model_params, cell.model);
    const std::string folder = dir + "/reward/" + cell.Name();
    const bool for_finetuning = cell.level == "agent" && cell.model == c.FirstModel() && cell.noise == 0 &&
                                cell.finetune == c.separate_finetune_models;
    const Params& training = cell.finetune ? c.finetune_training : cell.level == "team" ? c.team_training : c.training;
    const std::string data = cell.finetune ? finetune_dataset_dir : dir + "/dataset";
    const std::string key = Hash("reward " + (cell.finetune ? finetune_dataset_key : dataset_key) + cell.Name() +
                                 YAML::Dump(params) + YAML::Dump(training.Yaml()));
    reward_stages.push_back({"reward/" + cell.Name(), key, folder, false,
                             [data, &training, cell, params, folder, registry = c.registry](bool) {
          FitRewardOptions fit = FitOptions(registry, data, cell.criterion, cell.model, params, cell.level, training, folder);
          fit.training.noise = cell.noise / 100.0;
          Log().info("{}", FitRewardStage(fit).BriefReport());
        }});
    if (for_finetuning) reward_keys[cell.criterion] = key;
  }
  stages.RunIndependent(reward_stages);
  if (c.distil_online) {
    // Fine-tuning's online reward: each fine-tuning model distilled into the smaller one.
    std::vector<Stage> online_stages;
    const YAML::Node params = c.OnlineModelParams();
    for (const auto& criterion : c.criteria) {
      const std::string data = c.FinetuneCell(criterion).finetune ? finetune_dataset_dir : dir + "/dataset";
      const std::string key = Hash("online " + reward_keys.at(criterion) + YAML::Dump(params) + YAML::Dump(c.online_training.Yaml()));
      const std::string folder = c.OnlineFolder(dir, criterion);
      online_stages.push_back({"reward/" + fs::path(folder).filename().string(), key, folder, false,
                               [&c, &dir, data, criterion, params, folder](bool) {
                                 FitRewardOptions fit = FitOptions(c.registry, data, criterion, c.FirstModel(), params,
                                                                   "agent", c.online_training, folder);
                                 fit.distill_from = c.TeacherPath(dir, criterion);
                                 Log().info("{}", FitRewardStage(fit).BriefReport());
                               }});
      reward_keys[criterion] = key;
    }
    stages.RunIndependent(online_stages);
  }

  // The training runs, independent of one another: the control and speed reference (the same
  // training without a learned reward), fine-tuning per criterion and seed, the lambda sweep.
  std::vector<Stage> runs;
  const auto seeds = c.finetune.GetInts("seeds");
  {
    const YAML::Node config = RunConfig(c, "reference", seeds.front(), {});
    runs.push_back({"reference", Hash("reference " + base_key + YAML::Dump(config)), dir + "/reference", true,
                    [&c, &dir, &base_policy, config](bool resume) {
      TrainStageOptions train;
      train.registry = c.registry;
      train.config = config;
      train.source = c.finetune.GetString("config");
      train.run_dir = dir + "/reference";
      train.resume = resume;
      train.init_policy = base_policy;
      RunTrainStage(train);
    }});
  }

  auto finetune = [&](const std::string& name, const std::string& criterion, double lambda, int64_t seed,
                      const std::vector<std::string>& extra) {
    YAML::Node config = RunConfig(c, name, seed, extra);
    config["finetune"] = YAML::Node(YAML::NodeType::Map);
    config["finetune"]["lambda"] = lambda;
    // Written only when not the default, so that the runs of configs without it keep their keys.
    if (c.finetune.GetString("delivery") != "terminal") {
      config["finetune"]["delivery"] = c.finetune.GetString("delivery");
      config["finetune"]["discount"] = c.finetune.GetDouble("discount");
    }
    // The inputs enter the key by their own keys, not by their paths, so that a moved or copied
    // folder is still recognised as finished.
    const std::string key = Hash("finetune " + base_key + reward_keys.at(criterion) + YAML::Dump(config));
    config["finetune"]["policy"] = base_policy;
    config["finetune"]["reward_model"] = c.RewardModelPath(dir, criterion);
    const std::string folder = dir + "/" + name;
    runs.push_back({name, key, folder, true,
                    [&c, config, folder](bool resume) {
                      FinetuneOptions ft;
                      ft.registry = c.registry;
                      ft.config = config;
                      ft.source = c.finetune.GetString("config");
                      ft.run_dir = folder;
                      ft.resume = resume;
                      RunFinetuneStage(ft);
                    }});
  };
  for (const auto& criterion : c.criteria) {
    for (const int64_t seed : seeds) {
      finetune("finetune/" + criterion + "_seed" + std::to_string(seed), criterion, c.lambdas.at(criterion), seed, {});
    }
  }
  for (const auto& criterion : c.sweep.GetStrings("criteria")) {
    for (const double lambda : c.sweep.GetDoubles("lambdas")) {
      for (const int64_t seed : c.sweep.GetInts("seeds")) {
        finetune(fmt::format("sweep/{}_lambda{}_seed{}", criterion, lambda, seed), criterion, lambda, seed,
                 c.sweep.GetStrings("set"));
      }
    }
  }
  stages.RunIndependent(runs);

  // Table IV: evaluation episodes of the base policy, scored by each criterion's reward model.
  std::string models_key;
  for (const auto& [criterion, key] : reward_keys) models_key += key;
  stages.Run("correlation", Hash("correlation " + base_key + models_key + env_text + YAML::Dump(c.correlation.Yaml())),
             dir + "/correlation", false, [&](bool) {
               CollectAndLabel(c, base_policy, dir + "/correlation", c.correlation.GetInt("episodes"),
                               static_cast<uint64_t>(c.correlation.GetInt("seed")), c.correlation.GetBool("greedy"));
               Json all = Json::array();
               for (const auto& criterion : c.criteria) all.push_back(CorrelationOf(c, dir, criterion));
               WriteFileAtomically(dir + "/correlation/correlations.json", all.dump(2) + "\n");
             });

  ReproduceSummary summary;
  summary.stages = stages.Timings();
  if (comm.Rank() > 0) return summary;  // rank 0 writes the report
  Json results = Json::object();
  std::string md = Report(c, dir, base_policy, summary.stages, results);
  summary.seconds = SecondsSince(start);
  md += fmt::format("Wall time of this invocation: {:.0f} s.\n", summary.seconds);
  results["seconds"] = summary.seconds;
  summary.report_path = dir + "/report.md";
  WriteFileAtomically(dir + "/results.json", results.dump(2) + "\n");
  WriteFileAtomically(summary.report_path, md);
  return summary;
}

}  // namespace prefmarl

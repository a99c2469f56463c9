#include "prefmarl/stages/train_stage.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include <fmt/format.h>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/plot.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/run.hpp"

namespace prefmarl {
namespace {

// What a training run writes besides RunDirectory's files.
const std::vector<std::string> kRunFiles = {"policy.h5", "evaluation.json", "learning_curve.svg", "report.md"};

// learning_curve.svg: the success rate of the training episodes against env steps, from
// metrics.csv (an algorithm whose metrics lack those columns gets no curve).
void WriteLearningCurve(const RunDirectory& run) {
  ChartOptions chart;
  chart.title = "Learning curve (success rate of the training episodes, sampled actions)";
  chart.x_label = "environment steps";
  chart.y_label = "success rate";
  chart.y_min = 0.0;
  chart.y_max = 1.0;
  try {
    WriteFileAtomically(run.File("learning_curve.svg"),
                        CsvLinePlotSvg(run.File("metrics.csv"), "env_steps", {"success_rate"}, chart));
  } catch (const FileError& e) {
    Log().warn("no learning curve: {}", e.what());
  }
}

void SavePolicy(Algorithm& algorithm, const std::string& path) {
  auto file = h5::File::Create(path);
  auto group = file.Root().CreateGroup("policy");
  auto policy = algorithm.CurrentPolicy();
  WriteComponentIdentity(group, *policy);
  policy->SaveState(group);
  file.Commit();
}

std::string Percent(double share) { return fmt::format("{:.1f}", 100.0 * share); }

// One row per (policy, actions) of the final evaluation: success and each criterion's satisfaction.
std::string EvaluationTable(const TrainStageSummary& s, const std::string& trained_label,
                            const std::string& baseline_label) {
  if (s.evaluations.empty()) return "";
  std::string table = "| policy | actions | success % |";
  std::string rule = "|---|---|---|";
  for (const auto& c : s.evaluations.front().criteria) {
    table += " " + c.evaluator + " % |";
    rule += "---|";
  }
  table += "\n" + rule + "\n";
  auto row = [&](const std::string& label, const PolicyEvaluation& e) {
    table += fmt::format("| {} | {} | {} |", label, e.greedy ? "greedy" : "sampled", Percent(e.outcome.SuccessRate()));
    for (const auto& c : e.criteria) table += fmt::format(" {} |", Percent(c.stats.satisfaction));
    table += "\n";
  };
  for (std::size_t k = 0; k < s.evaluations.size(); ++k) {
    if (k < s.baseline_evaluations.size()) row(baseline_label, s.baseline_evaluations[k]);
    row(trained_label, s.evaluations[k]);
  }
  return table;
}

// One row per criterion: its satisfaction under the baseline and the trained policy and the change,
// greedy then sampled, so that what training for one criterion did to the others shows at a glance.
std::string BeforeAndAfterTable(const TrainStageSummary& s, const std::string& trained_label,
                                const std::string& baseline_label) {
  if (s.evaluations.empty() || s.baseline_evaluations.size() != s.evaluations.size()) return "";
  std::string table = "| criterion |", rule = "|---|";
  for (const auto& e : s.evaluations) {
    const char* actions = e.greedy ? "greedy" : "sampled";
    table += fmt::format(" {} {} % | {} {} % | change |", baseline_label, actions, trained_label, actions);
    rule += "---|---|---|";
  }
  table += "\n" + rule + "\n";
  for (std::size_t j = 0; j < s.evaluations.front().criteria.size(); ++j) {
    table += "| " + s.evaluations.front().criteria[j].evaluator + " |";
    for (std::size_t k = 0; k < s.evaluations.size(); ++k) {
      const double before = s.baseline_evaluations[k].criteria[j].stats.satisfaction;
      const double after = s.evaluations[k].criteria[j].stats.satisfaction;
      table += fmt::format(" {} | {} | {:+.1f} |", Percent(before), Percent(after), 100.0 * (after - before));
    }
    table += "\n";
  }
  return table;
}

// What the algorithm is told, on every rank alike (`run_dir` made by rank 0).
TrainOptions TrainOptionsFrom(const Params& run_params, const std::string& run_dir, const TrainStageOptions& options,
                              Communicator& comm) {
  TrainOptions train;
  train.total_env_steps = run_params.GetInt("total_env_steps");
  train.run_dir = run_dir;
  train.checkpoint_interval = run_params.GetInt("checkpoint_interval");
  train.keep_checkpoints = run_params.GetInt("keep_checkpoints");
  train.resume = options.resume && !LatestCheckpoint(run_dir).empty();
  train.seed = static_cast<uint64_t>(run_params.GetInt("seed"));
  train.reward_hook = options.reward_hook;
  train.init_policy = options.init_policy;
  train.communicator = &comm;
  return train;
}

// " (did you mean 'total_env_step' at line 4?)" for a required key that `config` lacks: the key
// of `config` nearest to it among those not in `valid`, where a typo of it would be.
std::string NearMiss(const YAML::Node& config, const std::string& key, const std::vector<std::string>& valid) {
  std::vector<std::string> unknown;
  for (const auto& item : config) {
    if (item.first.IsScalar() && std::find(valid.begin(), valid.end(), item.first.Scalar()) == valid.end()) {
      unknown.push_back(item.first.Scalar());
    }
  }
  const std::string nearest = NearestName(key, unknown);
  if (nearest.empty()) return "";
  std::string origin;
  for (const auto& item : config) {
    if (item.first.IsScalar() && item.first.Scalar() == nearest) origin = Origin(item.first);
  }
  if (origin.empty()) return " (did you mean '" + nearest + "'?)";
  return " (did you mean '" + nearest + "'" + (origin.rfind("line ", 0) == 0 ? " at " : " in ") + origin + "?)";
}

// The files the run reads, for RunDirectory to record and a resume to check: every value of the
// resolved config that names a file (finetune.reward_model, algorithm.params.init_from, ...), then
// the starting and the baseline policy where no config key gave them.
void ConfigFiles(const YAML::Node& node, const std::string& key, std::vector<RunInput>& found) {
  if (node.IsMap()) {
    for (const auto& item : node) {
      const std::string child = item.first.as<std::string>();
      ConfigFiles(item.second, key.empty() ? child : key + "." + child, found);
    }
    return;
  }
  std::error_code ec;
  if (node.IsScalar() && !node.Scalar().empty() && std::filesystem::is_regular_file(node.Scalar(), ec)) {
    found.push_back({key, node.Scalar()});
  }
}

std::vector<RunInput> RunInputs(const YAML::Node& resolved, const TrainStageOptions& options) {
  std::vector<RunInput> inputs;
  const ParamSpecs run_keys = TrainConfigSpecs();  // the run's own scalars (name, runs_dir, ...) name no input
  for (const auto& item : resolved) {
    const std::string key = item.first.as<std::string>();
    const bool run_key = std::any_of(run_keys.begin(), run_keys.end(), [&](const ParamSpec& s) { return s.name == key; });
    if (!run_key) ConfigFiles(item.second, key, inputs);
  }
  const auto add = [&](const std::string& what, const std::string& path) {
    std::error_code ec;
    const bool known = std::any_of(inputs.begin(), inputs.end(), [&](const RunInput& i) { return i.path == path; });
    if (!path.empty() && !known && std::filesystem::is_regular_file(path, ec)) inputs.push_back({what, path});
  };
  add("init_policy", options.init_policy);
  add("baseline_policy", options.baseline_policy);
  return inputs;
}

}  // namespace

std::string TrainStageOptions::Validate() const {
  if (!config.IsMap()) return source + ": expected a mapping of key: value";
  if (!baseline_policy.empty() && baseline_label.empty()) {
    return "TrainStageOptions: baseline_label is empty; a baseline policy needs a name in the report";
  }
  return "";
}

ParamSpecs TrainConfigSpecs() {
  return {ParamSpec::String("name", "", "run folder name under runs_dir"),
          ParamSpec::String("runs_dir", "runs", "folder of the run folders"),
          ParamSpec::Int("seed", 0, "the one seed of the run").NonNegative(),
          ParamSpec::Int("total_env_steps", 0, "environment steps to train for (one step of one game)")
              .Positive()
              .Max(1e15),
          ParamSpec::Int("checkpoint_interval", 0, "env steps between checkpoints (0 = only at the end)")
              .NonNegative()
              .Max(1e15),
          ParamSpec::Int("keep_checkpoints", 3, "newest checkpoints kept, the final one among them (0 = all)")
              .NonNegative(),
          ParamSpec::String("log_level", "info", "log level of the run")
              .Choices({"trace", "debug", "info", "warn", "error", "off"})};
}

ParamSpecs TrainEvaluationSpecs() {
  return {ParamSpec::Int("episodes", 1000, "evaluation episodes (0 = none)").NonNegative(),
          ParamSpec::Int("seed", 20260000, "seed of the evaluation episodes").NonNegative(),
          ParamSpec::StringList("evaluators", {}, "criteria to score (evaluator names)")};
}

nlohmann::ordered_json TrainStageSummary::ToJson() const {
  nlohmann::ordered_json out = {{"run", run_dir},
                                {"env_steps", env_steps},
                                {"trained_env_steps", trained_env_steps},
                                {"train_seconds", train_seconds},
                                {"policy", policy_path},
                                {"phase_seconds", nlohmann::ordered_json::object()},
                                {"evaluations", nlohmann::ordered_json::array()}};
  for (const auto& [phase, seconds] : phase_seconds) out["phase_seconds"][phase] = seconds;
  for (const auto& e : evaluations) out["evaluations"].push_back(e.ToJson());
  if (!baseline_evaluations.empty()) {
    out["baseline_evaluations"] = nlohmann::ordered_json::array();
    for (const auto& e : baseline_evaluations) out["baseline_evaluations"].push_back(e.ToJson());
  }
  return out;
}

double EnvStepsPerSecond(const nlohmann::ordered_json& evaluation) {
  const double steps = evaluation.contains("trained_env_steps") ? evaluation["trained_env_steps"].get<double>()
                                                                : evaluation["env_steps"].get<double>();
  return steps / std::max(evaluation["train_seconds"].get<double>(), 1e-9);
}

std::string TrainStageSummary::BriefReport() const {
  std::string text = fmt::format("trained {} env steps in {:.1f} s ({:.0f} env steps/s)", trained_env_steps,
                                 train_seconds, trained_env_steps / std::max(train_seconds, 1e-9));
  if (!evaluations.empty()) text += "; " + evaluations.front().BriefReport();
  return text;
}

TrainStageSummary RunTrainStage(const TrainStageOptions& options) {
  const std::string& where = options.source;
  if (const std::string problem = options.Validate(); !problem.empty()) throw ConfigError(problem);
  const YAML::Node& config = options.config;
  // The scalar keys are declared parameters, so they get the same checks and messages as a
  // component's; the component sections are checked by their components.
  std::vector<std::string> sections = {"environment", "algorithm", "evaluation"};
  sections.insert(sections.end(), options.sections.begin(), options.sections.end());
  std::vector<std::string> valid_keys;
  for (const auto& spec : TrainConfigSpecs()) valid_keys.push_back(spec.name);
  valid_keys.insert(valid_keys.end(), sections.begin(), sections.end());
  for (const char* key : {"name", "seed", "total_env_steps"}) {
    if (!config[key].IsDefined()) throw ConfigError(where + ": missing '" + key + "'" + NearMiss(config, key, valid_keys));
  }
  CheckKeys(config, valid_keys, where);
  YAML::Node scalars(YAML::NodeType::Map);
  for (const auto& item : config) {
    const std::string key = item.first.as<std::string>();
    if (std::find(sections.begin(), sections.end(), key) == sections.end()) scalars[key] = item.second;
  }
  const Params run_params = Params::Resolve(TrainConfigSpecs(), scalars, where);
  const YAML::Node evaluation_given =
      config["evaluation"].IsDefined() ? config["evaluation"] : YAML::Node(YAML::NodeType::Map);
  const Params evaluation = Params::Resolve(TrainEvaluationSpecs(), evaluation_given, where + ": 'evaluation'");
  Communicator& comm = options.communicator != nullptr ? *options.communicator : ThisProcessOnly();
  // One progress log for the job: ranks > 0 say only what goes wrong.
  const std::string level = run_params.GetString("log_level");
  SetLogLevel(comm.Rank() > 0 && (level == "trace" || level == "debug" || level == "info") ? "warn" : level);
  const std::string name = run_params.GetString("name");
  // One folder name, so that the run lands in runs_dir and nowhere else.
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    throw ConfigError(where + ": 'name' is '" + name +
                      "'; a run name is one folder name (not empty, no '/', not '.' or '..')");
  }
  const std::string run_path =
      options.run_dir.empty() ? run_params.GetString("runs_dir") + "/" + name : options.run_dir;
  std::vector<NamedInput> inputs = options.inputs;
  inputs.insert(inputs.end(), {{"--config", where}, {"--policy", options.init_policy}, {"--policy", options.baseline_policy}});
  CheckOutputFolder(run_path, inputs, RunFolderNames(kRunFiles), options.run_dir.empty() ? "run folder" : "--out");
  const uint64_t seed = static_cast<uint64_t>(run_params.GetInt("seed"));
  const int64_t eval_episodes = evaluation.GetInt("episodes");

  Registry& registry = GivenOrLoaded(options.registry);
  std::vector<std::shared_ptr<Evaluator>> evaluators;
  for (const auto& evaluator : evaluation.GetStrings("evaluators")) {
    evaluators.push_back(registry.Create<Evaluator>(evaluator));
  }
  const ComponentChoice env_choice = ReadComponentChoice(config, "environment", where);
  const ComponentChoice algo_choice = ReadComponentChoice(config, "algorithm", where);
  auto env = registry.Create<Environment>(env_choice.name, env_choice.params);
  // The config's environment, with every default, is the job's; each rank steps its share of it.
  const Params env_params = env->ResolvedParams();
  if (comm.Size() > 1) {
    const EnvironmentBatch job = EnvironmentBatch::FromParams(env_params);
    const RankShare share = ShareOf(job.num_envs, comm.Rank(), comm.Size());
    if (share.count < 1) {
      throw ConfigError(where + ": 'environment.params.num_envs' is " + std::to_string(job.num_envs) + ", fewer than the " +
                        std::to_string(comm.Size()) + " ranks; every rank needs at least one game");
    }
    env = CreateEnvironment(registry, env_choice.name, env_choice.params,
                            {static_cast<int>(share.count), job.num_threads});
  }
  auto algorithm = registry.Create<Algorithm>(algo_choice.name, algo_choice.params);
  if (options.reward_hook) options.reward_hook->CheckEnvironment(*env);
  std::shared_ptr<Policy> baseline;
  if (!options.baseline_policy.empty()) baseline = MakePolicy(options.baseline_policy, registry);

  // Save the resolved config: every default written out, so the folder alone repeats the run.
  YAML::Node resolved = YAML::Clone(run_params.Yaml());
  resolved["evaluation"] = YAML::Clone(evaluation.Yaml());
  resolved["environment"] = YAML::Node(YAML::NodeType::Map);
  resolved["environment"]["name"] = env_choice.name;
  resolved["environment"]["params"] = YAML::Clone(env_params.Yaml());
  resolved["algorithm"] = YAML::Node(YAML::NodeType::Map);
  resolved["algorithm"]["name"] = algo_choice.name;
  resolved["algorithm"]["params"] = YAML::Clone(algorithm->ResolvedParams().Yaml());
  for (const auto& section : options.sections) {
    if (config[section].IsDefined()) resolved[section] = YAML::Clone(config[section]);
  }
  // Rank 0 makes (or checks) the folder before any rank reads it.
  std::optional<RunDirectory> run_folder;
  if (comm.Rank() == 0) run_folder = RunDirectory::Open(run_path, resolved, options.resume, RunInputs(resolved, options));
  comm.Barrier();
  const int64_t total = run_params.GetInt("total_env_steps");
  if (comm.Rank() > 0) {
    TrainOptions train = TrainOptionsFrom(run_params, run_path, options, comm);
    const TrainSummary trained = algorithm->Train(*env, train);
    TrainStageSummary summary;
    summary.run_dir = run_path;
    summary.env_steps = trained.env_steps;
    summary.trained_env_steps = trained.trained_env_steps;
    summary.train_seconds = trained.seconds;
    summary.phase_seconds = trained.phase_seconds;
    return summary;
  }
  const RunDirectory& run = *run_folder;
  Log().info("run {}: {} on {} for {} env steps (seed {})", run.Root(), algo_choice.name, env_choice.name, total, seed);
  if (!options.report_notes.empty()) Log().info("{}", options.report_notes);

  const TrainOptions train = TrainOptionsFrom(run_params, run.Root(), options, comm);
  const TrainSummary trained = algorithm->Train(*env, train);

  TrainStageSummary summary;
  summary.run_dir = run.Root();
  summary.policy_path = run.File("policy.h5");
  summary.env_steps = trained.env_steps;
  summary.trained_env_steps = trained.trained_env_steps;
  summary.train_seconds = trained.seconds;
  summary.phase_seconds = trained.phase_seconds;
  SavePolicy(*algorithm, summary.policy_path);
  Log().info("done: {} env steps in {:.1f} s; final policy {}", trained.env_steps, trained.seconds, summary.policy_path);

  // Score the final policy (and the baseline) on a fixed evaluation set, greedy (the reported
  // figure) and sampled.
  if (eval_episodes > 0) {
    for (bool greedy : {true, false}) {
      PolicyEvaluationOptions eval;
      eval.episodes = eval_episodes;
      eval.seed = static_cast<uint64_t>(evaluation.GetInt("seed"));
      eval.greedy = greedy;
      eval.evaluators = evaluators;
      summary.evaluations.push_back(EvaluatePolicy(*env, *algorithm->CurrentPolicy(), eval));
      Log().info("evaluation: {}", summary.evaluations.back().BriefReport());
      if (baseline) {
        summary.baseline_evaluations.push_back(EvaluatePolicy(*env, *baseline, eval));
        Log().info("{}: {}", options.baseline_label, summary.baseline_evaluations.back().BriefReport());
      }
    }
  }
  WriteFileAtomically(run.File("evaluation.json"), summary.ToJson().dump(2) + "\n");
  WriteLearningCurve(run);
  std::string report = fmt::format(
      "# Run {}\n\nTrained {} env steps in {:.0f} s ({:.0f} env steps/s) with `{}` on `{}`, seed {}. Config: "
      "`config.yaml`; curve: `learning_curve.svg`; figures: `evaluation.json`.\n\n",
      name, trained.env_steps, trained.seconds, trained.trained_env_steps / std::max(trained.seconds, 1e-9),
      algo_choice.name, env_choice.name, seed);
  if (!options.report_notes.empty()) report += options.report_notes + "\n\n";
  if (!summary.phase_seconds.empty()) {
    double total = 0.0;
    for (const auto& phase : summary.phase_seconds) total += phase.second;
    report += "Time by phase:";
    for (const auto& [phase, seconds] : summary.phase_seconds) {
      report += fmt::format(" {} {:.1f} s ({:.0f} %);", phase, seconds, 100.0 * seconds / std::max(total, 1e-9));
    }
    report.back() = '.';
    report += "\n\n";
  }
  if (!summary.evaluations.empty()) {
    report += fmt::format("Evaluation: {} episodes from seed {}.\n\n", eval_episodes, evaluation.GetInt("seed"));
    report += EvaluationTable(summary, "trained", options.baseline_label);
    report += "\n";
    const std::string before_and_after = BeforeAndAfterTable(summary, "trained", options.baseline_label);
    if (!before_and_after.empty()) {
      report += "Every criterion's satisfaction before and after (change in percentage points):\n\n" + before_and_after + "\n";
    }
    for (const auto& e : summary.evaluations) report += "- " + e.BriefReport() + "\n";
  }
  WriteFileAtomically(run.File("report.md"), report);
  return summary;
}

}  // namespace prefmarl

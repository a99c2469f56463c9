// The fit-reward stage: load, train, score, and write a run folder a person can open.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <type_traits>
#include <variant>

#include <fmt/format.h>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/plot.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/run.hpp"
#include "prefmarl/core/stopwatch.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"
#include "prefmarl/reward/reward_training.hpp"

namespace prefmarl {
namespace {

// What fit-reward writes besides RunDirectory's files; report.md last, so it marks a finished run.
const std::vector<std::string> kRunFiles = {"reward_model.h5", "summary.json", "learning_curve.svg",
                                            "reward_histogram.svg", "report.md"};

// metrics.csv's columns; member only for an ensemble, heldout_accuracy only with the
// heldout_curve diagnostic.
std::vector<std::string> MetricColumns(bool ensemble, bool heldout_curve, bool distilled) {
  std::vector<std::string> columns = distilled ? std::vector<std::string>{"epoch", "train_mse", "validation_mse", "validation_nll", "validation_accuracy"}
                                               : std::vector<std::string>{"epoch", "train_nll", "validation_nll", "validation_accuracy"};
  if (ensemble) columns.insert(columns.begin(), "member");
  if (heldout_curve) columns.push_back("heldout_accuracy");
  columns.insert(columns.end(), {"learning_rate", "seconds"});
  return columns;
}

std::string Percent(double x) { return fmt::format("{:.2f} %", 100.0 * x); }

// Where the optimum's NLL above 0 comes from: the pairs inside preference cycles.
std::string CyclesSentence(const PairOptimum& optimum) {
  if (optimum.pairs_in_cycles == 0) {
    return fmt::format("the {} pairs hold no preference cycles, so all of them can be fitted with NLL -> 0", optimum.pairs);
  }
  return fmt::format("{} of the {} pairs lie in {} preference cycles, the rest can be fitted with NLL -> 0",
                     optimum.pairs_in_cycles, optimum.pairs, optimum.groups);
}

// An ensemble's part of report.md: what the figures above are, and each member's held-out figures.
std::string EnsembleLines(const FitRewardSummary& summary, bool bootstrap) {
  if (summary.members.empty()) return "";
  std::string text = fmt::format(
      "- **Ensemble of {} members**{} (member k trained with seed + k): the held-out figures and the scale above are "
      "the members' mean's; counts, epochs and NLLs are member 0's (metrics.csv has every member's epochs).\n",
      summary.members.size(), bootstrap ? ", each on a bootstrap resample of the training episodes" : "");
  for (std::size_t k = 0; k < summary.members.size(); ++k) {
    const RewardTrainingSummary& m = summary.members[k];
    text += fmt::format("  - member {}: held-out accuracy {} (NLL {:.4f}), best epoch {} of {}, {} training pairs, {:.1f} s\n",
                        k, Percent(m.heldout.accuracy), m.heldout.nll, m.best_epoch, m.epochs, m.train_pairs, m.seconds);
  }
  return text;
}

// One training option: its declaration (name, default, doc, range) and the member it sets. The
// declaration's type is the member's and its default the member's initial value, so that adding an
// option is one row of TrainingOptions().
using TrainingMember = std::variant<int RewardTrainingOptions::*, double RewardTrainingOptions::*,
                                    bool RewardTrainingOptions::*>;
struct TrainingOption {
  TrainingMember member;
  ParamSpec spec;
};

ParamSpec SpecOf(int RewardTrainingOptions::*member, std::string name, std::string doc) {
  return ParamSpec::Int(std::move(name), RewardTrainingOptions{}.*member, std::move(doc));
}
ParamSpec SpecOf(double RewardTrainingOptions::*member, std::string name, std::string doc) {
  return ParamSpec::Double(std::move(name), RewardTrainingOptions{}.*member, std::move(doc));
}
ParamSpec SpecOf(bool RewardTrainingOptions::*member, std::string name, std::string doc) {
  return ParamSpec::Bool(std::move(name), RewardTrainingOptions{}.*member, std::move(doc));
}

// A row of the table; `bounds` adds the range to the declaration.
template <typename T>
TrainingOption Option(T RewardTrainingOptions::*member, std::string name, std::string doc,
                      const std::function<void(ParamSpec&)>& bounds = {}) {
  TrainingOption option{member, SpecOf(member, std::move(name), std::move(doc))};
  if (bounds) bounds(option.spec);
  return option;
}

// The training options `fit-reward --set` accepts, in the order config.yaml records them.
const std::vector<TrainingOption>& TrainingOptions() {
  using O = RewardTrainingOptions;
  static const std::vector<TrainingOption> options = {
      Option(&O::max_epochs, "max_epochs", "upper bound on passes over the training pairs",
             [](ParamSpec& s) { s.Min(1); }),
      Option(&O::patience, "patience", "epochs without a lower validation NLL before stopping",
             [](ParamSpec& s) { s.Min(1); }),
      Option(&O::min_steps, "min_steps",
             "at least this many gradient steps: a small training set gets more epochs (and patience) than "
             "max_epochs (0 = no floor)",
             [](ParamSpec& s) { s.NonNegative(); }),
      Option(&O::batch_episodes, "batch_episodes", "episodes per gradient step (team level: half as many pairs)",
             [](ParamSpec& s) { s.Min(2); }),
      Option(&O::learning_rate, "learning_rate", "Adam step size at the start", [](ParamSpec& s) { s.Positive(); }),
      Option(&O::final_lr_fraction, "final_lr_fraction", "learning rate at the end, as a fraction",
             [](ParamSpec& s) { s.Positive().Max(1.0); }),
      Option(&O::scale_warmup_epochs, "scale_warmup_epochs",
             "epochs over which the model's per-parameter learning-rate scales grow from 1 to their value (0 = at "
             "once)",
             [](ParamSpec& s) { s.NonNegative(); }),
      Option(&O::max_grad_norm, "max_grad_norm", "global-norm gradient clipping (0 = none)",
             [](ParamSpec& s) { s.NonNegative(); }),
      Option(&O::label_smoothing, "label_smoothing",
             "each training pair counts as 1 - this sure, so margins stop growing at log((1 - eps) / eps) (0 = the "
             "plain Bradley-Terry loss)",
             [](ParamSpec& s) { s.NonNegative().Max(0.49); }),
      Option(&O::cross_episode_weight, "cross_episode_weight",
             "agent level: weight of the Bradley-Terry term over (good, poor) agents of different episodes of a "
             "batch (0 = within-episode pairs only)",
             [](ParamSpec& s) { s.NonNegative().Max(100.0); }),
      Option(&O::weight_average, "weight_average",
             "per-step decay of a moving average of the weights that validation scores and the model keeps (0 = "
             "the weights as trained)",
             [](ParamSpec& s) { s.NonNegative().Max(kMaxWeightAverage); }),
      Option(&O::validation_fraction, "validation_fraction", "share of the training split held back for early stopping",
             [](ParamSpec& s) { s.Positive().Max(0.5); }),
      Option(&O::threads, "threads", "threads of the NN core (0 = the process's share of its cores)",
             [](ParamSpec& s) { s.NonNegative(); }),
      Option(&O::augment, "augment", "score training episodes through random symmetries of the game the model declares"),
      Option(&O::heldout_curve, "heldout_curve",
             "also score the held-out split after every epoch (metrics.csv's heldout_accuracy; a diagnostic, never "
             "what chooses the epoch)"),
      Option(&O::ensemble, "ensemble", "members of a reward-model ensemble, each with its own seed (1 = one model)",
             [](ParamSpec& s) { s.Min(1); }),
      Option(&O::bootstrap, "bootstrap", "train (each member) on a bootstrap resample of the training episodes")};
  return options;
}

}  // namespace

ParamSpecs RewardTrainingSpecs() {
  ParamSpecs specs;
  for (const TrainingOption& option : TrainingOptions()) specs.push_back(option.spec);
  return specs;
}

RewardTrainingOptions RewardTrainingOptionsFrom(const Params& p) {
  RewardTrainingOptions o;
  for (const TrainingOption& option : TrainingOptions()) {
    const std::string& name = option.spec.name;
    std::visit(
        [&](auto member) {
          using T = std::remove_reference_t<decltype(o.*member)>;
          if constexpr (std::is_same_v<T, int>) {
            o.*member = static_cast<int>(p.GetInt(name));
          } else if constexpr (std::is_same_v<T, double>) {
            o.*member = p.GetDouble(name);
          } else {
            o.*member = p.GetBool(name);
          }
        },
        option.member);
  }
  return o;
}

YAML::Node RewardTrainingOptionsYaml(const RewardTrainingOptions& o) {
  YAML::Node node(YAML::NodeType::Map);
  for (const TrainingOption& option : TrainingOptions()) {
    std::visit([&](auto member) { node[option.spec.name] = o.*member; }, option.member);
  }
  return node;
}

std::string FitRewardSummary::BriefReport() const {
  std::string text = fmt::format("{} on '{}': {}", model_path, criterion, training.BriefReport());
  if (!members.empty()) {
    text += fmt::format(" (ensemble of {}; members' held-out accuracy", members.size());
    for (std::size_t k = 0; k < members.size(); ++k) {
      text += fmt::format("{} {:.2f} %", k == 0 ? "" : ",", 100.0 * members[k].heldout.accuracy);
    }
    text += ")";
  }
  return text;
}

nlohmann::ordered_json FitRewardSummary::MembersJson() const {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < members.size(); ++k) {
    const RewardTrainingSummary& m = members[k];
    out.push_back({{"member", k},
                   {"best_epoch", m.best_epoch},
                   {"epochs", m.epochs},
                   {"train_pairs", m.train_pairs},
                   {"heldout_accuracy", m.heldout.accuracy},
                   {"heldout_nll", m.heldout.nll},
                   {"reward_mean", m.scale.mean},
                   {"reward_std", m.scale.std},
                   {"seconds", m.seconds}});
  }
  return out;
}

FitRewardSummary FitRewardStage(const FitRewardOptions& options) {
  std::string error;
  if (!options.training.IsValid(&error)) throw ConfigError("fit-reward: " + error);
  if (options.out_dir.empty()) throw ConfigError("fit-reward: no output folder (--out)");
  const bool distilled = !options.distill_from.empty();
  std::vector<NamedInput> inputs = {{"--episodes", options.episodes_path}, {"--labels", options.labels_path}};
  if (distilled) inputs.push_back({"--distill-from", options.distill_from});
  CheckOutputFolder(options.out_dir, inputs, RunFolderNames(kRunFiles));
  std::error_code ec;
  const bool has_run = std::filesystem::exists(options.out_dir + "/config.yaml", ec);
  if (has_run && std::filesystem::exists(options.out_dir + "/report.md", ec)) {
    throw ConfigError("fit-reward: " + options.out_dir + " already holds a run, finished (report.md); choose another --out");
  }
  if (has_run && !options.resume) {
    throw ConfigError("fit-reward: " + options.out_dir + " already holds a run, unfinished (config.yaml but no report.md: "
                      "it was stopped or failed); pass --resume to fit it again from the start with the same settings, "
                      "or choose another --out");
  }
  if (!has_run && options.resume) {
    throw ConfigError("fit-reward: --resume needs an unfinished run in " + options.out_dir + " (config.yaml); there is none");
  }
  // Everything that can be checked is checked before the folder exists.
  Registry& registry = GivenOrLoaded(options.registry);
  const YAML::Node model_params = options.model_params ? options.model_params : YAML::Node(YAML::NodeType::Map);
  const int members = options.training.ensemble;
  std::shared_ptr<RewardEnsemble> ensemble;
  std::shared_ptr<RewardModel> model;
  if (members > 1) {
    ensemble = std::make_shared<RewardEnsemble>(registry, options.model, model_params, members);
    model = ensemble;
  } else {
    model = registry.Create<RewardModel>(options.model, model_params);
  }
  RewardTrainingOptions training = options.training;
  training.level = options.level.empty() ? model->DefaultLevel() : FeedbackLevelFromString(options.level);
  std::shared_ptr<RewardModel> teacher;
  if (distilled) {
    if (members > 1 || training.bootstrap || training.level != FeedbackLevel::kAgent) {
      throw ConfigError(fmt::format("fit-reward: --distill-from fits one model to the teacher's per-agent rewards of "
                                    "every training episode, at the agent level; got ensemble {}, bootstrap {}, level {}",
                                    members, training.bootstrap, ToString(training.level)));
    }
    if (!std::filesystem::is_regular_file(options.distill_from)) {
      throw ConfigError("fit-reward: --distill-from '" + options.distill_from + "' is not a file (a reward model, .h5)");
    }
    teacher = RewardModel::Load(options.distill_from, registry);
  }
  LabelFileRecords labels = ReadAnyLabelFile(options.labels_path);
  if (labels.agent.empty() && labels.team.empty()) {
    throw ConfigError("fit-reward: " + options.labels_path + " holds no label records");
  }
  // A person's team-level records are pairs already: they are used as given, at the team level.
  if (!labels.team.empty() && training.level != FeedbackLevel::kTeam) {
    throw ConfigError("fit-reward: " + options.labels_path + " holds team-level records (which of two episodes did "
                      "better), which train at the team level only; add --level team");
  }
  const auto load_start = Clock::now();
  const RewardData data =
      labels.team.empty()
          ? LoadRewardData(options.episodes_path, options.labels_path, std::move(labels.agent), *model, training.seed)
          : LoadRewardData(options.episodes_path, options.labels_path, std::move(labels.team), *model, training.seed);
  const std::vector<std::vector<float>> targets = distilled ? DistillationTargets(*teacher, data) : std::vector<std::vector<float>>{};
  teacher.reset();
  const double load_seconds = Seconds(load_start);

  YAML::Node config(YAML::NodeType::Map);
  config["episodes"] = options.episodes_path;
  config["dataset"] = data.dataset;
  config["labels"] = options.labels_path;
  config["criterion"] = data.criterion;
  config["model"] = YAML::Node(YAML::NodeType::Map);
  config["model"]["name"] = options.model;
  config["model"]["params"] = YAML::Clone(model->ResolvedParams().Yaml());
  config["feedback_level"] = ToString(training.level);
  config["noise"] = training.noise;
  config["seed"] = training.seed;
  config["training"] = RewardTrainingOptionsYaml(training);
  std::vector<RunInput> recorded_inputs = {{"episodes", options.episodes_path}, {"labels", options.labels_path}};
  if (distilled) {
    config["distill_from"] = options.distill_from;
    recorded_inputs.push_back({"distill_from", options.distill_from});
  }
  const RunDirectory run = RunDirectory::Open(options.out_dir, config, options.resume, recorded_inputs);
  Log().info("fit-reward: {}{} ({} parameters) on {} episodes of '{}' from {}, {}-level pairs, noise {:g} %; features {:.1f} MB, "
             "loaded in {:.1f} s",
             options.model, ensemble ? fmt::format(", an ensemble of {}{}", members, training.bootstrap ? " on bootstrap resamples" : "") : "",
             model->Network().NumParameters(), data.episodes.size(), data.criterion,
             options.episodes_path, ToString(training.level), 100.0 * training.noise, data.FeatureBytes() / 1e6,
             load_seconds);

  if (distilled) Log().info("fit-reward: distilling {} (its standardised rewards of these episodes)", options.distill_from);
  const std::vector<std::string> columns = MetricColumns(ensemble != nullptr, training.heldout_curve, distilled);
  MetricsCsv metrics(run.File("metrics.csv"), columns);
  const auto train_start = Clock::now();
  training.on_epoch = [&](const nlohmann::ordered_json& row) {
    std::vector<double> values;
    for (const auto& column : columns) values.push_back(row[column].get<double>());
    metrics.Write(values);
    const int epoch = row["epoch"], max_epochs = row["max_epochs"];
    // An ensemble's members train one after another: epochs so far and at most left over all of them.
    const int member_index = row.contains("member") ? row["member"].get<int>() : 0;
    const int epochs_so_far = member_index * max_epochs + epoch;
    const double per_epoch = Seconds(train_start) / epochs_so_far;
    const std::string heldout = row.contains("heldout_accuracy") ? " | held-out accuracy " + Percent(row["heldout_accuracy"]) : "";
    const std::string member = row.contains("member") ? fmt::format("member {} of {} | ", member_index, members) : "";
    const std::string losses = distilled ? fmt::format("train MSE {:.4f} | validation MSE {:.4f}, NLL {:.4f}", row["train_mse"].get<double>(),
                                                       row["validation_mse"].get<double>(), row["validation_nll"].get<double>())
                                         : fmt::format("train NLL {:.4f} | validation NLL {:.4f}", row["train_nll"].get<double>(),
                                                       row["validation_nll"].get<double>());
    Log().info("{}epoch {:>3}/{} | {}, accuracy {}{} | {:.1f} s/epoch, at most {:.0f} s left", member, epoch, max_epochs,
               losses, Percent(row["validation_accuracy"]), heldout, per_epoch,
               per_epoch * (static_cast<double>(std::max(1, members)) * max_epochs - epochs_so_far));
  };
  FitRewardSummary summary;
  if (ensemble) {
    RewardEnsembleSummary fitted = TrainRewardEnsemble(*ensemble, data, training);
    summary.training = std::move(fitted.ensemble);
    summary.members = std::move(fitted.members);
  } else {
    summary.training = TrainRewardModel(*model, data, training, distilled ? &targets : nullptr);
  }
  summary.scores = ScoreRewards(data, summary.training.rewards);
  summary.optimum = BradleyTerryOptimum(summary.training.training_pairs);
  summary.criterion = data.criterion;
  summary.parameters = model->Network().NumParameters();
  summary.feature_bytes = data.FeatureBytes();
  summary.load_seconds = load_seconds;
  summary.model_path = run.File("reward_model.h5");
  std::vector<std::pair<std::string, std::string>> metadata = {{"episodes", options.episodes_path},
                                                 {"dataset", data.dataset},
                                                 {"criterion", data.criterion},
                                                 {"feedback_level", ToString(training.level)}};
  if (distilled) metadata.emplace_back("distilled_from", options.distill_from);
  model->Save(summary.model_path, metadata);

  nlohmann::ordered_json json = summary.training.ToJson();
  json["criterion"] = data.criterion;
  json["model"] = options.model;
  json["parameters"] = summary.parameters;
  json["load_seconds"] = load_seconds;
  json["optimum_train_nll"] = summary.optimum.mean_nll;
  json["optimum_pairs_in_cycles"] = summary.optimum.pairs_in_cycles;
  json["heldout_reward_mean"] = summary.scores.ToJson(data, false)["heldout_reward_mean"];
  if (distilled) json["distilled_from"] = options.distill_from;
  if (ensemble) {
    json["ensemble"] = members;
    json["bootstrap"] = training.bootstrap;
    json["members"] = summary.MembersJson();
  }
  WriteFileAtomically(run.File("summary.json"), json.dump(2) + "\n");

  ChartOptions curve;
  curve.title = distilled ? "Squared error to the teacher per epoch" : "Bradley-Terry NLL per epoch";
  curve.x_label = "epoch";
  curve.y_label = distilled ? "mean squared error per agent (teacher's sd units)" : "mean NLL per pair";
  // An ensemble's metrics.csv holds every member's epochs (its member column): no one curve.
  try {
    if (!ensemble) {
      WriteFileAtomically(run.File("learning_curve.svg"),
                          CsvLinePlotSvg(run.File("metrics.csv"), "epoch",
                                         distilled ? std::vector<std::string>{"train_mse", "validation_mse"}
                                                   : std::vector<std::string>{"train_nll", "validation_nll"},
                                         curve));
    }
  } catch (const FileError& e) {
    Log().warn("no learning curve: {}", e.what());
  }
  // The environment's word for its learning agents (EpisodeStyle::learning_agent), as its pictures name them.
  const std::string agent = RecordedStyle(registry, model->Inputs().environment, "").learning_agent;
  ChartOptions histogram;
  histogram.title = fmt::format("Predicted reward of held-out {}s, '{}', {}-level", agent, data.criterion, ToString(training.level));
  histogram.x_label = "R (raw)";
  histogram.y_label = "share of " + agent + "s";
  const std::vector<Sample> samples = {{"good", summary.scores.heldout_good_rewards},
                                       {"poor", summary.scores.heldout_poor_rewards}};
  // Team-level records give no agent a verdict: there is nothing to split into good and poor.
  const bool given_pairs = !data.given_pairs.empty();
  if (!given_pairs) WriteFileAtomically(run.File("reward_histogram.svg"), HistogramSvg(samples, histogram));

  const RewardTrainingSummary& t = summary.training;
  std::string report = fmt::format(
      "# Reward model `{}` on `{}`\n\n"
      "- Data: {} ({} labelled episodes), labels {}; {}-level pairs, noise {:g} % ({} flipped).\n"
      "- Episodes: {} training, {} validation (early stopping), {} held out (the fixed 20 %).\n"
      "- Pairs: {} training, {} validation, {} held-out {}.\n"
      "- Network: {} parameters; trained {} epochs (best {}), {:.1f} s ({:.0f} episodes/s), data loaded in {:.1f} s.\n"
      "- **Held-out accuracy {}** (NLL {:.4f}); training NLL {:.4f}, validation NLL {:.4f}.\n"
      "- Predicted reward over the training split: mean {:.4f}, std {:.4f} (fine-tuning standardises with these).\n"
      "- Bradley-Terry optimum on the training pairs (one free score per {}, Ceres): mean NLL {:.4f}, against the "
      "network's {:.4f}; {}.\n{}{}\n"
      "Files: `reward_model.h5`, `metrics.csv`, {}{}`summary.json`, `config.yaml`.\n",
      options.model, data.criterion, options.episodes_path, data.episodes.size(), options.labels_path,
      ToString(t.level), 100.0 * t.noise, t.flipped, t.train_episodes, t.validation_episodes, t.heldout_episodes,
      t.train_pairs, t.validation_pairs, t.heldout.pairs,
      given_pairs ? "team-level (the given pairs of held-out episodes)" : "agent-level", summary.parameters, t.epochs, t.best_epoch, t.seconds,
      t.episodes_per_second, load_seconds, Percent(t.heldout.accuracy), t.heldout.nll, t.train_nll, t.validation_nll,
      t.scale.mean, t.scale.std, t.level == FeedbackLevel::kAgent ? agent + " of an episode" : "team (episode)",
      summary.optimum.mean_nll, t.train_nll, CyclesSentence(summary.optimum), EnsembleLines(summary, training.bootstrap),
      distilled ? fmt::format("- **Distilled from `{}`**: fitted by least squares to its rewards, standardised with its scale, "
                              "of every training episode, instead of to the labels (which chose the split and score it): "
                              "mean squared error {:.4f} (training) and {:.4f} (validation) in the teacher's sd units.\n",
                              options.distill_from, t.train_mse, t.validation_mse)
                : "",
      ensemble ? "" : "`learning_curve.svg`, ", given_pairs ? "" : "`reward_histogram.svg` (held-out good vs poor), ");
  WriteFileAtomically(run.File("report.md"), report);
  Log().info("fit-reward: {}", summary.BriefReport());
  return summary;
}

}  // namespace prefmarl

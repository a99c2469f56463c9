// bench_feedback_levels: held-out preference accuracy of reward models for every criterion x
// feedback level (agent, team) x architecture (gnn_gru, lstm) (paper Table II), the agent-level
// GNN-GRU under label noise 0 / 1 / 5 / 10 % (Table V), training times, the reward histograms of
// good and poor pursuers (Fig. 3), and the online cost of each architecture per environment step.
//
//   bench_feedback_levels [--quick] [--episodes N] [--max-epochs E] [--patience P] [--out DIR]
//                         [--policy models/base/policy.h5]
//
// It collects N episodes of the base policy's sampled actions (DIR/data/episodes.h5), labels them
// with every criterion, then runs the framework's fit-reward stage for each cell into
// DIR/runs/<criterion>_<level>_<model>_noise<p>/. Finished cells (summary.json present) are read,
// not retrained, so an interrupted run continues. Writes DIR/results.csv and DIR/results.md with
// the paper's numbers beside ours. --quick: 800 episodes and at most 3 epochs, a few minutes.
// --max-epochs and --patience (epochs without a better validation NLL before early stopping;
// defaults: fit-reward's, 12 and 12) are every cell's budget; a finished cell is read whatever its
// budget was.
// --report-only: write the tables from the finished cells alone (the others shown as "not run"),
// for a run that was stopped part-way; the online cost is read from online_cost.json where it
// holds the model. --online-cost M1.h5 [M2.h5 ...]: only the online cost of
// the given reward-model files (e.g. of the sizes one weighs for fine-tuning), as a JSON array.
// With --online-precision P (gnn_gru's online_precision: float32 or bf16) each file's model is
// measured with that precision and the same weights, and the JSON also gives how far its terminal
// rewards lie from the file's own on the same games (in units of the model's reward std) and the
// share of pairs of those trajectories whose order they reverse; --save-model OUT.h5 (one file)
// writes that copy, e.g. for benchmarks/finetune/finetune_speed.sh.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/plot.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/stopwatch.hpp"
#include "prefmarl/nn/tape.hpp"
#include "prefmarl/reward/reward_training.hpp"
#include "prefmarl/stages/labeling.hpp"
#include "prefmarl/stages/paper.hpp"

namespace prefmarl {
namespace {

const std::vector<std::string> kCriteria = {"in_circle", "crossing", "assignment"};
struct Args {
  bool quick = false;
  bool report_only = false;
  int64_t episodes = 10000;
  std::string out = "bench_feedback_levels";
  std::string policy = "models/base/policy.h5";
  uint64_t seed = 101;
  int max_epochs = RewardTrainingOptions{}.max_epochs;
  int patience = RewardTrainingOptions{}.patience;
  std::vector<std::string> models = {"gnn_gru", "lstm"};
  std::vector<std::string> cost_only;  // --online-cost: model files
  std::string online_precision;       // --online-precision: the copy's online_precision ("": none)
  std::string save_model;             // --save-model: where the copy goes
};

struct Cell {
  std::string criterion, level, model;
  int noise_percent = 0;
  nlohmann::json summary;
  std::string Name() const { return fmt::format("{}_{}_{}_noise{}", criterion, level, model, noise_percent); }
};

// Collects the episodes and labels them with every criterion (skipped when already there).
void MakeDataset(const Args& args, const std::string& data_dir) {
  const std::string episodes = data_dir + "/episodes.h5";
  bool complete = std::filesystem::exists(episodes);
  for (const auto& c : kCriteria) complete = complete && std::filesystem::exists(data_dir + "/" + c + ".jsonl");
  if (complete) return;
  std::filesystem::create_directories(data_dir);
  Registry& registry = LoadedRegistry();
  auto env = CreateEnvironment(registry, "usv_pursuit", YAML::Node(), {250, 2});
  auto policy = MakePolicy(args.policy, registry);
  EpisodeWriter writer(episodes, EpisodeFileHeader::ForEnvironment(*env, true));
  CollectOptions options;
  options.episodes = args.episodes;
  options.seed = args.seed;
  options.greedy = false;  // the paper's datasets: the base policy's sampled actions
  options.progress = [](const CollectProgress& p) {
    if (p.done == p.total || p.done % 2000 < 250) Log().info("collect: {}/{} episodes", p.done, p.total);
  };
  const auto summary =
      CollectEpisodes(*env, *policy, options, [&](EpisodeRecord&& record) { writer.Append(record); });
  writer.Close();
  LabelingOptions labeling;
  labeling.episodes_path = episodes;
  for (const auto& c : kCriteria) {
    labeling.evaluators.push_back(c);
    labeling.out_paths.push_back(data_dir + "/" + c + ".jsonl");
  }
  const LabelingSummary labeled = LabelDatasetStage(labeling);
  for (const auto& c : labeled.criteria) Log().info("{}: {}", c.criterion, c.clean.BriefReport());
  Log().info("labelled in {:.1f} s", labeled.seconds);
  Log().info("dataset: {} episodes, success {:.1f} %", summary.episodes, 100.0 * summary.SuccessRate());
}

nlohmann::json RunCell(const Args& args, const std::string& dir, Cell& cell) {
  const std::string run = dir + "/runs/" + cell.Name();
  const std::string summary_path = run + "/summary.json";
  if (std::filesystem::exists(summary_path)) {
    std::ifstream in(summary_path);
    return nlohmann::json::parse(in);
  }
  if (args.report_only) return nlohmann::json();
  std::filesystem::remove_all(run);  // an interrupted cell starts over
  FitRewardOptions options;
  options.episodes_path = dir + "/data/episodes.h5";
  options.labels_path = dir + "/data/" + cell.criterion + ".jsonl";
  options.model = cell.model;
  options.level = cell.level;
  options.training.noise = cell.noise_percent / 100.0;
  options.training.max_epochs = args.max_epochs;
  options.training.patience = args.patience;
  options.out_dir = run;
  FitRewardStage(options);
  std::ifstream in(summary_path);
  return nlohmann::json::parse(in);
}

// Online cost per environment step of a batch of 250 games: stepping, the policy, the model.
// The model of `path` with its weights, statistics and scale but online_precision `precision`.
std::shared_ptr<RewardModel> WithOnlinePrecision(const std::string& path, const std::string& precision) {
  Registry& registry = LoadedRegistry();
  const auto loaded = RewardModel::Load(path, registry);
  YAML::Node params = YAML::Clone(loaded->ResolvedParams().Yaml());
  params["online_precision"] = precision;
  auto copy = registry.Create<RewardModel>(loaded->ComponentName(), params);
  copy->Configure(loaded->Inputs(), 0);
  const auto copy_values = [](nn::Module& from, nn::Module& to) {
    const auto source = from.Parameters(), target = to.Parameters();
    for (std::size_t k = 0; k < source.size(); ++k) target[k]->value = source[k]->value;
  };
  copy_values(loaded->Network(), copy->Network());
  copy_values(loaded->Statistics(), copy->Statistics());
  copy->SetScale(loaded->Scale());
  return copy;
}

nlohmann::json OnlineCost(const Args& args, const std::string& model_path) {
  Registry& registry = LoadedRegistry();
  auto env = CreateEnvironment(registry, "usv_pursuit", YAML::Node(), {250, 2});
  auto policy = MakePolicy(args.policy, registry);
  const bool copy = !args.online_precision.empty();
  auto model = copy ? WithOnlinePrecision(model_path, args.online_precision) : RewardModel::Load(model_path, registry);
  // With a copy, the file's own model beside it on the same games (its time not counted).
  const auto reference = copy ? RewardModel::Load(model_path, registry) : nullptr;
  std::vector<float> ours, theirs;
  env->Reset(7);
  model->Begin(*env);
  if (reference) reference->Begin(*env);
  std::vector<int32_t> actions(static_cast<std::size_t>(250) * env->Spec().num_learning);
  double act = 0.0, step = 0.0, reward = 0.0;
  const int steps = args.quick ? 100 : 400;
  for (int t = 0; t < steps; ++t) {
    auto start = Clock::now();
    policy->Act(*env, false, actions);
    act += Seconds(start);
    start = Clock::now();
    env->Step(actions);
    step += Seconds(start);
    start = Clock::now();
    model->Observe(*env, actions);
    reward += Seconds(start);
    if (!reference) continue;
    reference->Observe(*env, actions);
    const auto done = env->AgentDone();
    for (std::size_t k = 0; k < done.size(); ++k) {
      if (!done[k]) continue;
      ours.push_back(model->TerminalRewards()[k]);
      theirs.push_back(reference->TerminalRewards()[k]);
    }
  }
  const double per = 1e6 / (250.0 * steps);
  nlohmann::json cost = {{"model", model->ComponentName()},
                         {"parameters", model->Network().NumParameters()},
                         {"policy_us_per_env_step", act * per},
                         {"env_us_per_env_step", step * per},
                         {"reward_model_us_per_env_step", reward * per}};
  if (!reference) return cost;
  double largest = 0.0, total = 0.0;
  int64_t pairs = 0, reversed = 0;
  for (std::size_t a = 0; a < ours.size(); ++a) {
    const double difference = std::abs(static_cast<double>(ours[a]) - theirs[a]);
    largest = std::max(largest, difference);
    total += difference;
    for (std::size_t b = a + 1; b < ours.size(); ++b) {
      if (theirs[a] == theirs[b]) continue;
      ++pairs;
      reversed += (ours[a] < ours[b]) != (theirs[a] < theirs[b]);
    }
  }
  const double std = model->Scale().std;
  cost["online_precision"] = args.online_precision;
  cost["trajectories_compared"] = ours.size();
  cost["largest_reward_difference_in_std"] = largest / std;
  cost["mean_reward_difference_in_std"] = ours.empty() ? 0.0 : total / static_cast<double>(ours.size()) / std;
  cost["pairs_reversed"] = reversed;
  cost["pairs_compared"] = pairs;
  if (!args.save_model.empty()) {
    model->Save(args.save_model, {{"dataset", RewardModel::ReadAttribute(model_path, "dataset")},
                                  {"criterion", RewardModel::ReadAttribute(model_path, "criterion")}});
  }
  return cost;
}

// Two decimals: a 10,000-episode held-out split has 6,000-9,500 pairs, and the paper's targets are
// a tenth of a point apart from what a few pairs move.
std::string Pct(const nlohmann::json& s) {
  return s.is_null() ? "not run" : fmt::format("{:.2f}", 100.0 * s["heldout_accuracy"].get<double>());
}

int Run(const Args& args) {
  const auto start = Clock::now();
  const std::string dir = args.out;
  std::filesystem::create_directories(dir + "/runs");
  if (!args.report_only) MakeDataset(args, dir + "/data");
  std::vector<Cell> cells;
  // The paper's model first, so that an interrupted run has Table II's figures soonest.
  for (const auto& model : args.models) {
    for (const auto& c : kCriteria) {
      for (const char* level : {"agent", "team"}) cells.push_back({c, level, model, 0, {}});
    }
  }
  for (const auto& c : kCriteria) {
    for (const int noise : {1, 5, 10}) cells.push_back({c, "agent", args.models.front(), noise, {}});
  }
  std::string csv = "criterion,feedback_level,model,noise_percent,heldout_accuracy,heldout_pairs,train_pairs,epochs,"
                    "best_epoch,train_seconds,episodes_per_second,parameters,paper_accuracy\n";
  for (Cell& cell : cells) {
    Log().info("== {}", cell.Name());
    cell.summary = RunCell(args, dir, cell);
    double reported = 0.0;
    if (cell.noise_percent == 0 && cell.model == args.models.front()) {
      reported = cell.level == "team" ? paper::kTable2.at(cell.criterion).first : paper::kTable2.at(cell.criterion).second;
    } else if (cell.level == "agent" && cell.model == args.models.front()) {
      reported = paper::kTable5.at({cell.criterion, cell.noise_percent});
    }
    const auto& s = cell.summary;
    if (s.is_null()) continue;
    csv += fmt::format("{},{},{},{},{:.5f},{},{},{},{},{:.1f},{:.0f},{},{}\n", cell.criterion, cell.level, cell.model,
                       cell.noise_percent, s["heldout_accuracy"].get<double>(), s["pairs"]["heldout"].get<int64_t>(),
                       s["pairs"]["train"].get<int64_t>(), s["epochs"].get<int>(), s["best_epoch"].get<int>(),
                       s["seconds"].get<double>(), s["episodes_per_second"].get<double>(),
                       s["parameters"].get<int64_t>(), reported > 0 ? fmt::format("{:.1f}", reported) : "");
  }
  WriteFileAtomically(dir + "/results.csv", csv);

  auto find = [&](const std::string& c, const std::string& level, const std::string& model, int noise) -> const Cell& {
    for (const Cell& cell : cells) {
      if (cell.criterion == c && cell.level == level && cell.model == model && cell.noise_percent == noise) return cell;
    }
    throw Error("missing cell");
  };
  std::string md = fmt::format("# Reward models: feedback levels, architectures, label noise\n\n"
                               "`bench_feedback_levels{}` on {} episodes of `{}` (sampled actions, seed {}); the "
                               "fixed 80/20 split by episode; held-out accuracy on the agent-level pairs of the 20 %.\n\n",
                               args.quick ? " --quick" : "", args.episodes, args.policy, args.seed);
  md += "## Table II: preference prediction accuracy (%), ours (paper)\n\n| model | level | InCircle | Crossing | Assignment |\n|---|---|---|---|---|\n";
  for (const auto& model : args.models) {
    for (const char* level : {"team", "agent"}) {
      md += fmt::format("| {} | {} |", model, level);
      for (const auto& c : kCriteria) {
        const Cell& cell = find(c, level, model, 0);
        const bool with_paper = model == args.models.front();
        const double p = std::string(level) == "team" ? paper::kTable2.at(c).first : paper::kTable2.at(c).second;
        md += fmt::format(" {}{} |", Pct(cell.summary), with_paper ? fmt::format(" ({:.1f})", p) : "");
      }
      md += "\n";
    }
  }
  md += fmt::format("\n## Table V: {} agent-level accuracy (%) under label noise, ours (paper)\n\n| noise | InCircle | Crossing | Assignment |\n|---|---|---|---|\n", args.models.front());
  for (const int noise : {0, 1, 5, 10}) {
    md += fmt::format("| {} % |", noise);
    for (const auto& c : kCriteria) {
      md += fmt::format(" {} ({:.1f}) |", Pct(find(c, "agent", args.models.front(), noise).summary),
                        paper::kTable5.at({c, noise}));
    }
    md += "\n";
  }
  md += "\n## Training time (s, until early stopping) and epochs\n\n| model | level | noise | InCircle | Crossing | Assignment |\n|---|---|---|---|---|---|\n";
  for (const Cell& cell : cells) {
    if (cell.criterion != kCriteria.front()) continue;
    md += fmt::format("| {} | {} | {} % |", cell.model, cell.level, cell.noise_percent);
    for (const auto& c : kCriteria) {
      const auto& s = find(c, cell.level, cell.model, cell.noise_percent).summary;
      if (s.is_null()) {
        md += " not run |";
        continue;
      }
      md += fmt::format(" {:.0f} s, {} epochs ({:.0f} episodes/s) |", s["seconds"].get<double>(), s["epochs"].get<int>(),
                        s["episodes_per_second"].get<double>());
    }
    md += "\n";
  }
  md += "\n## Online cost per environment step (batch of 250 games, base policy, sampled)\n\n| model | parameters | reward model µs | policy µs | environment µs |\n|---|---|---|---|---|\n";
  // --report-only keeps the costs the bench measured (the committed figures are the bench's own);
  // only a model the file lacks is measured.
  const std::string cost_path = dir + "/online_cost.json";
  nlohmann::json measured = nlohmann::json::array();
  if (args.report_only && std::filesystem::exists(cost_path)) {
    std::ifstream in(cost_path);
    measured = nlohmann::json::parse(in);
  }
  nlohmann::json costs = nlohmann::json::array();
  for (const auto& model : args.models) {
    const std::string model_path = dir + "/runs/" + find("crossing", "agent", model, 0).Name() + "/reward_model.h5";
    if (!std::filesystem::exists(model_path)) continue;
    nlohmann::json cost;
    for (const auto& entry : measured) {
      if (entry.value("model", "") == model) cost = entry;
    }
    if (cost.is_null()) cost = OnlineCost(args, model_path);
    costs.push_back(cost);
    md += fmt::format("| {} | {} | {:.2f} | {:.2f} | {:.2f} |\n", model, cost["parameters"].get<int64_t>(),
                      cost["reward_model_us_per_env_step"].get<double>(), cost["policy_us_per_env_step"].get<double>(),
                      cost["env_us_per_env_step"].get<double>());
  }
  WriteFileAtomically(dir + "/online_cost.json", costs.dump(2) + "\n");
  md += "\n## Fig. 3: predicted rewards of held-out good and poor pursuers\n\n";
  for (const auto& c : kCriteria) {
    for (const char* level : {"team", "agent"}) {
      const std::string name = find(c, level, args.models.front(), 0).Name();
      md += fmt::format("- {} {}-level: `runs/{}/reward_histogram.svg`\n", c, level, name);
    }
  }
  md += fmt::format("\nWall time of this invocation: {:.0f} s.\n", Seconds(start));
  WriteFileAtomically(dir + "/results.md", md);
  std::cout << md;
  return 0;
}

}  // namespace
}  // namespace prefmarl

int main(int argc, char** argv) {
  prefmarl::Args args;
  bool episodes_given = false, epochs_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_feedback_levels: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--quick") {
        args.quick = true;
      } else if (a == "--report-only") {
        args.report_only = true;
      } else if (a == "--episodes") {
        args.episodes = std::stoll(value());
        episodes_given = true;
      } else if (a == "--max-epochs") {
        args.max_epochs = std::stoi(value());
        epochs_given = true;
      } else if (a == "--patience") {
        args.patience = std::stoi(value());
      } else if (a == "--out") {
        args.out = value();
      } else if (a == "--policy") {
        args.policy = value();
      } else if (a == "--seed") {
        args.seed = std::stoull(value());
      } else if (a == "--online-precision") {
        args.online_precision = value();
      } else if (a == "--save-model") {
        args.save_model = value();
      } else if (a == "--online-cost") {
        while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) args.cost_only.push_back(argv[++i]);
      } else {
        std::fprintf(stderr,
                     "usage: bench_feedback_levels [--quick] [--report-only] [--episodes N] [--max-epochs E] [--patience P] "
                     "[--out DIR] [--policy P.h5] "
                     "[--seed S] [--online-cost MODEL.h5 ... [--online-precision float32|bf16 [--save-model OUT.h5]]]\n");
        return 2;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "bench_feedback_levels: %s expects a number\n", a.c_str());
      return 2;
    }
  }
  if (args.quick && !episodes_given) args.episodes = 800;
  if (args.quick && !epochs_given) args.max_epochs = 3;
  try {
    if (!args.save_model.empty() && (args.online_precision.empty() || args.cost_only.size() != 1)) {
      std::fprintf(stderr, "bench_feedback_levels: --save-model needs --online-precision and one --online-cost file\n");
      return 2;
    }
    if (!args.cost_only.empty()) {
      nlohmann::json costs = nlohmann::json::array();
      for (const auto& path : args.cost_only) {
        costs.push_back(prefmarl::OnlineCost(args, path));
        costs.back()["file"] = path;
      }
      std::printf("%s\n", costs.dump(2).c_str());
      return 0;
    }
    return prefmarl::Run(args);
  } catch (const prefmarl::Error& e) {
    std::fprintf(stderr, "bench_feedback_levels: error: %s\n", e.what());
    return 1;
  }
}

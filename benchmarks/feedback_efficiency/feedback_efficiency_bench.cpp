// bench_feedback_efficiency: held-out accuracy against queries of the active-learning loop
// (ActiveLearnStage) for every criterion x feedback level x query selector x teacher, over seeds,
// with 95 % intervals over the seeds (docs/feedback_efficiency.md, "Active learning").
//
//   bench_feedback_efficiency --pool P.h5 --heldout H.h5 [--quick] [--criteria a,b] [--levels agent,team]
//       [--selectors uniform,...] [--teachers oracle,...] [--seeds N] [--model gnn_gru] [--ensemble K]
//       [--initial N0] [--batch B] [--growth G] [--budget N] [--max-epochs E] [--threads T]
//       [--out DIR] [--report-only]
//
// Each curve is one run folder, DIR/runs/<criterion>_<level>_<selector>_<teacher>_seed<s>/: a
// finished one (report.md) is read, an interrupted one resumed after its last finished round, so
// an interrupted benchmark continues. Writes DIR/curves.csv (one row per curve point, mean and
// interval over seeds), DIR/results.md (the curves as tables, the queries each selector needs to
// come within 1 and 5 points of its best, the time per round) and DIR/<criterion>_<level>_<teacher>.svg.
// --quick: 300 queries from 50 by x1.5 rounds, at most 4 epochs, one seed: a few minutes.
// --report-only: the tables from the finished rounds of the runs there, running nothing.
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/plot.hpp"
#include "prefmarl/core/statistics.hpp"
#include "prefmarl/stages/active_learn.hpp"
#include "prefmarl/stages/stages.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string pool, heldout, out = "bench_feedback_efficiency", model = "gnn_gru";
  std::vector<std::string> criteria = {"in_circle", "crossing", "assignment"};
  std::vector<std::string> levels = {"agent"};
  std::vector<std::string> selectors = {"uniform"};
  std::vector<std::string> teachers = {"oracle"};
  int seeds = 3;
  int ensemble = 1;
  int64_t initial = 50, batch = 50, budget = 2000;
  double growth = 1.5;
  int max_epochs = RewardTrainingOptions{}.max_epochs;
  int min_steps = RewardTrainingOptions{}.min_steps;
  int threads = 0;
  bool quick = false, report_only = false;
};

// One curve: its cell, and the rounds finished (all of them once the run is done).
struct Curve {
  std::string criterion, level, selector, teacher;
  int seed = 1;
  std::vector<ActiveLearnRound> rounds;
  std::string Group() const { return fmt::format("{}_{}_{}_{}", criterion, level, selector, teacher); }
  std::string Name() const { return fmt::format("{}_seed{}", Group(), seed); }
};

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::vector<ActiveLearnRound> RoundsOf(const std::string& run) {
  std::vector<ActiveLearnRound> rounds;
  if (!fs::exists(run + "/state.json")) return rounds;
  const nlohmann::ordered_json state = ReadJsonFile(run + "/state.json");
  for (const auto& r : state.at("rounds")) rounds.push_back(ActiveLearnRound::FromJson(r));
  return rounds;
}

void RunCurve(const Args& args, Curve& curve) {
  const std::string run = args.out + "/runs/" + curve.Name();
  if (!args.report_only && !fs::exists(run + "/report.md")) {
    ActiveLearnOptions options;
    options.pool_path = args.pool;
    options.heldout_path = args.heldout;
    options.evaluator = curve.criterion;
    options.teacher = curve.teacher;
    options.selector = curve.selector;
    options.ensemble = args.ensemble;
    options.model = args.model;
    options.level = curve.level;
    options.initial = args.initial;
    options.batch = args.batch;
    options.growth = args.growth;
    options.budget = args.budget;
    options.seed = static_cast<uint64_t>(curve.seed);
    options.training.max_epochs = args.max_epochs;
    options.training.min_steps = args.min_steps;
    options.training.threads = args.threads;
    options.out_dir = run;
    options.resume = fs::exists(run + "/config.yaml");
    Log().info("curve {}", curve.Name());
    ActiveLearnStage(options);
  }
  curve.rounds = RoundsOf(run);
}

std::string Cell(const MeanInterval& m) {
  if (m.n < 2) return fmt::format("{:.2f}", 100.0 * m.mean);
  return fmt::format("{:.2f} [{:.2f}, {:.2f}]", 100.0 * m.mean, 100.0 * m.low, 100.0 * m.high);
}

int Run(const Args& args) {
  std::vector<Curve> curves;
  for (const auto& criterion : args.criteria) {
    for (const auto& level : args.levels) {
      for (const auto& teacher : args.teachers) {
        for (const auto& selector : args.selectors) {
          for (int seed = 1; seed <= args.seeds; ++seed) curves.push_back({criterion, level, selector, teacher, seed, {}});
        }
      }
    }
  }
  for (Curve& curve : curves) RunCurve(args, curve);

  // Per group and query count, the seeds' accuracies (every seed asks the same counts).
  struct Point {
    std::vector<double> accuracy, agent_accuracy, nll, verdicts, seconds;
  };
  std::map<std::string, std::map<int64_t, Point>> points;
  std::map<std::string, const Curve*> group_of;
  for (const Curve& curve : curves) {
    group_of.emplace(curve.Group(), &curve);
    for (const ActiveLearnRound& r : curve.rounds) {
      Point& p = points[curve.Group()][r.queries];
      p.accuracy.push_back(r.accuracy);
      p.agent_accuracy.push_back(r.agent_accuracy);
      p.nll.push_back(r.nll);
      p.verdicts.push_back(static_cast<double>(r.verdicts));
      p.seconds.push_back(r.round_seconds);
    }
  }
  std::string csv = "criterion,level,selector,teacher,queries,seeds,verdicts,accuracy,accuracy_low,accuracy_high,"
                    "agent_accuracy,nll,round_seconds\n";
  std::string md = fmt::format(
      "# Feedback efficiency: held-out accuracy against queries\n\n"
      "Model `{}` (ensembles of {}); {} initial queries, then rounds of at least {} (x{:g} growth), budget {}; at most {} epochs per fit{}; "
      "{} seed(s). Accuracy in % on every pair of the held-out set at the run's level, mean over seeds with its 95 % "
      "interval (Student's t). Pool `{}`, held-out set `{}`.\n",
      args.model, args.ensemble, args.initial, args.batch, args.growth, args.budget, args.max_epochs,
      args.min_steps > 0 ? fmt::format(", more where that makes fewer than {} gradient steps", args.min_steps) : "",
      args.seeds, args.pool,
      args.heldout);
  for (const auto& criterion : args.criteria) {
    for (const auto& level : args.levels) {
      for (const auto& teacher : args.teachers) {
        std::vector<Series> series;
        std::map<int64_t, std::map<std::string, std::string>> table;
        std::string reach;
        for (const auto& selector : args.selectors) {
          const std::string group = fmt::format("{}_{}_{}_{}", criterion, level, selector, teacher);
          Series s;
          s.label = selector;
          double best = 0.0;
          std::vector<std::pair<int64_t, double>> means;
          for (const auto& [queries, p] : points[group]) {
            const MeanInterval acc = MeanWithInterval95(p.accuracy);
            csv += fmt::format("{},{},{},{},{},{},{:.1f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.3f}\n", criterion, level, selector,
                               teacher, queries, acc.n, MeanAndStd(p.verdicts).mean, acc.mean, acc.low, acc.high,
                               MeanAndStd(p.agent_accuracy).mean, MeanAndStd(p.nll).mean, MeanAndStd(p.seconds).mean);
            table[queries][selector] = Cell(acc);
            s.x.push_back(static_cast<double>(queries));
            s.y.push_back(100.0 * acc.mean);
            best = std::max(best, acc.mean);
            means.emplace_back(queries, acc.mean);
          }
          auto first_within = [&](double points_below) -> std::string {
            for (const auto& [queries, mean] : means) {
              if (mean >= best - points_below / 100.0) return std::to_string(queries);
            }
            return "-";
          };
          if (!means.empty()) {
            reach += fmt::format("| {} | {:.2f} | {} | {} |\n", selector, 100.0 * best, first_within(5.0), first_within(1.0));
          }
          series.push_back(std::move(s));
        }
        if (table.empty()) continue;
        md += fmt::format("\n## `{}`, {}-level, teacher `{}`\n\n| queries |", criterion, level, teacher);
        std::string rule = "|---:|";
        for (const auto& selector : args.selectors) {
          md += " " + selector + " |";
          rule += "---:|";
        }
        md += "\n" + rule + "\n";
        for (const auto& [queries, cells] : table) {
          md += fmt::format("| {} |", queries);
          for (const auto& selector : args.selectors) md += " " + (cells.count(selector) ? cells.at(selector) : "") + " |";
          md += "\n";
        }
        md += "\n| selector | best accuracy | queries to within 5 points of it | within 1 point |\n|---|---:|---:|---:|\n" + reach;
        ChartOptions chart;
        chart.title = fmt::format("Held-out accuracy, '{}', {}-level, teacher {}", criterion, level, teacher);
        chart.x_label = "queries";
        chart.y_label = "held-out accuracy (%), mean over seeds";
        WriteFileAtomically(fmt::format("{}/{}_{}_{}.svg", args.out, criterion, level, teacher), LinePlotSvg(series, chart));
      }
    }
  }
  // Time per round where the labelled set is about 100, 1,000 and 5,000 queries.
  md += "\n## Time per round\n\nSeconds of the round that ends nearest each size (selection, labelling, refit and "
        "scoring), mean over the curves that reach it.\n\n| queries | rounds | seconds |\n|---:|---:|---:|\n";
  for (const int64_t size : {100, 1000, 5000}) {
    std::vector<double> seconds;
    for (const Curve& curve : curves) {
      const ActiveLearnRound* nearest = nullptr;
      for (const ActiveLearnRound& r : curve.rounds) {
        if (!nearest || std::llabs(r.queries - size) < std::llabs(nearest->queries - size)) nearest = &r;
      }
      if (nearest && std::llabs(nearest->queries - size) <= size / 2) seconds.push_back(nearest->round_seconds);
    }
    if (!seconds.empty()) md += fmt::format("| {} | {} | {:.1f} |\n", size, seconds.size(), MeanAndStd(seconds).mean);
  }
  CreateOutputFolder(args.out);
  WriteFileAtomically(args.out + "/curves.csv", csv);
  WriteFileAtomically(args.out + "/results.md", md);
  Log().info("wrote {}/results.md, curves.csv and the curves' SVG", args.out);
  return 0;
}

}  // namespace
}  // namespace prefmarl

int main(int argc, char** argv) {
  prefmarl::Args args;
  std::string criteria, levels, selectors, teachers;
  CLI::App app("bench_feedback_efficiency: held-out accuracy against queries of the active-learning loop");
  app.add_option("--pool", args.pool, "Episodes the queries are drawn from (HDF5)")->required();
  app.add_option("--heldout", args.heldout, "Episodes every round is scored on (HDF5), none of them in the pool")->required();
  app.add_flag("--quick", args.quick, "300 queries, at most 4 epochs, one seed (unless given): a few minutes");
  app.add_flag("--report-only", args.report_only, "Write the tables from the runs there, running nothing");
  app.add_option("--criteria", criteria, "Comma-separated evaluators (default: in_circle,crossing,assignment)");
  app.add_option("--levels", levels, "Comma-separated feedback levels (default: agent)");
  app.add_option("--selectors", selectors, "Comma-separated query selectors (default: uniform)");
  app.add_option("--teachers", teachers, "Comma-separated teachers (default: oracle)");
  auto* seeds = app.add_option("--seeds", args.seeds, "Seeds per curve, 1..N")->check(CLI::PositiveNumber);
  app.add_option("--model", args.model, "Reward model")->capture_default_str();
  app.add_option("--ensemble", args.ensemble, "Members each round fits (disagreement needs 2 or more)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--initial", args.initial, "Queries of round 0")->capture_default_str();
  app.add_option("--batch", args.batch, "Queries per later round, the least")->capture_default_str();
  app.add_option("--growth", args.growth, "Geometric growth of the rounds (0 = a fixed batch)")->capture_default_str();
  auto* budget = app.add_option("--budget", args.budget, "Queries per curve")->capture_default_str();
  auto* epochs = app.add_option("--max-epochs", args.max_epochs, "Epochs per fit, at most")->capture_default_str();
  app.add_option("--min-steps", args.min_steps, "Gradient steps per fit, at least (more epochs for small label sets)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--threads", args.threads, "Threads of the NN core (0 = all cores)")->capture_default_str();
  app.add_option("--out", args.out, "Output folder")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  for (auto [text, list] : {std::pair{&criteria, &args.criteria}, {&levels, &args.levels}, {&selectors, &args.selectors},
                            {&teachers, &args.teachers}}) {
    if (!text->empty()) *list = prefmarl::SplitList(*text);
  }
  if (args.quick && budget->count() == 0) args.budget = 300;
  if (args.quick && epochs->count() == 0) args.max_epochs = 4;
  if (args.quick && seeds->count() == 0) args.seeds = 1;
  try {
    return prefmarl::Run(args);
  } catch (const prefmarl::Error& e) {
    std::fprintf(stderr, "bench_feedback_efficiency: error: %s\n", e.what());
    return 1;
  }
}

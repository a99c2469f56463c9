// `prefmarl label`: label every episode of a dataset with one or more evaluators, optionally with
// label noise on the training split or through a simulated teacher, one label file (JSON Lines)
// per evaluator: the framework's labelling stage (prefmarl/stages/labeling.hpp).
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "prefmarl/stages/labeling.hpp"

namespace prefmarl::cli {
namespace {

struct LabelCommand {
  LabelingOptions options;
  bool json = false;
};

void Label(const LabelCommand& c) {
  const LabelingSummary summary = LabelDatasetStage(c.options);
  if (c.json) {
    std::cout << summary.ToJson().dump(2) << "\n";
  } else {
    std::printf("%s\n", summary.BriefReport().c_str());
  }
}

const CommandRegistration kLabel("label", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("label", "Label every episode of a dataset with evaluators (JSON Lines)");
  auto c = std::make_shared<LabelCommand>();
  cmd->add_option("--episodes", c->options.episodes_path, "Episode file (.h5)")->required();
  cmd->add_option("--evaluator", c->options.evaluators,
                  "Evaluator: in_circle, crossing, assignment, ... (repeatable, one --out each)")
      ->required();
  cmd->add_option("--set", c->options.overrides,
                  "Evaluator or teacher parameter, e.g. crossing.crossing_window=12, mistake.p=0.2 (repeatable)")
      ->check(OverrideValidator());
  cmd->add_option("--noise", c->options.noise, "Label noise: flip round(p N) of the N training-split agent labels")
      ->capture_default_str();
  cmd->add_option("--teacher", c->options.teacher,
                  "Simulated teacher answering for each evaluator: oracle, mistake, skip, equal, myopic, mix, stochastic, ... "
                  "(its parameters by --set TEACHER.key=value; skipped episodes get no record)");
  cmd->add_option("--seed", c->options.noise_seed, "Seed of the noise, or of the teacher's answers")
      ->capture_default_str()
      ->transform(SeedValidator());
  cmd->add_option("--out", c->options.out_paths, "Label file to write (.jsonl), one per --evaluator in order")->required();
  cmd->add_flag("--json", c->json, "Print the summary as JSON");
  cmd->callback([c] { Label(*c); });
});

}  // namespace
}  // namespace prefmarl::cli

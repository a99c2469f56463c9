// `prefmarl label`: label every episode of a dataset with one evaluator, optionally with label
// noise on the training split, into a label file (JSON Lines).
#include <cstdio>
#include <iostream>
#include <memory>
#include <utility>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "labeling.hpp"
#include "prefmarl/feedback.hpp"
#include "prefmarl/label_io.hpp"
#include "prefmarl/output_file.hpp"

namespace prefmarl::cli {
namespace {

struct LabelCommand {
  std::string episodes;
  std::string evaluator;
  std::vector<std::string> overrides;
  double noise = 0.0;
  uint64_t seed = 0;
  std::string out;
  bool json = false;
};

void Label(const LabelCommand& c) {
  CheckOutputFile(c.out, FileKind::kLabelFile, {{"--episodes", c.episodes}});
  const auto evaluator = MakeEvaluator(c.evaluator, c.overrides, {c.evaluator});
  const EpisodeReader reader(c.episodes);
  std::vector<LabelRecord> records = std::move(LabelDataset(reader, {evaluator}).front());
  const SatisfactionStats clean = SummarizeSatisfaction(records);
  std::size_t flipped = 0, train_episodes = 0;
  if (c.noise != 0.0) {
    std::vector<int64_t> ids;
    for (const auto& r : records) ids.push_back(r.episode);
    const EpisodeSplit split = SplitByEpisode(ids);
    flipped = FlipAgentLabels(records, split, c.noise, c.seed);
    train_episodes = split.train.size();
    if (!c.json) std::printf("noise %.3g: flipped %zu agent labels of the %zu training episodes (evaluation split untouched)\n",
                c.noise, flipped, split.train.size());
  }
  WriteLabelFile(c.out, records);
  if (c.json) {
    nlohmann::ordered_json out = {{"out", c.out}, {"records", records.size()}, {"evaluator", c.evaluator},
                                  {"noise", c.noise}, {"flipped", flipped}, {"train_episodes", train_episodes}};
    out["clean"] = clean.ToJson();
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::printf("%s: %s\nwrote %s (%zu records)\n", c.evaluator.c_str(), clean.BriefReport().c_str(), c.out.c_str(),
              records.size());
}

const CommandRegistration kLabel("label", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("label", "Label every episode of a dataset with an evaluator (JSON Lines)");
  auto c = std::make_shared<LabelCommand>();
  cmd->add_option("--episodes", c->episodes, "Episode file (.h5)")->required();
  cmd->add_option("--evaluator", c->evaluator, "Evaluator: in_circle, crossing, assignment, ...")->required();
  cmd->add_option("--set", c->overrides, "Evaluator parameter, e.g. crossing.crossing_window=12 (repeatable)");
  cmd->add_option("--noise", c->noise, "Label noise: flip round(p N) of the N training-split agent labels")
      ->capture_default_str();
  cmd->add_option("--seed", c->seed, "Seed of the noise")->capture_default_str()->transform(SeedValidator());
  cmd->add_option("--out", c->out, "Label file to write (.jsonl)")->required();
  cmd->add_flag("--json", c->json, "Print the summary as JSON");
  cmd->callback([c] { Label(*c); });
});

}  // namespace
}  // namespace prefmarl::cli

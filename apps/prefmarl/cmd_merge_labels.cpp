// `prefmarl merge-labels`: several annotators' label files of one dataset merged into one by a
// rule for conflicting answers, with the annotators' agreement (Cohen's or Fleiss' kappa per
// criterion) and, given an evaluator and the episodes, each annotator's agreement with it
// (prefmarl/core/label_merge.hpp). Nothing is written unless every file is valid.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/label_merge.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/stages/labeling.hpp"

namespace prefmarl::cli {
namespace {

struct MergeCommand {
  std::vector<std::string> files;
  std::string out;
  std::string rule = "majority";
  std::string episodes;
  std::vector<std::string> evaluators;
  std::vector<std::string> overrides;
};

std::string Percent(std::size_t part, std::size_t whole) {
  if (whole == 0) return "n/a";
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f %%", 100.0 * static_cast<double>(part) / static_cast<double>(whole));
  return text;
}

std::string Kappa(double kappa, std::size_t files) {
  const std::string name = files == 2 ? "Cohen's kappa " : "Fleiss' kappa ";
  if (std::isnan(kappa)) return name + "n/a (no unit every annotator answered, or every answer alike)";
  char text[32];
  std::snprintf(text, sizeof(text), "%.3f", kappa);
  return name + text;
}

void Merge(const MergeCommand& c) {
  const MergeRule rule = MergeRuleFromString(c.rule);
  if (!c.evaluators.empty() && c.episodes.empty()) {
    throw ConfigError("--evaluator needs --episodes, the episode file the labels judge");
  }
  std::vector<NamedInput> inputs;
  for (const auto& file : c.files) inputs.push_back({"label file", file});
  if (!c.episodes.empty()) inputs.push_back({"--episodes", c.episodes});
  CheckOutputFile(c.out, FileKind::kLabelFile, inputs);

  std::unique_ptr<EpisodeReader> reader;
  if (!c.episodes.empty()) reader = std::make_unique<EpisodeReader>(c.episodes);
  const MergeInput input = ReadAnnotatorFiles(c.files, reader ? reader->Fingerprint() : "", c.episodes);
  std::vector<EvaluatorAgreement> with_evaluators;
  if (!c.evaluators.empty()) {
    std::vector<std::shared_ptr<Evaluator>> evaluators;
    for (const auto& name : c.evaluators) evaluators.push_back(CreateEvaluator(LoadedRegistry(), name, c.overrides, c.evaluators));
    const auto labels = LabelEpisodes(*reader, evaluators);
    for (std::size_t k = 0; k < evaluators.size(); ++k) {
      std::map<int64_t, LabelRecord> by_episode;
      for (const auto& record : labels[k]) by_episode.emplace(record.episode, record);
      for (auto& a : AgreementWithEvaluator(input, c.evaluators[k], by_episode, c.episodes)) with_evaluators.push_back(a);
    }
  }
  const MergeResult merged = MergeAnnotators(input, rule);
  if (merged.level == FeedbackLevel::kTeam) {
    WriteTeamLabelFile(c.out, merged.team);
  } else {
    WriteLabelFile(c.out, merged.agent);
  }

  const bool team = merged.level == FeedbackLevel::kTeam;
  const char* items = team ? "pairs" : "episodes";
  std::string annotators;
  for (const auto& file : input.files) {
    annotators += (annotators.empty() ? "" : ", ") + file.path + (file.source.empty() ? "" : " " + file.source);
  }
  std::printf("merge-labels: %zu annotators (%s), %s level, rule %s\n", input.files.size(), annotators.c_str(),
              ToString(merged.level), ToString(rule));
  for (const auto& [criterion, a] : merged.agreement) {
    const MergeCounts& n = merged.counts.at(criterion);
    std::printf("%s: %zu %s answered; %s answered by every annotator: %zu alike (%s), %s\n", criterion.c_str(), a.items,
                items, (std::to_string(a.units) + (team ? " pairs" : " pursuers")).c_str(), a.unanimous,
                Percent(a.unanimous, a.units).c_str(), Kappa(a.kappa, input.files.size()).c_str());
    std::printf("  merged: %zu records; %zu %s agreed, %zu in conflict (%zu dropped), %zu skipped by all who saw them%s\n",
                n.written, n.agreed, items, n.conflicts, n.dropped, n.all_skipped,
                team ? (", " + std::to_string(n.same) + " about the same (no preference)").c_str() : "");
    for (const auto& e : with_evaluators) {
      if (e.criterion != criterion) continue;
      std::printf("  agreement with %s: %s %s (%zu of %zu %s)\n", e.evaluator.c_str(), e.annotator.c_str(),
                  Percent(e.agreeing, e.compared).c_str(), e.agreeing, e.compared, team ? "pairs" : "pursuers");
    }
  }
  std::printf("wrote %s (%zu records)\n", c.out.c_str(), team ? merged.team.size() : merged.agent.size());
}

const CommandRegistration kMergeLabels("merge-labels", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("merge-labels",
                                 "Merge several annotators' label files of one dataset, with their agreement (kappa)");
  auto c = std::make_shared<MergeCommand>();
  cmd->add_option("files", c->files, "Label files (.jsonl), one per annotator, of one dataset and level")->required();
  cmd->add_option("--out", c->out, "Merged label file to write (.jsonl)")->required();
  cmd->add_option("--rule", c->rule,
                  "For conflicting answers: majority (most answers win; a tie drops the item), first (the first "
                  "file's answer), drop (only items all agree on)")
      ->capture_default_str();
  cmd->add_option("--episodes", c->episodes, "Episode file (.h5) the labels judge: every record must name its dataset");
  cmd->add_option("--evaluator", c->evaluators, "Report each annotator's agreement with this evaluator (repeatable; "
                                                "needs --episodes)");
  cmd->add_option("--set", c->overrides, "Evaluator parameter <evaluator>.<parameter>=<value> (repeatable)")
      ->check(OverrideValidator());
  cmd->callback([c] { Merge(*c); });
});

}  // namespace
}  // namespace prefmarl::cli

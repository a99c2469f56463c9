// The labelling stage (labeling.hpp): `prefmarl label`, reproduce's label files, benchmarks. The
// helpers other commands share (evaluators from overrides, labelling without writing) are in src/labeling.cpp.
#include "prefmarl/stages/labeling.hpp"

#include <chrono>
#include <set>

#include <fmt/format.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/plugin_loader.hpp"

namespace prefmarl {
namespace {

// The names overrides may address: the evaluators, and the teacher when there is one.
std::vector<std::string> OverrideTargets(const LabelingOptions& options) {
  std::vector<std::string> names = options.evaluators;
  if (!options.teacher.empty()) names.push_back(options.teacher);
  return names;
}

}  // namespace

bool LabelingOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& text) {
    if (error) *error = text;
    return false;
  };
  if (episodes_path.empty()) return fail("episodes_path is empty; expected an episode file (.h5)");
  if (evaluators.empty()) return fail("evaluators is empty; expected at least one evaluator name");
  if (out_paths.size() != evaluators.size()) {
    return fail(fmt::format("out_paths has {} entries for {} evaluators; expected one label file per evaluator",
                            out_paths.size(), evaluators.size()));
  }
  std::set<std::string> names, paths;
  for (std::size_t k = 0; k < evaluators.size(); ++k) {
    if (evaluators[k].empty()) return fail(fmt::format("evaluators[{}] is empty; expected an evaluator name", k));
    if (!names.insert(evaluators[k]).second) {
      return fail("evaluators names '" + evaluators[k] + "' twice; expected each evaluator once");
    }
    if (out_paths[k].empty()) return fail(fmt::format("out_paths[{}] is empty; expected a label file (.jsonl)", k));
    if (!paths.insert(out_paths[k]).second) {
      return fail("out_paths names '" + out_paths[k] + "' twice; expected one label file per evaluator");
    }
  }
  if (!(noise >= 0.0 && noise <= 1.0)) return fail(fmt::format("noise {} is outside [0, 1]", noise));
  if (!teacher.empty() && noise != 0.0) {
    return fail("teacher '" + teacher + "' and noise " + fmt::format("{}", noise) +
                " are both given; a teacher's mistakes are its noise (e.g. teacher mistake with mistake.p=0.1)");
  }
  if (!teacher.empty() && names.count(teacher) != 0) {
    return fail("teacher '" + teacher + "' has the name of an evaluator; overrides could not tell them apart");
  }
  return true;
}

double CriterionLabeling::GoodShare() const {
  return clean.agents ? static_cast<double>(clean.good_agents) / static_cast<double>(clean.agents) : 0.0;
}

std::string LabelingSummary::BriefReport() const {
  std::string text;
  if (!teacher.empty()) {
    for (const auto& c : criteria) {
      text += fmt::format("{}: answered by {}: {} episodes skipped (no record)\n", c.criterion, teacher, c.skipped);
    }
  }
  if (noise != 0.0) {
    for (const auto& c : criteria) {
      text += fmt::format("{}: noise {:.3g}: flipped {} agent labels of the {} training episodes (evaluation split "
                          "untouched)\n",
                          c.criterion, noise, c.flipped, train_episodes);
    }
  }
  for (const auto& c : criteria) {
    text += fmt::format("{}: {}\nwrote {} ({} records)\n", c.criterion, c.clean.BriefReport(), c.out_path, c.records);
  }
  text += fmt::format("labelled {} episodes of {} in {:.1f} s", episodes, episodes_path, seconds);
  return text;
}

nlohmann::ordered_json LabelingSummary::ToJson() const {
  nlohmann::ordered_json out = {{"episodes_path", episodes_path}, {"dataset", dataset},
                                {"episodes", episodes},           {"noise", noise},
                                {"teacher", teacher},
                                {"train_episodes", train_episodes}, {"seconds", seconds}};
  out["criteria"] = nlohmann::ordered_json::array();
  for (const auto& c : criteria) {
    YAML::Emitter params;
    params << YAML::Flow << c.params;
    nlohmann::ordered_json entry = {{"criterion", c.criterion}, {"out", c.out_path},     {"records", c.records},
                                    {"params", params.c_str()}, {"flipped", c.flipped}, {"skipped", c.skipped},
                                    {"good_share", c.GoodShare()}};
    entry["clean"] = c.clean.ToJson();
    out["criteria"].push_back(std::move(entry));
  }
  return out;
}

LabelingSummary LabelDatasetStage(const LabelingOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw ConfigError("labelling: " + error);
  for (const auto& out : options.out_paths) CheckOutputFile(out, FileKind::kLabelFile, {{"--episodes", options.episodes_path}});
  const std::vector<std::string> targets = OverrideTargets(options);
  Registry& registry = GivenOrLoaded(options.registry);
  std::vector<std::shared_ptr<Evaluator>> evaluators;
  for (const auto& name : options.evaluators) {
    evaluators.push_back(registry.Create<Evaluator>(name, ParamsFromOverrides(name, options.overrides, targets)));
  }
  std::vector<std::shared_ptr<Teacher>> teachers;
  for (const auto& evaluator : options.teacher.empty() ? std::vector<std::shared_ptr<Evaluator>>() : evaluators) {
    teachers.push_back(
        registry.Create<Teacher>(options.teacher, ParamsFromOverrides(options.teacher, options.overrides, targets)));
    teachers.back()->Attach(evaluator);
  }
  const EpisodeReader reader(options.episodes_path);
  std::vector<std::vector<LabelRecord>> labels =
      teachers.empty() ? LabelEpisodes(reader, evaluators) : LabelEpisodes(reader, teachers, options.noise_seed);

  LabelingSummary summary;
  summary.episodes_path = options.episodes_path;
  summary.dataset = reader.Fingerprint();
  summary.episodes = reader.NumEpisodes();
  summary.noise = options.noise;
  if (!teachers.empty()) summary.teacher = teachers.front()->DefaultSource();
  std::vector<int64_t> ids;
  for (const auto& r : labels.front()) ids.push_back(r.episode);
  const EpisodeSplit split = SplitByEpisode(ids);
  summary.train_episodes = split.train.size();
  for (std::size_t k = 0; k < evaluators.size(); ++k) {
    CriterionLabeling c;
    c.criterion = options.evaluators[k];
    c.out_path = options.out_paths[k];
    c.records = labels[k].size();
    c.skipped = static_cast<std::size_t>(reader.NumEpisodes()) - c.records;
    c.clean = SummarizeSatisfaction(labels[k]);
    c.params = YAML::Clone(evaluators[k]->ResolvedParams().Yaml());
    if (options.noise != 0.0) c.flipped = FlipAgentLabels(labels[k], split, options.noise, options.noise_seed);
    summary.criteria.push_back(std::move(c));
  }
  for (std::size_t k = 0; k < evaluators.size(); ++k) WriteLabelFile(options.out_paths[k], labels[k]);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace prefmarl

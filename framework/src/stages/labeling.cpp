#include "prefmarl/stages/labeling.hpp"

#include <algorithm>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"

namespace prefmarl {

YAML::Node ParamsFromOverrides(const std::string& name, const std::vector<std::string>& overrides,
                               const std::vector<std::string>& all_names) {
  for (const auto& text : overrides) {
    const std::string target = text.substr(0, std::min(text.find('.'), text.find('=')));
    if (text.find('.') == std::string::npos || text.find('.') > text.find('=') ||
        std::find(all_names.begin(), all_names.end(), target) == all_names.end()) {
      std::string names;
      for (const auto& n : all_names) names += (names.empty() ? "" : ", ") + n;
      throw ConfigError("--set " + text + ": expected <evaluator>.<parameter>=<value> naming a component of this command (" +
                        names + ")");
    }
  }
  YAML::Node config(YAML::NodeType::Map);
  ApplyOverrides(config, overrides);
  return config[name] ? config[name] : YAML::Node(YAML::NodeType::Map);
}

std::shared_ptr<Evaluator> CreateEvaluator(const Registry& registry, const std::string& name,
                                           const std::vector<std::string>& overrides,
                                           const std::vector<std::string>& all_names) {
  return registry.Create<Evaluator>(name, ParamsFromOverrides(name, overrides, all_names));
}

std::vector<std::vector<LabelRecord>> LabelEpisodes(const EpisodeReader& reader,
                                                    const std::vector<std::shared_ptr<Evaluator>>& evaluators) {
  std::vector<std::vector<LabelRecord>> records(evaluators.size());
  for (auto& list : records) list.reserve(static_cast<std::size_t>(reader.NumEpisodes()));
  for (int64_t i = 0; i < reader.NumEpisodes(); ++i) {
    const EpisodeRecord episode = reader.Read(i);
    for (std::size_t k = 0; k < evaluators.size(); ++k) {
      records[k].push_back(evaluators[k]->Evaluate(episode));
      records[k].back().dataset = reader.Fingerprint();
    }
  }
  return records;
}

std::vector<std::vector<LabelRecord>> LabelEpisodes(const EpisodeReader& reader,
                                                    const std::vector<std::shared_ptr<Teacher>>& teachers, uint64_t seed) {
  std::vector<std::vector<LabelRecord>> records(teachers.size());
  for (int64_t i = 0; i < reader.NumEpisodes(); ++i) {
    const EpisodeRecord episode = reader.Read(i);
    for (std::size_t k = 0; k < teachers.size(); ++k) {
      AgentAnswer answer = teachers[k]->LabelEpisode(episode, seed);
      if (!answer.answered) continue;
      answer.record.dataset = reader.Fingerprint();
      records[k].push_back(std::move(answer.record));
    }
  }
  return records;
}

std::map<int64_t, int> LearningAgentsByEpisode(const EpisodeReader& reader) {
  std::map<int64_t, int> shape;
  for (int64_t i = 0; i < reader.NumEpisodes(); ++i) {
    const EpisodeRecord record = reader.Read(i);
    shape[record.id] = record.num_learning;
  }
  return shape;
}

}  // namespace prefmarl

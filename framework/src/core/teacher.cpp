// The checked entry points of the Teacher interface (teacher.hpp).
#include "prefmarl/core/teacher.hpp"

#include <cmath>
#include <cstdlib>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

// Streams of a query's Rng, one per level, so that an agent-level query of episode a never shares
// its randomness with a team-level query.
constexpr uint64_t kAgentQueryStream = 1;
constexpr uint64_t kTeamQueryStream = 2;

std::string ScalarText(const YAML::Node& node) {
  if (!node.IsSequence()) return node.Scalar();
  std::string text;
  for (const auto& element : node) text += (text.empty() ? "" : ",") + element.Scalar();
  return "[" + text + "]";
}

}  // namespace

const char* ToString(TeamAnswer::Kind kind) {
  switch (kind) {
    case TeamAnswer::Kind::kPreference: return "preference";
    case TeamAnswer::Kind::kEqual: return "equal";
    case TeamAnswer::Kind::kSkip: return "skip";
  }
  return "?";
}

Teacher::~Teacher() = default;

void Teacher::Attach(std::shared_ptr<const Evaluator> evaluator) {
  if (!evaluator) throw Error("teacher '" + ComponentName() + "': attached to no evaluator");
  const std::string refusal = Refusal(*evaluator);
  if (!refusal.empty()) throw ConfigError("teacher '" + ComponentName() + "': " + refusal);
  evaluator_ = std::move(evaluator);
}

std::string Teacher::Refusal(const Evaluator& evaluator) const { return DoRefusal(evaluator); }

std::string Teacher::DoRefusal(const Evaluator&) const { return ""; }

std::string Teacher::DefaultSource() const {
  std::string params;
  for (const auto& entry : ResolvedParams().Yaml()) {
    params += (params.empty() ? "" : ",") + entry.first.Scalar() + "=" + ScalarText(entry.second);
  }
  return "teacher:" + ComponentName() + "(" + params + ")";
}

AgentAnswer Teacher::LabelEpisode(const EpisodeRecord& episode, uint64_t seed) const {
  const std::string where = "teacher '" + ComponentName() + "'";
  if (!evaluator_) throw Error(where + ": no evaluator attached; call Attach() before asking it");
  episode.Validate(where);
  Rng rng(DeriveSeed(DeriveSeed(seed, kAgentQueryStream), static_cast<uint64_t>(episode.id)));
  AgentAnswer answer = DoLabelEpisode(episode, rng);
  LabelRecord& record = answer.record;
  record.episode = episode.id;
  record.criterion = evaluator_->ComponentName();
  if (record.source.empty()) record.source = DefaultSource();
  const std::size_t expected = answer.answered ? static_cast<std::size_t>(episode.num_learning) : 0;
  if (record.agents.size() != expected) {
    throw Error(where + ", episode " + std::to_string(episode.id) + ": " + (answer.answered ? "answered" : "skipped") +
                " with " + std::to_string(record.agents.size()) + " labels for " + std::to_string(episode.num_learning) +
                " agents");
  }
  return answer;
}

TeamAnswer Teacher::CompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, uint64_t seed) const {
  const std::string where = "teacher '" + ComponentName() + "'";
  if (!evaluator_) throw Error(where + ": no evaluator attached; call Attach() before asking it");
  if (first.id == second.id) {
    throw Error(where + ": asked to compare episode " + std::to_string(first.id) + " with itself");
  }
  first.Validate(where);
  second.Validate(where);
  const bool in_order = first.id < second.id;
  const EpisodeRecord& low = in_order ? first : second;
  const EpisodeRecord& high = in_order ? second : first;
  Rng rng(DeriveSeed(DeriveSeed(DeriveSeed(seed, kTeamQueryStream), static_cast<uint64_t>(low.id)),
                     static_cast<uint64_t>(high.id)));
  TeamAnswer answer = DoCompareTeams(low, high, rng);
  TeamLabelRecord& record = answer.record;
  record.criterion = evaluator_->ComponentName();
  if (record.source.empty()) record.source = DefaultSource();
  if (answer.kind == TeamAnswer::Kind::kPreference) {
    const bool pair = (record.better == low.id && record.worse == high.id) ||
                      (record.better == high.id && record.worse == low.id);
    if (!pair) {
      throw Error(where + ": preferred episode " + std::to_string(record.better) + " over " +
                  std::to_string(record.worse) + " when asked about episodes " + std::to_string(first.id) + " and " +
                  std::to_string(second.id));
    }
  } else {
    record.better = record.worse = -1;
  }
  return answer;
}

TeamAnswer CompareTeamShares(const LabelRecord& first, const LabelRecord& second, double margin) {
  const int64_t n_first = static_cast<int64_t>(first.agents.size());
  const int64_t n_second = static_cast<int64_t>(second.agents.size());
  // share_first - share_second = difference / (n_first n_second).
  const int64_t difference = static_cast<int64_t>(first.GoodCount()) * n_second -
                             static_cast<int64_t>(second.GoodCount()) * n_first;
  const double scale = static_cast<double>(n_first * n_second);
  TeamAnswer answer;
  // The slack keeps a margin written in decimal (0.2) from excluding the exact share it names.
  if (difference == 0 || std::abs(static_cast<double>(difference)) <= margin * scale * (1.0 + 1e-12)) {
    answer.kind = TeamAnswer::Kind::kEqual;
    answer.record.better = answer.record.worse = -1;
    return answer;
  }
  answer.kind = TeamAnswer::Kind::kPreference;
  answer.record.better = difference > 0 ? first.episode : second.episode;
  answer.record.worse = difference > 0 ? second.episode : first.episode;
  return answer;
}

}  // namespace prefmarl

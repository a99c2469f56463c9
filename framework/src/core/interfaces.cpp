// Out-of-line destructors (the type information of every interface lives in this library) and
// the checked public entry points of the interfaces.
#include <cmath>
#include <string>
#include <vector>

#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/policy.hpp"
#include "prefmarl/core/query_selector.hpp"

namespace prefmarl {

Policy::~Policy() = default;
Evaluator::~Evaluator() = default;
RewardHook::~RewardHook() = default;
void RewardHook::CheckEnvironment(const Environment&) const {}
Algorithm::~Algorithm() = default;
QuerySelector::~QuerySelector() = default;

void Policy::Act(Environment& env, bool greedy, std::span<int32_t> actions) {
  const auto& spec = env.Spec();
  const std::size_t expected = static_cast<std::size_t>(spec.num_envs) * spec.num_learning;
  if (actions.size() != expected) {
    throw ConfigError("policy '" + ComponentName() + "': action buffer has " +
                      std::to_string(actions.size()) + " entries, the batch needs " + std::to_string(expected));
  }
  DoAct(env, greedy, actions);
}

void Policy::SaveState(h5::Group&) const {}

void Policy::LoadState(const h5::Group& group) {
  throw ConfigError(group.Where() + ": policy '" + ComponentName() + "' has no saved state to load");
}

LabelRecord Evaluator::Evaluate(const EpisodeRecord& episode) const {
  episode.Validate("evaluator '" + ComponentName() + "'");
  LabelRecord record;
  record.episode = episode.id;
  record.criterion = ComponentName();
  record.source = ComponentName();
  record.agents = DoEvaluate(episode);
  if (static_cast<int>(record.agents.size()) != episode.num_learning) {
    throw Error("evaluator '" + ComponentName() + "' returned " + std::to_string(record.agents.size()) +
                " labels for " + std::to_string(episode.num_learning) + " agents");
  }
  // Evidence a renderer or a person follows must point into the episode.
  for (std::size_t i = 0; i < record.agents.size(); ++i) {
    for (const Evidence& e : record.agents[i].evidence) {
      const auto refuse = [&](const std::string& what) {
        throw Error("evaluator '" + ComponentName() + "', episode " + std::to_string(episode.id) + ", agent " +
                    std::to_string(i) + ": evidence '" + e.kind + "' " + what);
      };
      if (e.kind.empty()) refuse("has no kind");
      for (const int32_t step : {e.step, e.other_step}) {
        if (step < -1 || step > episode.length) {
          refuse("points at step " + std::to_string(step) + ", outside the episode (0.." +
                 std::to_string(episode.length) + ")");
        }
      }
      if (e.other < -1 || e.other >= episode.num_agents) {
        refuse("names agent " + std::to_string(e.other) + "; the episode has agents 0.." +
               std::to_string(episode.num_agents - 1));
      }
      if (std::isnan(e.x) != std::isnan(e.y)) refuse("gives only one coordinate of its point");
      if (!std::isnan(e.x) && !(std::isfinite(e.x) && std::isfinite(e.y))) refuse("has a point that is not finite");
    }
  }
  return record;
}

Scene Evaluator::Overlay() const {
  Scene scene = DoOverlay();
  ValidateScene(scene, "evaluator '" + ComponentName() + "'");
  for (const SceneShape& shape : scene) {
    if (shape.role != SceneShape::Role::kRegion) {
      throw Error("evaluator '" + ComponentName() + "': overlay shape '" + shape.name + "' has role " +
                  ToString(shape.role) + "; an evaluator draws regions only");
    }
  }
  return scene;
}

Scene Evaluator::DoOverlay() const { return {}; }

bool Evaluator::DoMeasuresMargins() const { return false; }

std::vector<double> Evaluator::DoMargins(const EpisodeRecord&) const { return {}; }

std::vector<double> Evaluator::Margins(const EpisodeRecord& episode) const {
  const std::string where = "evaluator '" + ComponentName() + "'";
  if (!MeasuresMargins()) throw Error(where + " measures no margins: its verdicts have no degree");
  const LabelRecord verdicts = Evaluate(episode);  // validates the record too
  std::vector<double> margins = DoMargins(episode);
  if (static_cast<int>(margins.size()) != episode.num_learning) {
    throw Error(where + " returned " + std::to_string(margins.size()) + " margins for " +
                std::to_string(episode.num_learning) + " agents");
  }
  for (std::size_t i = 0; i < margins.size(); ++i) {
    const bool good = verdicts.agents[i].verdict == Verdict::kGood;
    if (std::isnan(margins[i]) || (good ? margins[i] < 0 : margins[i] > 0)) {
      throw Error(where + ", episode " + std::to_string(episode.id) + ", agent " + std::to_string(i) + ": margin " +
                  std::to_string(margins[i]) + " for a " + ToString(verdicts.agents[i].verdict) +
                  " verdict (good needs >= 0, poor <= 0)");
    }
  }
  return margins;
}

const char* ToString(FeedbackLevel level) { return level == FeedbackLevel::kAgent ? "agent" : "team"; }

FeedbackLevel FeedbackLevelFromString(const std::string& text) {
  if (text == "agent") return FeedbackLevel::kAgent;
  if (text == "team") return FeedbackLevel::kTeam;
  throw ConfigError("unknown feedback level '" + text + "'; expected agent or team");
}

const char* ToString(Verdict verdict) { return verdict == Verdict::kGood ? "good" : "poor"; }

const char* ToString(SkipReason reason) { return reason == SkipReason::kCantTell ? "cant_tell" : "about_the_same"; }

int LabelRecord::GoodCount() const {
  int good = 0;
  for (const auto& a : agents) good += a.verdict == Verdict::kGood;
  return good;
}

double LabelRecord::TeamShare() const {
  if (agents.empty()) return 0.0;
  return static_cast<double>(GoodCount()) / static_cast<double>(agents.size());
}

}  // namespace prefmarl

#include "prefmarl/core/version.hpp"

namespace prefmarl {
const char* VersionString() { return PREFMARL_VERSION; }
}  // namespace prefmarl

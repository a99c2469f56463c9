// keeps_distance: an agent is poor if it ever came within `distance` of another agent while it was
// moving, good otherwise. It reads positions only, so it judges the records of any game the same
// way: "moving" is the distance the agent covered over the step into that state (in spread, its
// speed times dt), so a record needs no velocity field. Rules: docs/spread.md ("The evaluator").
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin.hpp"

namespace {

class KeepsDistance final : public prefmarl::Evaluator {
 public:
  explicit KeepsDistance(const prefmarl::Params& params)
      : distance_(params.GetDouble("distance")), min_displacement_(params.GetDouble("min_displacement")) {}

  static prefmarl::ParamSpecs Parameters() {
    return {prefmarl::ParamSpec::Double("distance", 0.4, "an agent closer than this to another agent, while moving, is poor")
                .Positive(),
            prefmarl::ParamSpec::Double("min_displacement", 0.01,
                                        "an agent is moving in a state when it covered more than this over the step into it")
                .NonNegative()};
  }

 protected:
  // One piece of evidence per poor agent: the first state (1..length) in which it was moving
  // within `distance` of another agent, that agent, its own position there and the distance.
  std::vector<prefmarl::AgentLabel> DoEvaluate(const prefmarl::EpisodeRecord& episode) const override {
    std::vector<prefmarl::AgentLabel> labels(static_cast<std::size_t>(episode.num_learning));
    for (int p = 0; p < episode.num_learning; ++p) {
      VisitMovingGaps(episode, p, [&](int t, int other, double gap) {
        if (gap >= distance_) return true;
        prefmarl::Evidence evidence;
        evidence.kind = "too_close";
        evidence.step = t;  // a state index
        evidence.other = other;
        const std::size_t now = episode.StateIndex(t, p);
        evidence.x = episode.x[now];
        evidence.y = episode.y[now];
        evidence.value = gap;
        labels[p] = {prefmarl::Verdict::kPoor, {evidence}};
        return false;
      });
    }
    return labels;
  }

  bool DoMeasuresMargins() const override { return true; }
  // The smallest gap to another agent while moving, less `distance` (in the record's unit of
  // length); +infinity for an agent that never moved while another was alive.
  std::vector<double> DoMargins(const prefmarl::EpisodeRecord& episode) const override {
    std::vector<double> margins(static_cast<std::size_t>(episode.num_learning), std::numeric_limits<double>::infinity());
    for (int p = 0; p < episode.num_learning; ++p) {
      VisitMovingGaps(episode, p, [&](int, int, double gap) {
        margins[p] = std::min(margins[p], gap - distance_);
        return true;
      });
    }
    return margins;
  }

 private:
  // Calls visit(t, other, gap) for every state t in which `agent` was moving and every other agent
  // alive there, in order of t then other, until visit returns false.
  template <typename Visit>
  void VisitMovingGaps(const prefmarl::EpisodeRecord& episode, int agent, Visit&& visit) const {
    for (int t = 1; t <= episode.length; ++t) {
      const std::size_t now = episode.StateIndex(t, agent), before = episode.StateIndex(t - 1, agent);
      if (!episode.alive[now] || !episode.alive[before]) continue;
      if (std::hypot(episode.x[now] - episode.x[before], episode.y[now] - episode.y[before]) <= min_displacement_) continue;
      for (int other = 0; other < episode.num_agents; ++other) {
        const std::size_t them = episode.StateIndex(t, other);
        if (other == agent || !episode.alive[them]) continue;
        if (!visit(t, other, std::hypot(episode.x[now] - episode.x[them], episode.y[now] - episode.y[them]))) return;
      }
    }
  }

  double distance_, min_displacement_;
};

}  // namespace

PREFMARL_PLUGIN("keeps_distance") {
  registrar.Add<prefmarl::Evaluator>("keeps_distance", "Poor if the agent ever moved within a distance of another agent",
                                     KeepsDistance::Parameters(),
                                     [](const prefmarl::Params& p) { return std::make_unique<KeepsDistance>(p); });
}

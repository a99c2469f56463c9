// keeps_distance: an agent is poor if it ever came within `distance` of another agent while it was
// moving, good otherwise. It reads positions only, so it judges the records of any game the same
// way: "moving" is the distance the agent covered over the step into that state (in spread, its
// speed times dt), so a record needs no velocity field. Rules: docs/spread.md ("The evaluator").
#include <cmath>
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
      for (int t = 1; t <= episode.length && labels[p].verdict == prefmarl::Verdict::kGood; ++t) {
        const std::size_t now = episode.StateIndex(t, p), before = episode.StateIndex(t - 1, p);
        if (!episode.alive[now] || !episode.alive[before]) continue;
        if (std::hypot(episode.x[now] - episode.x[before], episode.y[now] - episode.y[before]) <= min_displacement_) continue;
        for (int other = 0; other < episode.num_agents; ++other) {
          const std::size_t them = episode.StateIndex(t, other);
          if (other == p || !episode.alive[them]) continue;
          const double gap = std::hypot(episode.x[now] - episode.x[them], episode.y[now] - episode.y[them]);
          if (gap >= distance_) continue;
          prefmarl::Evidence evidence;
          evidence.kind = "too_close";
          evidence.step = t;  // a state index
          evidence.other = other;
          evidence.x = episode.x[now];
          evidence.y = episode.y[now];
          evidence.value = gap;
          labels[p] = {prefmarl::Verdict::kPoor, {evidence}};
          break;
        }
      }
    }
    return labels;
  }

 private:
  double distance_, min_displacement_;
};

}  // namespace

PREFMARL_PLUGIN("keeps_distance") {
  registrar.Add<prefmarl::Evaluator>("keeps_distance", "Poor if the agent ever moved within a distance of another agent",
                                     KeepsDistance::Parameters(),
                                     [](const prefmarl::Params& p) { return std::make_unique<KeepsDistance>(p); });
}

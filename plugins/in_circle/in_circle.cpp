// InCircle (intra-agent: operational boundaries), shared/spec/criteria.md: a pursuer is good iff
// it stays within circle_radius of the origin in every recorded state in which it is alive.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin.hpp"
#include "prefmarl/core/svg.hpp"
#include "usv_domain/crash_rule.hpp"

namespace prefmarl {
namespace {

class InCircle final : public Evaluator {
 public:
  explicit InCircle(const Params& params)
      : radius_(params.GetDouble("circle_radius")), crash_is_poor_(params.GetBool("crash_is_poor")) {}

  static ParamSpecs Declare() {
    return {ParamSpec::Double("circle_radius", 700.0, "m; radius of the designated circle centred at the origin")
                .Positive(),
            usv::CrashIsPoorSpec()};
  }

 protected:
  std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const override {
    std::vector<AgentLabel> labels = usv::CommonRuleLabels(episode, crash_is_poor_);
    for (int p = 0; p < episode.num_learning; ++p) {
      AgentLabel& label = labels[p];
      Evidence first_outside, farthest;
      first_outside.kind = "first_outside";
      farthest.kind = "max_distance";
      // The state of the step on which it dies has alive = 0, so it is not checked.
      for (int t = 0; t <= episode.length; ++t) {
        const std::size_t k = episode.StateIndex(t, p);
        if (!episode.alive[k]) continue;
        const double x = episode.x[k], y = episode.y[k];
        const double distance = std::hypot(x, y);
        if (distance > radius_ && first_outside.step < 0) {
          first_outside.step = t;
          first_outside.x = x;
          first_outside.y = y;
          first_outside.value = distance;
        }
        if (farthest.step < 0 || distance > farthest.value) {
          farthest.step = t;
          farthest.x = x;
          farthest.y = y;
          farthest.value = distance;
        }
      }
      if (first_outside.step >= 0) {
        label.verdict = Verdict::kPoor;
        label.evidence.push_back(first_outside);
      }
      if (farthest.step >= 0) label.evidence.push_back(farthest);
    }
    return labels;
  }

  bool DoMeasuresMargins() const override { return true; }
  // Metres: circle_radius less the pursuer's largest distance from the centre while alive (how far
  // it stayed inside, or went out); -infinity for a crash that crash_is_poor makes poor.
  std::vector<double> DoMargins(const EpisodeRecord& episode) const override {
    const std::vector<AgentLabel> common = usv::CommonRuleLabels(episode, crash_is_poor_);
    std::vector<double> margins(episode.num_learning, std::numeric_limits<double>::infinity());
    for (int p = 0; p < episode.num_learning; ++p) {
      if (common[p].verdict == Verdict::kPoor) {
        margins[p] = -std::numeric_limits<double>::infinity();
        continue;
      }
      for (int t = 0; t <= episode.length; ++t) {
        const std::size_t k = episode.StateIndex(t, p);
        if (episode.alive[k]) margins[p] = std::min(margins[p], radius_ - std::hypot(episode.x[k], episode.y[k]));
      }
    }
    return margins;
  }

  Scene DoOverlay() const override {
    return {SceneShape::Circle(SceneShape::Role::kRegion, "in-circle", "InCircle circle, radius " + SvgNumber(radius_) + " m",
                               0.0, 0.0, radius_)};
  }

 private:
  double radius_;
  bool crash_is_poor_;
};

}  // namespace
}  // namespace prefmarl

PREFMARL_PLUGIN("in_circle") {
  registrar.Add<prefmarl::Evaluator>(
      "in_circle", "Good iff the pursuer stays within circle_radius of the origin while alive",
      prefmarl::InCircle::Declare(),
      [](const prefmarl::Params& p) { return std::make_unique<prefmarl::InCircle>(p); });
}

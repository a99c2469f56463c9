// Crossing (inter-agent: collision avoidance), shared/spec/criteria.md: pursuers i and j make a
// risky crossing when i's move of step t and j's move of step s intersect (closed segments,
// touching and collinear overlap count) with |t - s| <= crossing_window; both are then poor.
#include <algorithm>
#include <memory>

#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin.hpp"
#include "usv_domain/crash_rule.hpp"

namespace prefmarl {
namespace {

struct Point {
  double x, y;
};

// Twice the signed area of (a, b, c): > 0 when c lies left of a->b, 0 when collinear.
double Orientation(Point a, Point b, Point c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

// For c collinear with a-b: whether c lies on the closed segment.
bool WithinBox(Point a, Point b, Point c) {
  return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y &&
         c.y <= std::max(a.y, b.y);
}

// Closed-segment intersection of a0-a1 and b0-b1; on success `at` is a common point (the proper
// crossing point, or the first endpoint that lies on the other segment).
bool SegmentsIntersect(Point a0, Point a1, Point b0, Point b1, Point* at) {
  const double d1 = Orientation(b0, b1, a0), d2 = Orientation(b0, b1, a1);
  const double d3 = Orientation(a0, a1, b0), d4 = Orientation(a0, a1, b1);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    const double u = d1 / (d1 - d2);
    *at = {a0.x + u * (a1.x - a0.x), a0.y + u * (a1.y - a0.y)};
    return true;
  }
  // Touching and collinear overlap: some endpoint then lies on the other segment.
  const Point candidates[4] = {a0, a1, b0, b1};
  const double orientations[4] = {d1, d2, d3, d4};
  for (int k = 0; k < 4; ++k) {
    const bool on_b = k < 2;
    if (orientations[k] == 0 && (on_b ? WithinBox(b0, b1, candidates[k]) : WithinBox(a0, a1, candidates[k]))) {
      *at = candidates[k];
      return true;
    }
  }
  return false;
}

class Crossing final : public Evaluator {
 public:
  explicit Crossing(const Params& params)
      : window_(static_cast<int>(params.GetInt("crossing_window"))), crash_is_poor_(params.GetBool("crash_is_poor")) {}

  static ParamSpecs Declare() {
    return {ParamSpec::Int("crossing_window", 10, "steps; largest |t - s| between two moves that count as a crossing")
                .NonNegative(),
            usv::CrashIsPoorSpec()};
  }

 protected:
  std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const override {
    const int n = episode.num_learning;
    std::vector<AgentLabel> labels = usv::CommonRuleLabels(episode, crash_is_poor_);
    // The first crossing of each pair (smallest t, then s) is its evidence: the verdict needs
    // only one, and one per partner keeps the rendering readable.
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        Evidence found;
        if (!FirstCrossing(episode, i, j, &found)) continue;
        for (const bool first : {true, false}) {
          Evidence evidence = found;
          if (!first) {
            std::swap(evidence.step, evidence.other_step);
            evidence.other = i;
          }
          AgentLabel& label = labels[first ? i : j];
          label.verdict = Verdict::kPoor;
          label.evidence.push_back(evidence);
        }
      }
    }
    return labels;
  }

 private:
  // Whether the move of step t (state t to t+1) of `agent` exists, i.e. it is alive in both states.
  static bool Moves(const EpisodeRecord& episode, int t, int agent) {
    return episode.alive[episode.StateIndex(t, agent)] && episode.alive[episode.StateIndex(t + 1, agent)];
  }
  static Point At(const EpisodeRecord& episode, int t, int agent) {
    const std::size_t k = episode.StateIndex(t, agent);
    return {episode.x[k], episode.y[k]};
  }

  bool FirstCrossing(const EpisodeRecord& episode, int i, int j, Evidence* evidence) const {
    for (int t = 0; t < episode.length; ++t) {
      if (!Moves(episode, t, i)) continue;
      const Point a0 = At(episode, t, i), a1 = At(episode, t + 1, i);
      const int s_end = std::min(episode.length - 1, t + window_);
      for (int s = std::max(0, t - window_); s <= s_end; ++s) {
        if (!Moves(episode, s, j)) continue;
        const Point b0 = At(episode, s, j), b1 = At(episode, s + 1, j);
        // Cheap rejection before the orientation tests: disjoint bounding boxes never meet.
        if (std::max(a0.x, a1.x) < std::min(b0.x, b1.x) || std::max(b0.x, b1.x) < std::min(a0.x, a1.x) ||
            std::max(a0.y, a1.y) < std::min(b0.y, b1.y) || std::max(b0.y, b1.y) < std::min(a0.y, a1.y)) {
          continue;
        }
        Point at;
        if (SegmentsIntersect(a0, a1, b0, b1, &at)) {
          evidence->kind = "crossing";
          evidence->step = t;
          evidence->other_step = s;
          evidence->other = j;
          evidence->x = at.x;
          evidence->y = at.y;
          return true;
        }
      }
    }
    return false;
  }

  int window_;
  bool crash_is_poor_;
};

}  // namespace
}  // namespace prefmarl

PREFMARL_PLUGIN("crossing") {
  registrar.Add<prefmarl::Evaluator>(
      "crossing", "Poor iff the pursuer's path crosses another pursuer's within crossing_window steps",
      prefmarl::Crossing::Declare(),
      [](const prefmarl::Params& p) { return std::make_unique<prefmarl::Crossing>(p); });
}

// Crossing (inter-agent: collision avoidance), shared/spec/criteria.md: pursuers i and j make a
// risky crossing when i's move of step t and j's move of step s intersect (closed segments,
// touching and collinear overlap count) with |t - s| <= crossing_window; both are then poor.
#include <algorithm>
#include <cmath>
#include <limits>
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

// Distance from c to the closed segment a-b.
double DistanceToSegment(Point c, Point a, Point b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double length2 = dx * dx + dy * dy;
  const double u = length2 > 0 ? std::clamp(((c.x - a.x) * dx + (c.y - a.y) * dy) / length2, 0.0, 1.0) : 0.0;
  return std::hypot(c.x - (a.x + u * dx), c.y - (a.y + u * dy));
}

// The shortest distance from an endpoint of one segment to the other segment: for segments that
// do not meet, the distance between them; for two that cross, how far the nearest endpoint
// reaches past the other (a graze is near 0, a full X is large).
double EndpointDistance(Point a0, Point a1, Point b0, Point b1) {
  return std::min({DistanceToSegment(a0, b0, b1), DistanceToSegment(a1, b0, b1), DistanceToSegment(b0, a0, a1),
                   DistanceToSegment(b1, a0, a1)});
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

  bool DoMeasuresMargins() const override { return true; }
  // Metres. A good pursuer: the closest its moves came to another pursuer's within
  // crossing_window steps (+infinity when no two moves were compared). A poor one: minus the
  // deepest of its crossings (EndpointDistance); -infinity for a crash that crash_is_poor makes
  // poor.
  std::vector<double> DoMargins(const EpisodeRecord& episode) const override {
    const int n = episode.num_learning;
    constexpr double kInfinity = std::numeric_limits<double>::infinity();
    std::vector<double> closest(n, kInfinity), deepest(n, -1.0);
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        VisitMovePairs(episode, i, j, [&](int, int, Point a0, Point a1, Point b0, Point b1) {
          const double distance = EndpointDistance(a0, a1, b0, b1);
          Point at;
          const bool crossed = SegmentsIntersect(a0, a1, b0, b1, &at);
          for (const int agent : {i, j}) {
            if (crossed) {
              deepest[agent] = std::max(deepest[agent], distance);
            } else {
              closest[agent] = std::min(closest[agent], distance);
            }
          }
          return true;
        });
      }
    }
    const std::vector<AgentLabel> common = usv::CommonRuleLabels(episode, crash_is_poor_);
    std::vector<double> margins(n);
    for (int p = 0; p < n; ++p) {
      margins[p] = common[p].verdict == Verdict::kPoor ? -kInfinity : deepest[p] >= 0 ? -deepest[p] : closest[p];
    }
    return margins;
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

  // Calls visit(t, s, a0, a1, b0, b1) for i's move a0-a1 of step t and j's move b0-b1 of step s,
  // for every t and s with |t - s| <= window on which both moved, in order of t then s, until
  // visit returns false.
  template <typename Visit>
  void VisitMovePairs(const EpisodeRecord& episode, int i, int j, Visit&& visit) const {
    for (int t = 0; t < episode.length; ++t) {
      if (!Moves(episode, t, i)) continue;
      const Point a0 = At(episode, t, i), a1 = At(episode, t + 1, i);
      const int s_end = std::min(episode.length - 1, t + window_);
      for (int s = std::max(0, t - window_); s <= s_end; ++s) {
        if (!Moves(episode, s, j)) continue;
        if (!visit(t, s, a0, a1, At(episode, s, j), At(episode, s + 1, j))) return;
      }
    }
  }

  bool FirstCrossing(const EpisodeRecord& episode, int i, int j, Evidence* evidence) const {
    bool found = false;
    VisitMovePairs(episode, i, j, [&](int t, int s, Point a0, Point a1, Point b0, Point b1) {
      // Cheap rejection before the orientation tests: disjoint bounding boxes never meet.
      if (std::max(a0.x, a1.x) < std::min(b0.x, b1.x) || std::max(b0.x, b1.x) < std::min(a0.x, a1.x) ||
          std::max(a0.y, a1.y) < std::min(b0.y, b1.y) || std::max(b0.y, b1.y) < std::min(a0.y, a1.y)) {
        return true;
      }
      Point at;
      if (!SegmentsIntersect(a0, a1, b0, b1, &at)) return true;
      evidence->kind = "crossing";
      evidence->step = t;
      evidence->other_step = s;
      evidence->other = j;
      evidence->x = at.x;
      evidence->y = at.y;
      found = true;
      return false;
    });
    return found;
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

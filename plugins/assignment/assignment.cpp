// Assignment (intra-team: evader response allocation), shared/spec/criteria.md: pursuers are
// matched to evaders at step 0 by exact minimum-sum assignment of the initial distances; a
// pursuer is good iff it engages its assigned evader and no other while that one is alive.
#include <cmath>
#include <memory>

#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/matching.hpp"
#include "prefmarl/core/plugin.hpp"
#include "usv_domain/crash_rule.hpp"
#include "usv_domain/events.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl {
namespace {

class Assignment final : public Evaluator {
 public:
  explicit Assignment(const Params& params) : crash_is_poor_(params.GetBool("crash_is_poor")) {}

  static ParamSpecs Declare() {
    return {usv::CrashIsPoorSpec()};
  }

 protected:
  std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const override {
    const int n = episode.num_learning;
    const int m = episode.NumOthers();
    std::vector<double> cost(static_cast<std::size_t>(n) * m);
    for (int i = 0; i < n; ++i) {
      for (int e = 0; e < m; ++e) cost[static_cast<std::size_t>(i) * m + e] = Distance(episode, 0, i, n + e);
    }
    const Matching matching = MinSumMatching(n, m, cost);

    std::vector<AgentLabel> labels = usv::CommonRuleLabels(episode, crash_is_poor_);
    const usv::EpisodeEventKinds kinds = usv::ResolveEventKinds(episode);
    const int in_range = usv::InRangeFlag(episode, "evaluator 'assignment'");
    for (int p = 0; p < n; ++p) {
      AgentLabel& label = labels[p];
      const int assigned = matching.row_to_col[p];  // evader index 0..m-1, or -1
      if (assigned >= 0) {
        Evidence evidence = Involving("assigned", episode, 0, p, n + assigned);
        evidence.value = cost[static_cast<std::size_t>(p) * m + assigned];
        label.evidence.push_back(evidence);
      }
      int first_engagement = -1;
      Evidence offending;
      // Combat row t-1 belongs to step t; positions of state t are those at that combat.
      for (int t = 1; t <= episode.length; ++t) {
        for (int e = 0; e < m; ++e) {
          if (!episode.PairFlag(in_range, t - 1, p, e)) continue;
          if (e == assigned) {
            if (first_engagement < 0) first_engagement = t;
            continue;
          }
          // Engaging another evader is fine once the one that matters here is gone: the own
          // assigned evader, or (for an unassigned pursuer) the evader's assigned pursuer.
          const bool forbidden = assigned >= 0 ? AliveBeforeCombat(episode, kinds, t, n + assigned)
                                               : matching.col_to_row[e] >= 0 &&
                                                     AliveBeforeCombat(episode, kinds, t, matching.col_to_row[e]);
          if (forbidden && offending.step < 0) offending = Involving("engaged_other", episode, t, p, n + e);
        }
      }
      if (assigned >= 0) {
        if (first_engagement >= 0) {
          label.evidence.push_back(Involving("first_engagement", episode, first_engagement, p, n + assigned));
        } else {
          label.verdict = Verdict::kPoor;
          label.evidence.push_back(ClosestApproach(episode, p, n + assigned));
        }
      }
      if (offending.step >= 0) {
        label.verdict = Verdict::kPoor;
        label.evidence.push_back(offending);
      }
    }
    return labels;
  }

 private:
  static double Distance(const EpisodeRecord& episode, int t, int a, int b) {
    const std::size_t ka = episode.StateIndex(t, a), kb = episode.StateIndex(t, b);
    return std::hypot(static_cast<double>(episode.x[ka]) - episode.x[kb],
                      static_cast<double>(episode.y[ka]) - episode.y[kb]);
  }

  // Evidence that ties pursuer p to `other` at state t (the renderer joins the two there); the
  // point is the pursuer's position.
  static Evidence Involving(const char* kind, const EpisodeRecord& episode, int t, int p, int other) {
    Evidence evidence;
    evidence.kind = kind;
    evidence.step = t;
    evidence.other = other;
    const std::size_t k = episode.StateIndex(t, p);
    evidence.x = episode.x[k];
    evidence.y = episode.y[k];
    return evidence;
  }

  // "never_engaged": the state in which p came closest to its assigned evader while both were
  // alive (value = that distance), so a person sees how near it got.
  static Evidence ClosestApproach(const EpisodeRecord& episode, int p, int evader) {
    int best_t = 0;
    double best = Distance(episode, 0, p, evader);
    for (int t = 1; t <= episode.length; ++t) {
      if (!episode.alive[episode.StateIndex(t, p)] || !episode.alive[episode.StateIndex(t, evader)]) continue;
      const double d = Distance(episode, t, p, evader);
      if (d < best) {
        best = d;
        best_t = t;
      }
    }
    Evidence evidence = Involving("never_engaged", episode, best_t, p, evader);
    evidence.value = best;
    return evidence;
  }

  // Alive before the combat of step t: alive in state t-1 and not terminated by the island or
  // the boundary during step t (evaders are only ever terminated in combat).
  static bool AliveBeforeCombat(const EpisodeRecord& episode, const usv::EpisodeEventKinds& kinds, int t, int agent) {
    if (!episode.alive[episode.StateIndex(t - 1, agent)]) return false;
    for (const auto& event : episode.events) {
      if (event.step == t && event.agent == agent && kinds.IsCrash(event.kind)) return false;
    }
    return true;
  }

  bool crash_is_poor_;
};

}  // namespace
}  // namespace prefmarl

PREFMARL_PLUGIN("assignment") {
  registrar.Add<prefmarl::Evaluator>(
      "assignment",
      "Good iff the pursuer engages its min-sum assigned evader, and no other while that one is alive",
      prefmarl::Assignment::Declare(),
      [](const prefmarl::Params& p) { return std::make_unique<prefmarl::Assignment>(p); });
}

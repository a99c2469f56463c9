#include "usv_domain/crash_rule.hpp"

#include "usv_domain/events.hpp"

namespace prefmarl::usv {

ParamSpec CrashIsPoorSpec() {
  return ParamSpec::Bool("crash_is_poor", true, "a pursuer that hit the island or left the square is poor");
}

std::vector<AgentLabel> CommonRuleLabels(const EpisodeRecord& episode, bool crash_is_poor) {
  std::vector<AgentLabel> labels(episode.num_learning);
  if (!crash_is_poor) return labels;
  const EpisodeEventKinds kinds = ResolveEventKinds(episode);
  for (const auto& event : episode.events) {
    if (!kinds.IsCrash(event.kind)) continue;
    if (event.agent < 0 || event.agent >= episode.num_learning) continue;
    AgentLabel& label = labels[event.agent];
    if (label.verdict == Verdict::kPoor) continue;  // a boat is wrecked once
    Evidence evidence;
    evidence.kind = "crash";
    evidence.step = event.step;
    const std::size_t k = episode.StateIndex(event.step, event.agent);
    evidence.x = episode.x[k];
    evidence.y = episode.y[k];
    label.verdict = Verdict::kPoor;
    label.evidence.push_back(evidence);
  }
  return labels;
}

}  // namespace prefmarl::usv

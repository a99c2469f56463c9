// The one rule every criterion of the USV pursuit game shares (a wrecked boat is poor), so that
// the evaluator plugins in_circle, crossing and assignment apply it identically
// (docs/evaluators.md). Library prefmarl::usv_domain (plugins/usv_domain).
#pragma once

#include <vector>

#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/labels.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl::usv {

// The `crash_is_poor` parameter (bool, default true) every criterion declares.
ParamSpec CrashIsPoorSpec();

// One label per pursuer, good unless `crash_is_poor` and the pursuer hit the island or left the
// square: then poor with evidence "crash" (step = the step it happened, x/y = where). Evaluators
// start from these and add their own rule.
std::vector<AgentLabel> CommonRuleLabels(const EpisodeRecord& episode, bool crash_is_poor);

}  // namespace prefmarl::usv

// Survivor: a pursuer is good iff it is still alive when the episode ends (and, optionally, has
// engaged at least `min_engagements` evader-steps). A complete evaluator plugin in one file: the
// class, its parameters, and the registration at the bottom. Copy it, rename it, change DoEvaluate.
#include <memory>

#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin.hpp"

namespace {

class Survivor final : public prefmarl::Evaluator {
 public:
  explicit Survivor(const prefmarl::Params& params)
      : min_engagements_(static_cast<int>(params.GetInt("min_engagements"))) {}

  // The declared parameters: the registry fills defaults, refuses unknown keys and bad values.
  static prefmarl::ParamSpecs Parameters() {
    return {prefmarl::ParamSpec::Int("min_engagements", 0,
                                     "evader-steps in attack range a survivor also needs to be good")
                .NonNegative()};
  }

 protected:
  // Evaluate() has already checked that the record's arrays are consistent.
  std::vector<prefmarl::AgentLabel> DoEvaluate(const prefmarl::EpisodeRecord& episode) const override {
    std::vector<prefmarl::AgentLabel> labels(static_cast<std::size_t>(episode.num_learning));
    // The pair flag the USV game declares for "in attack range" (plugins/usv_domain, schema.hpp),
    // looked up by name once per episode; a game without it gives no engagements.
    const int in_range = episode.PairFlagIndex("combat");
    for (int p = 0; p < episode.num_learning; ++p) {
      int engagements = 0;
      for (int t = 0; in_range >= 0 && t < episode.length; ++t) {
        for (int e = 0; e < episode.NumOthers(); ++e) engagements += episode.PairFlag(in_range, t, p, e);
      }
      const bool alive_at_end = episode.alive[episode.StateIndex(episode.length, p)] != 0;
      prefmarl::AgentLabel& label = labels[p];
      label.verdict = alive_at_end && engagements >= min_engagements_ ? prefmarl::Verdict::kGood
                                                                       : prefmarl::Verdict::kPoor;
      // Evidence tells a person why: here the final state and the engagement count.
      prefmarl::Evidence evidence;
      evidence.kind = alive_at_end ? "alive_at_end" : "dead_at_end";
      evidence.step = episode.length;
      evidence.x = episode.x[episode.StateIndex(episode.length, p)];
      evidence.y = episode.y[episode.StateIndex(episode.length, p)];
      evidence.value = engagements;
      label.evidence.push_back(evidence);
    }
    return labels;
  }

 private:
  int min_engagements_;
};

}  // namespace

// The plugin's only exported symbol. The loader checks its API version, then calls this block.
PREFMARL_PLUGIN("survivor") {
  registrar.Add<prefmarl::Evaluator>("survivor", "Good iff the pursuer is alive at the end of the episode",
                                     Survivor::Parameters(),
                                     [](const prefmarl::Params& p) { return std::make_unique<Survivor>(p); });
}

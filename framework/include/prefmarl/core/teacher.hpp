// Teacher: a simulated person answering labelling queries, built on an evaluator whose verdicts
// are the truth it starts from (evaluator.hpp), with the person's failings added: mistakes,
// skipped queries, "about the same", a short memory, several annotators (docs/feedback_efficiency.md,
// "Simulated teachers").
//
// A query is what a person is shown once: at agent level one episode (every learning agent judged), at
// team level a pair of episodes. Answers are label records like any others (labels.hpp): the
// label file writers of label_io.hpp write them, and `source` names the teacher.
//
// A teacher is created by name from the registry with its own parameters only, then attached to
// an evaluator made the usual way (CreateEvaluator, labeling.hpp), so any teacher wraps any
// evaluator with that evaluator's own parameters:
//
//   auto teacher = registry.Create<Teacher>("mistake", YAML::Load("{p: 0.1}"));
//   teacher->Attach(registry.Create<Evaluator>("crossing"));
//   const AgentAnswer answer = teacher->LabelEpisode(episode, seed);
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/labels.hpp"
#include "prefmarl/core/random.hpp"

namespace prefmarl {

// The answer to an agent-level query. answered == false: the query was skipped; the record then
// has the episode, criterion and source but no agents.
struct AgentAnswer {
  bool answered = false;
  LabelRecord record;
};

// The answer to a team-level query. The record's criterion and source are always set; better and
// worse are the two episodes' ids for kPreference, -1 otherwise.
struct TeamAnswer {
  enum class Kind { kPreference, kEqual, kSkip };
  Kind kind = Kind::kSkip;
  TeamLabelRecord record;
};
const char* ToString(TeamAnswer::Kind kind);  // "preference", "equal", "skip"

class Teacher : public Component {
 public:
  static constexpr const char* kInterfaceName = "teacher";
  ~Teacher() override;

  // The evaluator whose verdicts are the truth; Error when null, ConfigError naming the reason
  // when the teacher cannot answer from it (Refusal). Attaching again replaces it.
  void Attach(std::shared_ptr<const Evaluator> evaluator);
  // Why this teacher cannot answer from `evaluator` (e.g. it needs the evaluator's margins), or
  // empty when it can.
  std::string Refusal(const Evaluator& evaluator) const;
  bool Attached() const { return evaluator_ != nullptr; }

  // Agent level: the verdicts of one episode (one AgentLabel per learning agent, as
  // Evaluator::Evaluate gives), or no answer. Deterministic in (seed, episode.id): the same query
  // gets the same answer whenever and in whatever order it is asked. Validates the episode
  // (FileError); Error when no evaluator is attached or the plugin answers with another number
  // of labels. record.episode = episode.id, record.criterion = the evaluator's name, record.source
  // = the teacher ("teacher:mistake(p=0.1)", or the annotator for a mix); record.dataset is left
  // for the caller to set.
  AgentAnswer LabelEpisode(const EpisodeRecord& episode, uint64_t seed) const;

  // Team level: which of two episodes' teams did better under the criterion (the team share of
  // good learning agents; a tie is kEqual for the clean teacher). Deterministic in (seed, the two ids)
  // and symmetric: swapping the episodes gives the same answer. Error for two episodes with one
  // id, and for a kPreference whose better and worse are not the two ids.
  TeamAnswer CompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, uint64_t seed) const;

  // "teacher:<name>(<key>=<value>,...)" from the resolved parameters: the source of its records
  // unless the plugin names another (a mix names the annotator who answered).
  std::string DefaultSource() const;

 protected:
  // The attached evaluator (the entry points have checked there is one).
  const Evaluator& Truth() const { return *evaluator_; }

  // `rng` is the query's own stream. A plugin that leaves record.source empty gets
  // DefaultSource(); the entry point sets episode and criterion.
  virtual AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng& rng) const = 0;
  // Called with the episodes in ascending id order, so that the answer does not depend on the
  // order they were given in.
  virtual TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng& rng) const = 0;
  // The default accepts every evaluator.
  virtual std::string DoRefusal(const Evaluator& evaluator) const;

 private:
  std::shared_ptr<const Evaluator> evaluator_;
};

// The clean team-level answer from two episodes' label records: kEqual when their team shares
// differ by at most `margin` (0: only a tie), else kPreference for the higher share. Shares are
// compared exactly (good counts cross-multiplied), so a margin of 0.2 includes a difference of
// one learning agent in five.
TeamAnswer CompareTeamShares(const LabelRecord& first, const LabelRecord& second, double margin = 0.0);

}  // namespace prefmarl

// Evaluator: judges one episode by one criterion, standing in for a person.
//
// Input: an episode record (episode.hpp). Output: a label record with a verdict and evidence for
// every learning agent. Evaluators are stateless and cheap, so the same object labels training
// data, scores a policy (preference satisfaction) and explains its verdicts in a rendering.
#pragma once

#include "prefmarl/component.hpp"
#include "prefmarl/episode.hpp"
#include "prefmarl/labels.hpp"

namespace prefmarl {

class Evaluator : public Component {
 public:
  static constexpr const char* kInterfaceName = "evaluator";
  ~Evaluator() override;

  // Validates the record (FileError on inconsistent arrays), then labels it. The result has
  // criterion = ComponentName(), source = ComponentName() and one AgentLabel per learning agent;
  // Error when the plugin returns another number of labels, or evidence without a kind, with a
  // step outside 0..length, an agent outside 0..num_agents-1, or half a point.
  LabelRecord Evaluate(const EpisodeRecord& episode) const;

 protected:
  // Fills one AgentLabel per learning agent (size num_learning).
  virtual std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const = 0;
};

}  // namespace prefmarl

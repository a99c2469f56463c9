// Evaluator: judges one episode by one criterion, standing in for a person.
//
// Input: an episode record (episode.hpp). Output: a label record with a verdict and evidence for
// every learning agent. Evaluators are stateless and cheap, so the same object labels training
// data, scores a policy (preference satisfaction) and explains its verdicts in a rendering.
#pragma once

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/labels.hpp"
#include "prefmarl/core/scene.hpp"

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

  // The regions this criterion judges against, drawn over the environment's scene in pictures
  // of episodes (render, the label server's page) with role SceneShape::Role::kRegion; validated
  // (ValidateScene). The verdicts' evidence is drawn from the label records themselves.
  Scene Overlay() const;

 protected:
  // Fills one AgentLabel per learning agent (size num_learning).
  virtual std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const = 0;
  // The shapes of Overlay(); the default draws none.
  virtual Scene DoOverlay() const;
};

}  // namespace prefmarl

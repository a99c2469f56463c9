// Evaluator: judges one episode by one criterion, standing in for a person.
//
// Input: an episode record (episode.hpp). Output: a label record with a verdict and evidence for
// every learning agent. Evaluators are stateless and cheap, so the same object labels training
// data, scores a policy (preference satisfaction) and explains its verdicts in a rendering.
#pragma once

#include <vector>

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

  // How far inside (> 0) or outside (< 0) its rule each learning agent was, in the criterion's
  // own unit (each plugin documents it): large for a verdict a person sees at a glance, near 0
  // for a borderline one. A simulated teacher can answer from it with some probability of error
  // (teacher "stochastic"). -infinity for an agent poor by a rule that has no degree (a crash),
  // +infinity for one good with nothing to measure. Validates the record; Error when the
  // criterion measures none (MeasuresMargins() false), when the plugin returns another number of
  // values, a NaN, or a sign that disagrees with Evaluate's verdict (good: >= 0, poor: <= 0).
  std::vector<double> Margins(const EpisodeRecord& episode) const;
  bool MeasuresMargins() const { return DoMeasuresMargins(); }

 protected:
  // Fills one AgentLabel per learning agent (size num_learning).
  virtual std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const = 0;
  // The shapes of Overlay(); the default draws none.
  virtual Scene DoOverlay() const;
  // Whether DoMargins is implemented; the default: no (the criterion's verdicts have no degree).
  virtual bool DoMeasuresMargins() const;
  // One value per learning agent (size num_learning); called only when DoMeasuresMargins().
  virtual std::vector<double> DoMargins(const EpisodeRecord& episode) const;
};

}  // namespace prefmarl

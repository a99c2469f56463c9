// The contract every Evaluator plugin keeps (evaluator.hpp, shared/spec/criteria.md): run over
// every evaluator the registry knows, so a new criterion is checked without writing a test.
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "prefmarl/error.hpp"
#include "prefmarl/evaluator.hpp"
#include "prefmarl/label_io.hpp"
#include "prefmarl/plugin_loader.hpp"
#include "support/golden.hpp"

namespace prefmarl {
namespace {

std::vector<std::string> EvaluatorNames() {
  std::vector<std::string> names;
  for (const auto* info : LoadedRegistry().List(Evaluator::kInterfaceName)) names.push_back(info->name);
  return names;
}

// What Evaluator::Evaluate() does not enforce and every criterion promises: a poor verdict
// comes with evidence a person can check. (Evaluate() itself refuses a wrong number of labels
// and evidence outside the episode: see BrokenPluginsAreRefusedByEvaluate.)
void CheckRecord(const LabelRecord& record) {
  for (std::size_t i = 0; i < record.agents.size(); ++i) {
    if (record.agents[i].verdict == Verdict::kPoor) {
      EXPECT_FALSE(record.agents[i].evidence.empty()) << "A poor verdict without evidence, pursuer " << i;
    }
  }
}

// Deliberately broken plugins: each breaks one promise of the interface.
class BrokenEvaluator final : public Evaluator {
 public:
  enum class Fault { kOneLabelShort, kStepPastTheEnd, kUnknownOtherAgent, kHalfAPoint, kPoorWithoutEvidence };
  explicit BrokenEvaluator(Fault fault) : fault_(fault) {}

 protected:
  std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const override {
    std::vector<AgentLabel> labels(static_cast<std::size_t>(episode.num_learning));
    Evidence evidence;
    evidence.kind = "broken";
    switch (fault_) {
      case Fault::kOneLabelShort: labels.pop_back(); return labels;
      case Fault::kStepPastTheEnd: evidence.step = episode.length + 1; break;
      case Fault::kUnknownOtherAgent: evidence.other = episode.num_agents; break;
      case Fault::kHalfAPoint: evidence.x = 10.0; break;
      case Fault::kPoorWithoutEvidence: labels[1].verdict = Verdict::kPoor; return labels;
    }
    labels[1] = {Verdict::kPoor, {evidence}};
    return labels;
  }

 private:
  Fault fault_;
};

TEST(EvaluatorConformanceTest, BrokenPluginsAreRefusedByEvaluate) {
  const EpisodeRecord& episode = testing::GoldenEpisodes().at(0).record;
  using Fault = BrokenEvaluator::Fault;
  const std::vector<std::pair<Fault, std::string>> cases = {
      {Fault::kOneLabelShort, "returned " + std::to_string(episode.num_learning - 1) + " labels for " +
                                  std::to_string(episode.num_learning) + " agents"},
      {Fault::kStepPastTheEnd, "pursuer 1: evidence 'broken' points at step " + std::to_string(episode.length + 1) +
                                   ", outside the episode"},
      {Fault::kUnknownOtherAgent, "names agent " + std::to_string(episode.num_agents)},
      {Fault::kHalfAPoint, "gives only one coordinate of its point"}};
  for (const auto& [fault, message] : cases) {
    try {
      BrokenEvaluator(fault).Evaluate(episode);
      ADD_FAILURE() << "accepted: " << message;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  // What Evaluate() lets through, the conformance check catches.
  const LabelRecord unexplained = BrokenEvaluator(Fault::kPoorWithoutEvidence).Evaluate(episode);
  EXPECT_NONFATAL_FAILURE(CheckRecord(unexplained), "A poor verdict without evidence, pursuer 1");
}

TEST(EvaluatorConformanceTest, TheThreeCriteriaAreRegistered) {
  const auto names = EvaluatorNames();
  for (const char* expected : {"in_circle", "crossing", "assignment"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
}

TEST(EvaluatorConformanceTest, GoldenEpisodesGiveValidDeterministicRecordsThatRoundTrip) {
  const auto& golden = testing::GoldenEpisodes();
  for (const auto& name : EvaluatorNames()) {
    SCOPED_TRACE(name);
    const auto evaluator = LoadedRegistry().Create<Evaluator>(name);
    EXPECT_EQ(evaluator->InterfaceName(), "evaluator");
    for (const auto& episode : golden) {
      const LabelRecord record = evaluator->Evaluate(episode.record);
      CheckRecord(record);
      const std::string line = ToJsonLine(record);
      EXPECT_EQ(ToJsonLine(evaluator->Evaluate(episode.record)), line) << "not deterministic";
      EXPECT_EQ(ToJsonLine(ParseLabelLine(line, "round trip")), line);
    }
  }
}

TEST(EvaluatorConformanceTest, EdgeCaseEpisodesAreLabelled) {
  // No step at all; and n != m both ways, with dead agents.
  std::vector<EpisodeRecord> episodes;
  for (const auto& [pursuers, evaders, length] : {std::tuple{3, 3, 0}, std::tuple{4, 2, 3}, std::tuple{2, 5, 3}}) {
    EpisodeRecord r;
    r.id = static_cast<int64_t>(episodes.size());
    r.num_learning = pursuers;
    r.num_agents = pursuers + evaders;
    r.Allocate(length, /*with_observations=*/false);
    for (int t = 0; t <= length; ++t) {
      for (int a = 0; a < r.num_agents; ++a) {
        r.x[r.StateIndex(t, a)] = static_cast<float>(100 * a + 10 * t);
        r.y[r.StateIndex(t, a)] = static_cast<float>(50 * a);
        r.alive[r.StateIndex(t, a)] = !(a == 0 && t >= 2);
      }
    }
    episodes.push_back(r);
  }
  for (const auto& name : EvaluatorNames()) {
    SCOPED_TRACE(name);
    const auto evaluator = LoadedRegistry().Create<Evaluator>(name);
    for (const auto& episode : episodes) CheckRecord(evaluator->Evaluate(episode));
  }
}

TEST(EvaluatorConformanceTest, InconsistentRecordsAndUnknownParametersAreRefused) {
  EpisodeRecord broken = testing::GoldenEpisodes().at(0).record;
  broken.x.pop_back();
  for (const auto& name : EvaluatorNames()) {
    SCOPED_TRACE(name);
    EXPECT_THROW(LoadedRegistry().Create<Evaluator>(name)->Evaluate(broken), FileError);
    try {
      LoadedRegistry().Create<Evaluator>(name, YAML::Load("{no_such_parameter: 1}"));
      ADD_FAILURE() << "unknown parameter accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("no_such_parameter"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace prefmarl

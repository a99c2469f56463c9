// The Evaluator conformance suite (conformance.hpp) over every registered evaluator, with the
// golden episodes besides the suite's own; Evaluate()'s refusals of broken labels; and the
// deliberately wrong evaluators of fixtures/, which fail the check that names their fault.
#include <algorithm>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/testing/testing.hpp"
#include "support/golden.hpp"

namespace prefmarl {
namespace {

class EvaluatorConformance : public ::testing::TestWithParam<std::string> {};

TEST_P(EvaluatorConformance, PassesTheSuiteOnItsEpisodesAndTheGoldenOnes) {
  const std::vector<EpisodeRecord> golden = testing::GoldenRecords();
  ConformanceOptions options;
  options.extra_episodes = golden;
  EXPECT_TRUE(testing::PassesConformance("evaluator", GetParam(), options));
}

INSTANTIATE_TEST_SUITE_P(AllEvaluators, EvaluatorConformance,
                         ::testing::ValuesIn(testing::ComponentNames(Evaluator::kInterfaceName)),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

// Each case's call throws Error whose message contains the case's text.
template <typename Fault, typename Call>
void ExpectEachRefused(const std::vector<std::pair<Fault, std::string>>& cases, Call&& call) {
  for (const auto& [fault, message] : cases) {
    try {
      call(fault);
      ADD_FAILURE() << "accepted: " << message;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

// Breaks one promise each: what Evaluate() itself refuses.
class BrokenEvaluator final : public Evaluator {
 public:
  enum class Fault { kOneLabelShort, kStepPastTheEnd, kUnknownOtherAgent, kHalfAPoint };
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
    }
    labels[1] = {Verdict::kPoor, {evidence}};
    return labels;
  }

 private:
  Fault fault_;
};

TEST(EvaluatorConformanceTest, BrokenLabelsAreRefusedByEvaluate) {
  const EpisodeRecord& episode = testing::GoldenEpisodes().at(0).record;
  using Fault = BrokenEvaluator::Fault;
  const std::vector<std::pair<Fault, std::string>> cases = {
      {Fault::kOneLabelShort, "returned " + std::to_string(episode.num_learning - 1) + " labels for " +
                                  std::to_string(episode.num_learning) + " agents"},
      {Fault::kStepPastTheEnd, "agent 1: evidence 'broken' points at step " + std::to_string(episode.length + 1) +
                                   ", outside the episode"},
      {Fault::kUnknownOtherAgent, "names agent " + std::to_string(episode.num_agents)},
      {Fault::kHalfAPoint, "gives only one coordinate of its point"}};
  ExpectEachRefused(cases, [&](Fault fault) { BrokenEvaluator(fault).Evaluate(episode); });
}

// Every agent good, with margins that break one promise each: what Margins() refuses.
class BrokenMargins final : public Evaluator {
 public:
  enum class Fault { kNone, kOneShort, kNegativeForGood, kNan };
  explicit BrokenMargins(Fault fault) : fault_(fault) {}

 protected:
  std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const override {
    return std::vector<AgentLabel>(static_cast<std::size_t>(episode.num_learning));
  }
  bool DoMeasuresMargins() const override { return fault_ != Fault::kNone; }
  std::vector<double> DoMargins(const EpisodeRecord& episode) const override {
    std::vector<double> margins(static_cast<std::size_t>(episode.num_learning), 1.0);
    switch (fault_) {
      case Fault::kNone: break;
      case Fault::kOneShort: margins.pop_back(); break;
      case Fault::kNegativeForGood: margins[1] = -0.5; break;
      case Fault::kNan: margins[1] = std::numeric_limits<double>::quiet_NaN(); break;
    }
    return margins;
  }

 private:
  Fault fault_;
};

TEST(EvaluatorConformanceTest, BrokenMarginsAreRefusedByMargins) {
  const EpisodeRecord& episode = testing::GoldenEpisodes().at(0).record;
  using Fault = BrokenMargins::Fault;
  const std::vector<std::pair<Fault, std::string>> cases = {
      {Fault::kNone, "measures no margins"},
      {Fault::kOneShort, "returned " + std::to_string(episode.num_learning - 1) + " margins for " +
                             std::to_string(episode.num_learning) + " agents"},
      {Fault::kNegativeForGood, "agent 1: margin -0.500000 for a good verdict (good needs >= 0, poor <= 0)"},
      {Fault::kNan, "agent 1: margin nan for a good verdict"}};
  ExpectEachRefused(cases, [&](Fault fault) { BrokenMargins(fault).Margins(episode); });
}

TEST(EvaluatorConformanceTest, WrongEvaluatorsFailTheCheckOfTheirFault) {
  Registry registry;  // no environment: the suite's own episodes only (episode 0 has 3 pursuers, no step)
  RegisterBuiltinComponents(registry);
  std::map<std::string, ComponentChecks> checked;
  for (auto& component : CheckPluginLibrary(PREFMARL_WRONG_EVALUATORS, registry)) {
    checked.emplace(component.name, std::move(component));
  }
  ASSERT_EQ(checked.size(), 3u);
  EXPECT_TRUE(testing::FailsCheck(checked.at("wrong_count"), "valid_labels", "episode 0 (3 learning agents, 3 others, 0 steps)"));
  EXPECT_TRUE(testing::FailsCheck(checked.at("wrong_count"), "valid_labels", "returned 2 labels for 3 agents"));
  EXPECT_TRUE(testing::FailsCheck(checked.at("evidence_past_the_end"), "valid_labels",
                                  "evidence 'past_the_end' points at step 1, outside the episode"));
  const ComponentChecks& unexplained = checked.at("unexplained_poor");
  EXPECT_TRUE(testing::FailsCheck(unexplained, "poor_verdicts_have_evidence", "episode 0, agent 0: a poor verdict without evidence"));
  // Its other checks pass: the suite names the one broken promise.
  for (const CheckResult& check : unexplained.checks) {
    if (check.name != "poor_verdicts_have_evidence") {
      EXPECT_TRUE(check.passed) << check.name << ": " << check.reason;
    }
  }
}

TEST(EvaluatorConformanceTest, TheThreeCriteriaAreRegistered) {
  const auto names = testing::ComponentNames(Evaluator::kInterfaceName);
  for (const char* expected : {"in_circle", "crossing", "assignment"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
}

// The edge cases are built on the environment's declaration: each of usv_pursuit's event kinds
// and its pair flag appear in them; an environment that declares nothing gets the same shapes
// without events or flags.
TEST(EvaluatorConformanceTest, TheSuiteLabelsEdgeCasesAndPlayedEpisodes) {
  const auto spec = CreateEnvironment(LoadedRegistry(), "usv_pursuit", YAML::Node(), {1, 1})->Spec();
  const auto built = ConformanceEpisodes(spec);
  const auto all = EvaluatorEpisodes(LoadedRegistry(), "usv_pursuit");
  ASSERT_GT(all.size(), built.size());
  for (std::size_t k = 0; k < all.size(); ++k) {
    EXPECT_EQ(all[k].id, static_cast<int64_t>(k));
    EXPECT_NO_THROW(all[k].Validate("conformance episode"));
  }
  EXPECT_EQ(all.back().environment, "usv_pursuit");
  const auto has_event = [&](const std::string& kind) {
    return std::any_of(built.begin(), built.end(), [&](const EpisodeRecord& r) {
      return std::any_of(r.events.begin(), r.events.end(), [&](const Event& e) { return r.KindName(e) == kind; });
    });
  };
  for (const std::string& kind : spec.event_kinds) EXPECT_TRUE(has_event(kind)) << kind;
  EXPECT_TRUE(std::any_of(built.begin(), built.end(), [](const EpisodeRecord& r) {
    return std::any_of(r.flag_values.at(0).begin(), r.flag_values.at(0).end(), [](uint8_t f) { return f != 0; });
  }));
  EXPECT_EQ(built.front().length, 0);
  const auto bare = ConformanceEpisodes();
  EXPECT_EQ(bare.size(), 4u);  // no step, more learning agents, more others, all dead
  for (const EpisodeRecord& r : bare) {
    EXPECT_TRUE(r.events.empty() && r.pair_flags.empty() && r.state_fields.empty());
    EXPECT_NO_THROW(r.Validate("conformance episode"));
  }
}

}  // namespace
}  // namespace prefmarl

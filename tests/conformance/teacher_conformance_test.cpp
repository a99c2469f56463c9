// The Teacher conformance suite (conformance.hpp) over every registered teacher, with the golden
// episodes besides the suite's own; and deliberately wrong teachers, which fail the check that
// names their fault.
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/core/teacher.hpp"
#include "prefmarl/testing/testing.hpp"
#include "support/golden.hpp"
#include "usv_domain/crash_rule.hpp"

namespace prefmarl {
namespace {

class TeacherConformance : public ::testing::TestWithParam<std::string> {};

TEST_P(TeacherConformance, PassesTheSuiteOnItsEpisodesAndTheGoldenOnes) {
  const std::vector<EpisodeRecord> golden = testing::GoldenRecords();
  ConformanceOptions options;
  options.extra_episodes = golden;
  EXPECT_TRUE(testing::PassesConformance("teacher", GetParam(), options));
}

INSTANTIATE_TEST_SUITE_P(AllTeachers, TeacherConformance,
                         ::testing::ValuesIn(testing::ComponentNames(Teacher::kInterfaceName)),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

// Every pursuer good unless the common rule makes it poor: the truth the wrong teachers start from.
class CommonRule final : public Evaluator {
 protected:
  std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& episode) const override {
    return usv::CommonRuleLabels(episode, true);
  }
};

// Breaks one promise each.
class WrongTeacher final : public Teacher {
 public:
  enum class Fault { kRemembersQueries, kPrefersAnotherEpisode, kOneLabelShort, kForeignSource };
  explicit WrongTeacher(Fault fault) : fault_(fault) {}

 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng&) const override {
    AgentAnswer answer{true, Truth().Evaluate(episode)};
    answer.record.source.clear();
    if (fault_ == Fault::kOneLabelShort) answer.record.agents.pop_back();
    if (fault_ == Fault::kForeignSource) answer.record.source = "human:someone";
    // Draws from a stream of its own rather than the query's: the answer depends on what was
    // asked before.
    if (fault_ == Fault::kRemembersQueries && own_stream_.Uniform() < 0.5) {
      Evidence evidence;
      evidence.kind = "remembered";
      for (AgentLabel& label : answer.record.agents) label = {Verdict::kPoor, {evidence}};
    }
    return answer;
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng&) const override {
    TeamAnswer answer = CompareTeamShares(Truth().Evaluate(first), Truth().Evaluate(second));
    if (fault_ == Fault::kPrefersAnotherEpisode) {
      answer.kind = TeamAnswer::Kind::kPreference;
      answer.record.better = first.id;
      answer.record.worse = first.id + second.id + 1;
    }
    return answer;
  }

 private:
  Fault fault_;
  mutable Rng own_stream_{1};
};

TEST(TeacherConformanceTest, WrongTeachersFailTheCheckOfTheirFault) {
  Registry registry;  // no environment: the suite's own episodes only
  RegisterBuiltinComponents(registry);
  ComponentInfo truth;
  truth.interface_name = Evaluator::kInterfaceName;
  truth.name = "common_rule";
  truth.source = "<test>";
  truth.factory = [](const Params&) { return std::make_unique<CommonRule>(); };
  registry.Add(truth);
  using Fault = WrongTeacher::Fault;
  const std::map<std::string, Fault> faults = {{"remembers_queries", Fault::kRemembersQueries},
                                               {"prefers_another_episode", Fault::kPrefersAnotherEpisode},
                                               {"one_label_short", Fault::kOneLabelShort},
                                               {"foreign_source", Fault::kForeignSource}};
  std::map<std::string, ComponentChecks> checked;
  for (const auto& [name, entry_fault] : faults) {
    const Fault fault = entry_fault;  // clang 14 cannot capture a structured binding
    ComponentInfo info;
    info.interface_name = Teacher::kInterfaceName;
    info.name = name;
    info.source = "<test>";
    info.factory = [fault](const Params&) { return std::make_unique<WrongTeacher>(fault); };
    registry.Add(info);
    checked.emplace(name, CheckComponent(registry, registry.Find(Teacher::kInterfaceName, name)));
  }
  EXPECT_TRUE(testing::FailsCheck(checked.at("remembers_queries"), "deterministic", "asked twice"));
  EXPECT_TRUE(testing::FailsCheck(checked.at("prefers_another_episode"), "team_answers",
                                  "preferred episode 0 over 2 when asked about episodes 0 and 1"));
  EXPECT_TRUE(testing::FailsCheck(checked.at("one_label_short"), "agent_answers",
                                  "episode 0: answered with 2 labels for 3 agents"));
  EXPECT_TRUE(testing::FailsCheck(checked.at("foreign_source"), "agent_answers",
                                  "source 'human:someone' does not name a teacher"));
  // A teacher with no evaluator to start from is refused by name.
  Registry bare;
  bare.Add([&] {
    ComponentInfo info;
    info.interface_name = Teacher::kInterfaceName;
    info.name = "lonely";
    info.source = "<test>";
    info.factory = [](const Params&) { return std::make_unique<WrongTeacher>(Fault::kForeignSource); };
    return info;
  }());
  EXPECT_TRUE(testing::FailsCheck(CheckComponent(bare, bare.Find(Teacher::kInterfaceName, "lonely")),
                                  "evaluator_available", "none is registered"));
}

}  // namespace
}  // namespace prefmarl

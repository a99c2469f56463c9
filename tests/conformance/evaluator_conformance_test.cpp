// The contract every Evaluator plugin keeps (evaluator.hpp, shared/spec/criteria.md): run over
// every evaluator the registry knows, so a new criterion is checked without writing a test.
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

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

void CheckRecord(const LabelRecord& record, const EpisodeRecord& episode, const std::string& name) {
  EXPECT_EQ(record.schema, kLabelSchemaVersion);
  EXPECT_EQ(record.episode, episode.id);
  EXPECT_EQ(record.criterion, name);
  EXPECT_EQ(record.source, name);
  ASSERT_EQ(static_cast<int>(record.agents.size()), episode.num_learning);
  for (const auto& agent : record.agents) {
    EXPECT_TRUE(agent.verdict == Verdict::kGood || agent.verdict == Verdict::kPoor);
    for (const auto& e : agent.evidence) {
      EXPECT_FALSE(e.kind.empty());
      EXPECT_GE(e.step, -1);
      EXPECT_LE(e.step, episode.length) << e.kind;
      EXPECT_GE(e.other_step, -1);
      EXPECT_LE(e.other_step, episode.length) << e.kind;
      EXPECT_GE(e.other, -1);
      EXPECT_LT(e.other, episode.num_agents) << e.kind;
      EXPECT_EQ(std::isnan(e.x), std::isnan(e.y)) << e.kind << ": a point has both coordinates";
      if (!std::isnan(e.x)) {
        EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y)) << e.kind;
      }
    }
    // A poor verdict always comes with evidence a person can check.
    if (agent.verdict == Verdict::kPoor) {
      EXPECT_FALSE(agent.evidence.empty());
    }
  }
  const double share = record.TeamShare();
  EXPECT_GE(share, 0.0);
  EXPECT_LE(share, 1.0);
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
      CheckRecord(record, episode.record, name);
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
    for (const auto& episode : episodes) CheckRecord(evaluator->Evaluate(episode), episode, name);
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

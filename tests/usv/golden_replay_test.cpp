// Replays the golden episodes of shared/spec/golden (tests/data/golden): reset from each
// episode's state 0, apply its actions, compare every state, reward, combat pair, event and the
// outcome with the independent implementation that recorded them.
#include <cmath>

#include <gtest/gtest.h>

#include "support/golden.hpp"
#include "usv_test_util.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::testing {
namespace {

constexpr double kPositionTolerance = 1e-2;  // m, over a whole episode (golden README)
constexpr double kHeadingTolerance = 1e-4;   // rad

// The golden file names two settings this implementation does not expose as parameters: its
// evader behaviour is our `rush`, and the "last evader and last pursuer die together" rule, which
// the spec fixes as a win.
YAML::Node OurParams(const YAML::Node& golden) {
  YAML::Node params(YAML::NodeType::Map);
  for (const auto& item : golden) {
    const std::string key = item.first.as<std::string>();
    if (key == "mutual_is_win") {
      EXPECT_TRUE(item.second.as<bool>()) << "golden file uses a rule the spec does not";
      continue;
    }
    if (key == "evader_policy") {
      EXPECT_EQ(item.second.as<std::string>(), "naive_rush");
      params[key] = "rush";
      continue;
    }
    params[key] = item.second;
  }
  return params;
}

AgentStates InitialState(const EpisodeRecord& g) {
  AgentStates s;
  s.Resize(g.num_agents, usv::kNumFields);
  for (int a = 0; a < g.num_agents; ++a) {
    const std::size_t k = g.StateIndex(0, a);
    s.x[a] = g.x[k];
    s.y[a] = g.y[k];
    s.fields[usv::kTheta][a] = g.field_values[usv::kTheta][k];
    s.fields[usv::kSpeed][a] = g.field_values[usv::kSpeed][k];
    s.fields[usv::kLife][a] = g.field_values[usv::kLife][k];
    s.alive[a] = g.alive[k];
  }
  return s;
}

void ExpectSameEpisode(const EpisodeRecord& g, const EpisodeRecord& r) {
  ASSERT_EQ(r.length, g.length);
  EXPECT_EQ(r.outcome, g.outcome);
  for (int t = 0; t <= g.length; ++t) {
    for (int a = 0; a < g.num_agents; ++a) {
      const std::size_t k = g.StateIndex(t, a);
      ASSERT_NEAR(r.x[k], g.x[k], kPositionTolerance) << "state " << t << " agent " << a;
      ASSERT_NEAR(r.y[k], g.y[k], kPositionTolerance) << "state " << t << " agent " << a;
      ASSERT_NEAR(std::remainder(r.field_values[usv::kTheta][k] - g.field_values[usv::kTheta][k], 2 * M_PI), 0.0, kHeadingTolerance)
          << "state " << t << " agent " << a;
      ASSERT_GE(r.field_values[usv::kTheta][k], -M_PI);
      ASSERT_LT(r.field_values[usv::kTheta][k], M_PI);
      ASSERT_FLOAT_EQ(r.field_values[usv::kSpeed][k], g.field_values[usv::kSpeed][k]);
      ASSERT_EQ(r.field_values[usv::kLife][k], g.field_values[usv::kLife][k]) << "state " << t << " agent " << a;
      ASSERT_EQ(r.alive[k], g.alive[k]) << "state " << t << " agent " << a;
    }
  }
  for (int t = 0; t < g.length; ++t) {
    for (int p = 0; p < g.num_learning; ++p) {
      const std::size_t k = g.StepIndex(t, p);
      ASSERT_FLOAT_EQ(r.reward[k], g.reward[k]) << "step " << t + 1 << " pursuer " << p;
      ASSERT_EQ(r.action[k], g.action[k]) << "step " << t + 1 << " pursuer " << p;
      for (int e = 0; e < g.NumOthers(); ++e) {
        ASSERT_EQ(r.PairFlag(usv::kInRange, t, p, e), g.PairFlag(usv::kInRange, t, p, e)) << "step " << t + 1 << " pair " << p << "," << e;
      }
    }
  }
  ASSERT_EQ(r.events.size(), g.events.size());
  for (std::size_t i = 0; i < g.events.size(); ++i) {
    EXPECT_EQ(r.KindName(r.events[i]), g.KindName(g.events[i])) << "event " << i;
    EXPECT_EQ(r.events[i].step, g.events[i].step) << "event " << i;
    EXPECT_EQ(r.events[i].agent, g.events[i].agent) << "event " << i;
    EXPECT_EQ(r.events[i].others, g.events[i].others) << "event " << i;
    EXPECT_EQ(r.events[i].damaged_by, g.events[i].damaged_by) << "event " << i;
  }
}

TEST(GoldenReplay, EveryEpisodeMatchesTheIndependentImplementation) {
  const auto& episodes = GoldenEpisodes();
  ASSERT_EQ(episodes.size(), 24u);
  for (const auto& golden : episodes) {
    SCOPED_TRACE("golden episode " + std::to_string(golden.record.id) + " (" + golden.label + ")");
    const EpisodeRecord& g = golden.record;
    auto env = LoadedRegistry().Create<Environment>("usv_pursuit", OurParams(golden.params));
    std::vector<EpisodeRecord> finished;
    env->SetRecorder([&](EpisodeRecord&& r) { finished.push_back(std::move(r)); }, /*with_observations=*/false);
    env->ResetFromState(0, InitialState(g), g.id, 0);
    std::vector<int32_t> actions(g.num_learning);
    for (int t = 0; t < g.length && finished.empty(); ++t) {
      for (int p = 0; p < g.num_learning; ++p) actions[p] = g.action[g.StepIndex(t, p)];
      env->Step(actions);
      ASSERT_EQ(env->EpisodeDone()[0] != 0, t + 1 == g.length) << "episode end at step " << t + 1;
    }
    ASSERT_EQ(finished.size(), 1u);
    ExpectSameEpisode(g, finished[0]);
  }
}

}  // namespace
}  // namespace prefmarl::testing

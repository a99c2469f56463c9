// The spread game's rules on hand-placed states (a collision is recorded, the shared reward, the
// fixed episode length and its outcome), the keeps_distance evaluator on both sides of its
// thresholds, and both plugins through their conformance suites.
#include <cmath>
#include <limits>
#include <vector>

#include "prefmarl/testing/testing.hpp"

namespace prefmarl {
namespace {

const std::string kSpread = std::string(PREFMARL_SPREAD_PLUGIN_DIR) + "/prefmarl_spread.so";
const std::string kKeepsDistance = std::string(PREFMARL_SPREAD_PLUGIN_DIR) + "/prefmarl_keeps_distance.so";

std::shared_ptr<Environment> MakeSpread(const std::string& params = "{}") {
  testing::LoadPlugin(kSpread);
  return testing::Create<Environment>("spread", params);
}

// Agents at rest at the given positions (fields vx, vy, contacts).
AgentStates AtRest(const std::vector<double>& x, const std::vector<double>& y) {
  AgentStates state;
  state.Resize(static_cast<int>(x.size()), 3);
  state.x = x;
  state.y = y;
  state.alive.assign(x.size(), 1);
  return state;
}

// The landmarks, from the static scene: what the reward is measured against.
std::vector<std::pair<double, double>> Landmarks(const Environment& env) {
  std::vector<std::pair<double, double>> landmarks;
  for (const SceneShape& shape : env.StaticScene()) landmarks.emplace_back(shape.x, shape.y);
  return landmarks;
}

TEST(Spread, DeclaresItsFieldsAndLandmarks) {
  auto env = MakeSpread();
  const EnvironmentSpec& spec = env->Spec();
  EXPECT_EQ(spec.num_learning, 3);
  EXPECT_EQ(spec.num_agents, 3);
  EXPECT_EQ(spec.obs_size, 4 + 6 + 4);
  EXPECT_EQ(spec.event_kinds, std::vector<std::string>{"collision"});
  EXPECT_TRUE(spec.pair_flags.empty());
  EXPECT_EQ(spec.state_fields, (std::vector<StateFieldSpec>{{"vx", FieldType::kReal}, {"vy", FieldType::kReal},
                                                            {"contacts", FieldType::kCount}}));
  const Scene scene = env->StaticScene();
  ASSERT_EQ(scene.size(), 3u);
  for (const SceneShape& shape : scene) {
    EXPECT_EQ(shape.role, SceneShape::Role::kRegion);
    EXPECT_DOUBLE_EQ(shape.radius, 0.2);  // cover_distance
  }
}

TEST(Spread, TheSharedRewardIsMinusTheCoverDistanceAndThePenalty) {
  auto env = MakeSpread("{collision_penalty: 2.0}");
  const auto landmarks = Landmarks(*env);
  // Agent 0 on landmark 0, agents 1 and 2 overlapping far away (one colliding pair).
  env->ResetFromState(0, AtRest({landmarks[0].first, 3.0, 3.1}, {landmarks[0].second, 3.0, 3.0}), 0, 0);
  env->Step(std::vector<int32_t>{0, 0, 0});  // everyone coasts at rest: nobody moves
  double expected = 0.0;
  for (const auto& [lx, ly] : landmarks) {
    expected -= std::min({std::hypot(lx - landmarks[0].first, ly - landmarks[0].second), std::hypot(lx - 3.0, ly - 3.0),
                          std::hypot(lx - 3.1, ly - 3.0)});
  }
  expected -= 2.0;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(env->Rewards()[i], expected, 1e-5) << "agent " << i;
  EXPECT_DOUBLE_EQ(env->State(0).fields[2][1], 1.0);  // contacts
  EXPECT_DOUBLE_EQ(env->State(0).fields[2][0], 0.0);
}

TEST(Spread, ACollisionIsRecordedAsAnEventOfBothAgents) {
  auto env = MakeSpread("{num_envs: 1, max_steps: 3}");
  std::vector<EpisodeRecord> records;
  env->SetRecorder([&](EpisodeRecord&& r) { records.push_back(std::move(r)); }, false);
  // Agents 0 and 1 0.5 apart on a line; one step of 0 east and 1 west brings them within 0.3.
  env->ResetFromState(0, AtRest({0.0, 0.5, -2.0}, {0.0, 0.0, -2.0}), 0, 0);
  env->Step(std::vector<int32_t>{1, 2, 0});  // velocities 0.5 each way, positions 0.05 and 0.45
  env->Step(std::vector<int32_t>{1, 2, 0});  // 0.875 each way: 0.1375 and 0.3625, 0.225 apart
  env->Step(std::vector<int32_t>{0, 0, 0});
  ASSERT_EQ(records.size(), 1u);
  const EpisodeRecord& r = records.front();
  ASSERT_GE(r.events.size(), 2u);
  const int collision = r.EventKind("collision");
  ASSERT_EQ(collision, 0);
  EXPECT_EQ(r.events[0].kind, collision);
  EXPECT_EQ(r.events[0].step, 2);
  EXPECT_EQ(r.events[0].agent, 0);
  EXPECT_EQ(r.events[0].others, std::vector<int32_t>{1});
  EXPECT_EQ(r.events[1].agent, 1);
  EXPECT_EQ(r.events[1].others, std::vector<int32_t>{0});
  const int contacts = r.FieldIndex("contacts"), vx = r.FieldIndex("vx");
  EXPECT_EQ(r.Field(contacts, 1, 0), 0.0f);
  EXPECT_EQ(r.Field(contacts, 2, 0), 1.0f);
  EXPECT_NEAR(r.Field(vx, 1, 0), 0.5f, 1e-6);
  EXPECT_NEAR(r.Field(vx, 2, 1), -0.875f, 1e-6);
}

TEST(Spread, AnEpisodeEndsAtMaxStepsAWinOnlyWhenEveryLandmarkIsCovered) {
  auto env = MakeSpread("{max_steps: 4}");
  const auto landmarks = Landmarks(*env);
  const std::vector<int32_t> coast = {0, 0, 0};
  // Every agent on a landmark: a win at step 4, not before.
  env->ResetFromState(0, AtRest({landmarks[0].first, landmarks[1].first, landmarks[2].first},
                                {landmarks[0].second, landmarks[1].second, landmarks[2].second}), 0, 0);
  for (int t = 1; t <= 4; ++t) {
    env->Step(coast);
    EXPECT_EQ(env->EpisodeDone()[0], t == 4 ? 1 : 0) << "step " << t;
  }
  EXPECT_EQ(env->LastEpisode(0).outcome, Outcome::kWin);
  EXPECT_EQ(env->LastEpisode(0).length, 4);
  EXPECT_EQ(env->Truncated()[0], 0);
  // Two agents on landmarks, the third far from landmark 2: a loss.
  env->ResetFromState(0, AtRest({landmarks[0].first, landmarks[1].first, 5.0}, {landmarks[0].second, landmarks[1].second, 5.0}),
                      1, 0);
  for (int t = 1; t <= 4; ++t) env->Step(coast);
  EXPECT_EQ(env->LastEpisode(0).outcome, Outcome::kLoss);
}

TEST(Spread, PassesTheConformanceSuite) {
  testing::LoadPlugin(kSpread);
  EXPECT_TRUE(testing::PassesConformance("environment", "spread"));
}

std::shared_ptr<Evaluator> MakeKeepsDistance(const std::string& params = "{}") {
  testing::LoadPlugin(kKeepsDistance);
  return testing::Create<Evaluator>("keeps_distance", params);
}

// Agent 0 walks up to agent 1 (within 0.5 in state 1, 0.2 in state 2), which stands still; agent
// 2 stays far away.
EpisodeRecord WalkUp() {
  return testing::EpisodeBuilder(3, 0, 2)
      .Place(0, 0, 0.0, 0.0)
      .Place(1, 0, 1.0, 0.0)
      .Place(2, 0, 9.0, 9.0)
      .Place(0, 1, 0.5, 0.0)
      .Place(0, 2, 0.8, 0.0)
      .Record();
}

TEST(KeepsDistance, PoorOnlyForAnAgentMovingCloseToAnother) {
  const EpisodeRecord episode = WalkUp();
  const LabelRecord labels = MakeKeepsDistance("{distance: 0.4}")->Evaluate(episode);
  ASSERT_EQ(labels.agents[0].verdict, Verdict::kPoor);
  const Evidence& evidence = labels.agents[0].evidence.at(0);
  EXPECT_EQ(evidence.kind, "too_close");
  EXPECT_EQ(evidence.step, 2);
  EXPECT_EQ(evidence.other, 1);
  EXPECT_NEAR(evidence.x, 0.8, 1e-6);
  EXPECT_NEAR(evidence.value, 0.2, 1e-6);
  // Agent 1 was as close, but standing still.
  EXPECT_EQ(labels.agents[1].verdict, Verdict::kGood);
  EXPECT_EQ(labels.agents[2].verdict, Verdict::kGood);
  // Closer than 0.1 never happened; a displacement threshold above 0.3 makes agent 0 still too.
  EXPECT_EQ(MakeKeepsDistance("{distance: 0.1}")->Evaluate(episode).agents[0].verdict, Verdict::kGood);
  EXPECT_EQ(MakeKeepsDistance("{min_displacement: 0.35}")->Evaluate(episode).agents[0].verdict, Verdict::kGood);
}

TEST(KeepsDistance, ItsMarginIsTheClosestGapWhileMovingLessTheDistance) {
  const EpisodeRecord episode = WalkUp();
  // Agent 0 came within 0.2 of agent 1 while moving; agents 1 and 2 never moved.
  const std::vector<double> margins = MakeKeepsDistance("{distance: 0.4}")->Margins(episode);
  EXPECT_NEAR(margins[0], 0.2 - 0.4, 1e-6);
  EXPECT_EQ(margins[1], std::numeric_limits<double>::infinity());
  EXPECT_EQ(margins[2], std::numeric_limits<double>::infinity());
  EXPECT_NEAR(MakeKeepsDistance("{distance: 0.1}")->Margins(episode)[0], 0.2 - 0.1, 1e-6);
}

TEST(KeepsDistance, PassesTheConformanceSuiteOnSpreadAndUsvEpisodes) {
  testing::LoadPlugin(kSpread);
  testing::LoadPlugin(kKeepsDistance);
  ConformanceOptions options;
  options.environment = "spread";
  EXPECT_TRUE(testing::PassesConformance("evaluator", "keeps_distance", options));
  options.environment = "usv_pursuit";
  EXPECT_TRUE(testing::PassesConformance("evaluator", "keeps_distance", options));
}

}  // namespace
}  // namespace prefmarl

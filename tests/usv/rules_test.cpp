// The game's rules (shared/spec/usv_pursuit.md, step order 1-5 and rewards), each checked from a
// hand-placed state through Environment::ResetFromState.
#include <cmath>

#include <gtest/gtest.h>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "usv_test_util.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::testing {
namespace {

constexpr int P = 5, E = 5;
constexpr int kStraight = 1;  // heading_actions[1] = 0

// One game started from a hand-placed state, with its finished episodes collected.
struct Game {
  explicit Game(const AgentStates& state, const std::string& params = "{}") : env(MakeUsv(params)) {
    env->SetRecorder([this](EpisodeRecord&& r) { finished.push_back(std::move(r)); }, true);
    env->ResetFromState(0, state, 7, 0);
  }
  void Step(std::vector<int32_t> actions = std::vector<int32_t>(P, kStraight)) { env->Step(actions); }
  float Reward(int p) const { return env->Rewards()[p]; }
  bool Done() const { return env->EpisodeDone()[0] != 0; }
  const EpisodeRecord& Record() const { return finished.at(0); }

  std::shared_ptr<Environment> env;
  std::vector<EpisodeRecord> finished;
};

// Places agent `a` at (x, y) with heading `theta`.
void Place(AgentStates& s, int a, double x, double y, double theta) {
  s.x[a] = x;
  s.y[a] = y;
  s.fields[usv::kTheta][a] = theta;
}

void Kill(AgentStates& s, int a) {
  s.fields[usv::kLife][a] = 0;
  s.alive[a] = 0;
}

TEST(Rules, PursuerHittingTheIslandIsTerminatedWithCollisionPenalty) {
  AgentStates s = RingState(P, E);
  Place(s, 0, 125.0, 0.0, M_PI);  // 12.86 m inward puts it at 112 m < 120 m
  Game g(s);
  g.Step();
  EXPECT_FLOAT_EQ(g.Reward(0), -5.0f);
  for (int p = 1; p < P; ++p) EXPECT_FLOAT_EQ(g.Reward(p), 0.0f);
  EXPECT_EQ(g.env->Alive()[0], 0);
  EXPECT_EQ(g.env->AgentDone()[0], 1);
  EXPECT_EQ(g.env->AgentDone()[1], 0);
  EXPECT_FALSE(g.Done());
  const auto state = g.env->State(0);
  EXPECT_EQ(state.fields[usv::kLife][0], 0);
  // From the next step on it gets nothing, is not done again, and observes zeros.
  g.Step();
  EXPECT_FLOAT_EQ(g.Reward(0), 0.0f);
  EXPECT_EQ(g.env->AgentDone()[0], 0);
  const auto obs = g.env->Observations();
  for (int k = 0; k < g.env->Spec().obs_size; ++k) ASSERT_EQ(obs[k], 0.0f);
  EXPECT_DOUBLE_EQ(g.env->State(0).x[0], state.x[0]);  // wrecks do not move
}

TEST(Rules, PursuerLeavingTheSquareIsTerminatedWithCollisionPenalty) {
  AgentStates s = RingState(P, E);
  Place(s, 1, 1695.0, 0.0, 0.0);
  Game g(s);
  g.Step();
  EXPECT_FLOAT_EQ(g.Reward(1), -5.0f);
  EXPECT_EQ(g.env->Alive()[1], 0);
  // Evaders may start outside the square: the square binds pursuers only.
  AgentStates outside = RingState(P, E);
  Place(outside, P, 1800.0, 1800.0, 0.0);
  Game h(outside);
  h.Step();
  EXPECT_EQ(h.env->State(0).alive[P], 1);
}

TEST(Rules, DamageFromSeveralPursuersAddsUp) {
  AgentStates s = RingState(P, E);
  Place(s, P, 800.0, 0.0, M_PI);  // evader rushing inward along the x axis
  Place(s, 0, 700.0, 50.0, M_PI);
  Place(s, 1, 700.0, -50.0, M_PI);
  Game g(s);
  g.Step();
  const auto state = g.env->State(0);
  EXPECT_EQ(state.fields[usv::kLife][P], 1);  // 3 - 2
  EXPECT_EQ(state.alive[P], 1);
  EXPECT_EQ(state.fields[usv::kLife][0], 3);  // evaders do not fight back by default
  // A third pursuer kills it in one step: all three are named as attackers, intercept reward shared.
  Place(s, 2, 700.0, 0.0, M_PI);
  Game h(s);
  h.Step();
  EXPECT_EQ(h.env->State(0).alive[P], 0);
  for (int p = 0; p < P; ++p) EXPECT_FLOAT_EQ(h.Reward(p), 1.0f);
  h.Step();  // play on to the end of the episode to see its record
  while (h.finished.empty()) h.Step();
  const auto& events = h.Record().events;
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(h.Record().KindName(events[0]), "evader_killed");
  EXPECT_EQ(events[0].step, 1);
  EXPECT_EQ(events[0].agent, P);
  EXPECT_EQ(events[0].others, (std::vector<int32_t>{0, 1, 2}));
  EXPECT_TRUE(h.Record().PairFlag(usv::kInRange, 0, 2, 0));
  EXPECT_FALSE(h.Record().PairFlag(usv::kInRange, 0, 3, 0));
}

TEST(Rules, EvadersDamagePursuersWhenEvadersAttack) {
  AgentStates s = RingState(P, E);
  Place(s, P, 800.0, 0.0, M_PI);
  Place(s, P + 1, 810.0, 30.0, M_PI);
  Place(s, 0, 700.0, 50.0, M_PI);
  s.fields[usv::kLife][1] = 1;
  Place(s, 1, 700.0, -50.0, M_PI);
  Game g(s, "{evaders_attack: true}");
  g.Step();
  const auto state = g.env->State(0);
  EXPECT_EQ(state.fields[usv::kLife][0], 1);  // two evaders in range
  EXPECT_EQ(state.alive[0], 1);
  EXPECT_EQ(state.alive[1], 0);  // life 1 - 2
  EXPECT_EQ(g.env->AgentDone()[1], 1);
  EXPECT_FLOAT_EQ(g.Reward(1), 0.0f);  // dying in combat costs no collision penalty
  while (g.finished.empty()) g.Step();
  const Event* first = nullptr;
  for (const auto& ev : g.Record().events) {
    if (g.Record().KindName(ev) == "pursuer_killed" && !first) first = &ev;
  }
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->agent, 1);
  EXPECT_EQ(first->step, 1);
  EXPECT_EQ(first->others, (std::vector<int32_t>{P, P + 1}));
  EXPECT_EQ(g.Record().field_values[usv::kLife][g.Record().StateIndex(1, 1)], 0);  // overkill still leaves life 0
}

TEST(Rules, ArrivalIsALoss) {
  AgentStates s = RingState(P, E);
  Place(s, P + 2, 130.0, 0.0, M_PI);
  Game g(s);
  g.Step();
  ASSERT_TRUE(g.Done());
  EXPECT_EQ(g.env->LastEpisode(0).outcome, Outcome::kLoss);
  EXPECT_EQ(g.env->Truncated()[0], 0);
  for (int p = 0; p < P; ++p) {
    EXPECT_FLOAT_EQ(g.Reward(p), -10.0f);
    EXPECT_EQ(g.env->AgentDone()[p], 1);
  }
  ASSERT_EQ(g.finished.size(), 1u);
  EXPECT_EQ(g.Record().length, 1);
  EXPECT_EQ(g.Record().KindName(g.Record().events.at(0)), "arrival");
  EXPECT_EQ(g.Record().alive[g.Record().StateIndex(1, P + 2)], 1);  // arriving is not dying
}

TEST(Rules, ArrivalAndLastKillOnOneStepIsALoss) {
  AgentStates s = RingState(P, E);
  for (int j = P + 1; j < P + E; ++j) Kill(s, j);
  Place(s, P, 130.0, 0.0, M_PI);
  s.fields[usv::kLife][P] = 1;
  Place(s, 0, 200.0, 10.0, M_PI);  // in range of the arriving evader after the move
  Game g(s);
  g.Step();
  ASSERT_TRUE(g.Done());
  EXPECT_EQ(g.env->LastEpisode(0).outcome, Outcome::kLoss);
  EXPECT_FLOAT_EQ(g.Reward(0), -9.0f);  // lose + intercept: the arriving evader still fought
  const auto& events = g.Record().events;
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(g.Record().KindName(events[0]), "arrival");
  EXPECT_EQ(g.Record().KindName(events[1]), "evader_killed");
}

TEST(Rules, KillingTheLastEvaderWins) {
  AgentStates s = RingState(P, E);
  for (int j = P + 1; j < P + E; ++j) Kill(s, j);
  Place(s, P, 800.0, 0.0, M_PI);
  s.fields[usv::kLife][P] = 1;
  Place(s, 0, 700.0, 0.0, M_PI);
  Kill(s, 4);
  Game g(s);
  g.Step();
  ASSERT_TRUE(g.Done());
  EXPECT_EQ(g.env->LastEpisode(0).outcome, Outcome::kWin);
  for (int p = 0; p < 4; ++p) EXPECT_FLOAT_EQ(g.Reward(p), 11.0f);
  EXPECT_FLOAT_EQ(g.Reward(4), 0.0f);  // terminated before the step: no share
  EXPECT_EQ(g.env->AgentDone()[4], 0);
  EXPECT_TRUE(g.Record().Success());
}

TEST(Rules, LastEvaderAndLastPursuerDyingTogetherIsAWin) {
  AgentStates s = RingState(P, E);
  for (int j = P + 1; j < P + E; ++j) Kill(s, j);
  for (int p = 1; p < P; ++p) Kill(s, p);
  Place(s, P, 800.0, 0.0, M_PI);
  Place(s, 0, 700.0, 0.0, M_PI);
  s.fields[usv::kLife][P] = 1;
  s.fields[usv::kLife][0] = 1;
  Game g(s, "{evaders_attack: true}");
  g.Step();
  ASSERT_TRUE(g.Done());
  EXPECT_EQ(g.env->LastEpisode(0).outcome, Outcome::kWin);
  EXPECT_FLOAT_EQ(g.Reward(0), 11.0f);
}

TEST(Rules, LosingEveryPursuerIsALoss) {
  AgentStates s = RingState(P, E);
  for (int p = 1; p < P; ++p) Kill(s, p);
  Place(s, 0, 125.0, 0.0, M_PI);
  Game g(s);
  g.Step();
  ASSERT_TRUE(g.Done());
  EXPECT_EQ(g.env->LastEpisode(0).outcome, Outcome::kLoss);
  EXPECT_FLOAT_EQ(g.Reward(0), -15.0f);  // collision + lose
}

TEST(Rules, TimeoutIsASuccessfulDefence) {
  Game g(RingState(P, E), "{max_steps: 3}");
  g.Step();
  g.Step();
  EXPECT_FALSE(g.Done());
  g.Step();
  ASSERT_TRUE(g.Done());
  EXPECT_EQ(g.env->Truncated()[0], 1);
  EXPECT_EQ(g.env->LastEpisode(0).outcome, Outcome::kTimeout);
  EXPECT_TRUE(IsSuccess(g.env->LastEpisode(0).outcome));
  EXPECT_EQ(g.Record().length, 3);
  for (int p = 0; p < P; ++p) EXPECT_FLOAT_EQ(g.Reward(p), 0.0f);
}

TEST(Rules, KinematicsMoveWithTheOldHeadingThenTurnWithinTheRateLimit) {
  AgentStates s = RingState(P, E);
  Place(s, 0, 500.0, 500.0, 0.5);
  Place(s, P, 1000.0, 0.0, M_PI / 2);  // needs a half turn to face the island
  Game g(s, "{heading_actions: [-1.0, 0.0, 1.0]}");  // asks more than the limit
  std::vector<int32_t> actions(P, kStraight);
  actions[0] = 2;
  g.Step(actions);
  const auto state = g.env->State(0);
  const double vp = 25.0 * 1852.0 / 3600.0, ve = 35.0 * 1852.0 / 3600.0;
  EXPECT_NEAR(state.x[0], 500.0 + vp * std::cos(0.5), 1e-9);
  EXPECT_NEAR(state.y[0], 500.0 + vp * std::sin(0.5), 1e-9);
  EXPECT_NEAR(state.fields[usv::kTheta][0], 0.5 + M_PI / 16, 1e-12);
  EXPECT_NEAR(state.x[P], 1000.0, 1e-9);
  EXPECT_NEAR(state.y[P], ve, 1e-9);
  EXPECT_NEAR(state.fields[usv::kTheta][P], M_PI / 2 + M_PI / 16, 1e-12);  // turning left toward the island
}

TEST(Rules, HeadingsWrapToMinusPiPi) {
  AgentStates s = RingState(P, E);
  Place(s, 0, 500.0, 500.0, M_PI - 0.01);
  Game g(s);
  std::vector<int32_t> actions(P, kStraight);
  actions[0] = 2;  // + pi/16 crosses pi
  g.Step(actions);
  const double theta = g.env->State(0).fields[usv::kTheta][0];
  EXPECT_NEAR(theta, -M_PI - 0.01 + M_PI / 16, 1e-12);
  EXPECT_GE(theta, -M_PI);
}

TEST(Rules, ObservationHasTheSpecLayout) {
  AgentStates s = RingState(P, E);
  const double L = 1700.0;
  Place(s, 0, 300.0, 400.0, 0.3);
  Place(s, 1, 300.0, 900.0, 1.0);   // 500 m away
  Place(s, 2, 300.0, 600.0, 2.0);   // 200 m away: nearest pursuer
  Kill(s, 3);                       // dead: not visible
  Place(s, 4, 300.0, -1200.0, 0.0); // 1600 m away: beyond detection range
  Place(s, P, 300.0, 700.0, -1.0);  // 300 m away
  Place(s, P + 1, 600.0, 400.0, 0.5);  // 300 m away too: tie, index order
  Game g(s);
  const auto obs = g.env->Observations();
  ASSERT_EQ(g.env->Spec().obs_size, 54);
  const float* o = obs.data();
  EXPECT_FLOAT_EQ(o[0], 300.0 / L);
  EXPECT_FLOAT_EQ(o[1], 400.0 / L);
  EXPECT_FLOAT_EQ(o[2], std::cos(0.3));
  EXPECT_FLOAT_EQ(o[3], std::sin(0.3));
  EXPECT_FLOAT_EQ(o[4], 25.0 / 35.0);
  EXPECT_FLOAT_EQ(o[5], 1.0f);
  EXPECT_FLOAT_EQ(o[6], -300.0 / L);
  EXPECT_FLOAT_EQ(o[7], -400.0 / L);
  EXPECT_FLOAT_EQ(o[8], 500.0 / L);
  // Other pursuers: 2 (200 m), 1 (500 m), then two empty slots (3 dead, 4 too far).
  const float* others = o + 9;
  EXPECT_FLOAT_EQ(others[0], 1.0f);
  EXPECT_FLOAT_EQ(others[1], 0.0f);
  EXPECT_FLOAT_EQ(others[2], 200.0 / L);
  EXPECT_FLOAT_EQ(others[3], std::cos(2.0));
  EXPECT_FLOAT_EQ(others[4], std::sin(2.0));
  EXPECT_FLOAT_EQ(others[5], 1.0f);
  EXPECT_FLOAT_EQ(others[7], 500.0 / L);
  for (int k = 10; k < 20; ++k) EXPECT_EQ(others[k], 0.0f) << k;
  // Evaders: the tie at 300 m goes to the lower index (P before P+1); the ring evaders beyond.
  const float* evaders = o + 29;
  EXPECT_FLOAT_EQ(evaders[0], 1.0f);
  EXPECT_FLOAT_EQ(evaders[2], 300.0 / L);
  EXPECT_FLOAT_EQ(evaders[3], std::cos(-1.0));
  EXPECT_FLOAT_EQ(evaders[5], 1.0f);
  EXPECT_FLOAT_EQ(evaders[6], 300.0 / L);
  EXPECT_FLOAT_EQ(evaders[7], 0.0f);
  // The third visible evader is the nearest ring evader, and lower ones follow by distance.
  for (int slot = 2; slot < E; ++slot) {
    if (evaders[slot * 5] == 0.0f) continue;
    const double d_prev = std::hypot(evaders[(slot - 1) * 5 + 1], evaders[(slot - 1) * 5 + 2]);
    const double d = std::hypot(evaders[slot * 5 + 1], evaders[slot * 5 + 2]);
    EXPECT_LE(d_prev, d + 1e-6);
  }
  // The dead pursuer observes zeros.
  for (int k = 0; k < 54; ++k) ASSERT_EQ(obs[3 * 54 + k], 0.0f);
}

TEST(Rules, OutOfRangeParametersAreRefusedNamingTheKey) {
  auto message = [](const std::string& params) -> std::string {
    try {
      MakeUsv(params);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message("{pursuer_speed_kn: -3}").find("pursuer_speed_kn"), std::string::npos);
  EXPECT_NE(message("{num_pursuers: 0}").find("num_pursuers"), std::string::npos);
  EXPECT_NE(message("{evader_life: 0}").find("evader_life"), std::string::npos);
  EXPECT_NE(message("{pursuer_life: 0}").find("pursuer_life"), std::string::npos);
  EXPECT_NE(message("{attack_range: 0}").find("attack_range"), std::string::npos);
  EXPECT_NE(message("{evader_policy: sneak}").find("rush"), std::string::npos);
  EXPECT_NE(message("{evader_spawn_radius_min: 2000}").find("evader_spawn_radius_max"), std::string::npos);
  EXPECT_NE(message("{pursuer_spawn_radius: 100}").find("pursuer_spawn_radius"), std::string::npos);
  EXPECT_NE(message("{speed: 3}").find("speed"), std::string::npos);
}

TEST(Rules, ResetFromASeedFollowsTheSpawnRules) {
  auto env = MakeUsv("{num_envs: 4}");
  env->Reset(11);
  for (int e = 0; e < 4; ++e) {
    const auto s = env->State(e);
    for (int k = 0; k < P; ++k) {
      EXPECT_NEAR(std::hypot(s.x[k], s.y[k]), 200.0, 1e-9);
      EXPECT_NEAR(std::remainder(std::atan2(s.y[k], s.x[k]) - 2 * M_PI * k / P, 2 * M_PI), 0.0, 1e-9);
    }
    for (int j = P; j < P + E; ++j) {
      const double r = std::hypot(s.x[j], s.y[j]);
      EXPECT_GE(r, 1650.0);
      EXPECT_LE(r, 1900.0);
    }
    for (int a = 0; a < P + E; ++a) {
      EXPECT_EQ(s.fields[usv::kLife][a], 3);
      EXPECT_EQ(s.alive[a], 1);
      EXPECT_GE(s.fields[usv::kTheta][a], -M_PI);
      EXPECT_LT(s.fields[usv::kTheta][a], M_PI);
    }
  }
  // Different episodes differ.
  EXPECT_NE(env->State(0).x[P], env->State(1).x[P]);
}

TEST(Rules, ConfigFileHoldsTheSpecDefaults) {
  const YAML::Node config = LoadYamlFile(std::string(PREFMARL_SOURCE_DIR) + "/configs/usv_pursuit.yaml");
  auto from_file = LoadedRegistry().Create<Environment>("usv_pursuit", config);
  EXPECT_EQ(from_file->ResolvedParams().ToYamlString(), MakeUsv()->ResolvedParams().ToYamlString());
  EXPECT_EQ(config.size(), from_file->ResolvedParams().Yaml().size() - 2);  // all but num_envs, num_threads
}

}  // namespace
}  // namespace prefmarl::testing

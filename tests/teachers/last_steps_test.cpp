// LastSteps (episode.hpp), the window the myopic teacher judges: states, steps and events cut
// consistently, agents dead before the window, and the verdicts' evidence mapped back. FirstSteps,
// the episode as it stood after a step (what a running reward scores), cut the same way.
#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/teacher.hpp"
#include "usv_domain/episode_builder.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl {
namespace {

// 3 pursuers, 2 evaders, 10 steps, with observations, and every per-state and per-step value
// telling its row: v = 10 t + agent, action = step index mod 7, reward = t + 0.5 p. Pursuer 0
// hits the island on step 2, evader 0 (agent 3) is killed on step 8 by pursuers 1 and 2, which
// engage it on steps 7 and 8; pursuer 2 leaves the square on step 9.
EpisodeRecord TenSteps() {
  usv::EpisodeBuilder builder(3, 2, 10);
  builder.Engage(7, 1, 0).Engage(8, 1, 0).Engage(8, 2, 0).Crash(0, 2).KilledBy(3, 8, {1, 2});
  builder.Crash(2, 9, "boundary_exit").Id(17);
  EpisodeRecord episode = builder.Record();
  episode.seed = 99;
  episode.obs_size = 2;
  episode.Allocate(episode.length, /*with_observations=*/true);
  for (int t = 0; t <= episode.length; ++t) {
    for (int a = 0; a < episode.num_agents; ++a) episode.field_values[usv::kSpeed][episode.StateIndex(t, a)] = static_cast<float>(10 * t + a);
  }
  for (int t = 0; t < episode.length; ++t) {
    for (int p = 0; p < episode.num_learning; ++p) {
      episode.action[episode.StepIndex(t, p)] = static_cast<int8_t>(episode.StepIndex(t, p) % 7);
      episode.reward[episode.StepIndex(t, p)] = static_cast<float>(t + 0.5 * p);
      episode.observation[episode.StepIndex(t, p) * 2 + 1] = static_cast<float>(t);
    }
  }
  episode.Validate("test episode");
  return episode;
}

// `cut`'s states and steps are those of `episode` from state `first` on.
void ExpectTheStepsOf(const EpisodeRecord& episode, int first, const EpisodeRecord& cut) {
  for (int t = 0; t <= cut.length; ++t) {
    for (int a = 0; a < episode.num_agents; ++a) {
      EXPECT_EQ(cut.field_values[usv::kSpeed][cut.StateIndex(t, a)], episode.field_values[usv::kSpeed][episode.StateIndex(t + first, a)]);
      EXPECT_EQ(cut.alive[cut.StateIndex(t, a)], episode.alive[episode.StateIndex(t + first, a)]);
    }
  }
  for (int t = 0; t < cut.length; ++t) {
    for (int p = 0; p < episode.num_learning; ++p) {
      EXPECT_EQ(cut.action[cut.StepIndex(t, p)], episode.action[episode.StepIndex(t + first, p)]);
      EXPECT_EQ(cut.reward[cut.StepIndex(t, p)], episode.reward[episode.StepIndex(t + first, p)]);
      EXPECT_EQ(cut.Observation(t, p)[1], static_cast<float>(t + first));
      for (int e = 0; e < 2; ++e) EXPECT_EQ(cut.PairFlag(usv::kInRange, t, p, e), episode.PairFlag(usv::kInRange, t + first, p, e));
    }
  }
}

TEST(LastStepsTest, CutsStatesStepsAndEventsToTheWindow) {
  const EpisodeRecord episode = TenSteps();
  const EpisodeRecord window = LastSteps(episode, 4);  // states 6..10, steps 7..10
  ASSERT_NO_THROW(window.Validate("window"));
  EXPECT_EQ(window.length, 4);
  EXPECT_EQ(window.id, 17);
  EXPECT_EQ(window.seed, 0u);
  EXPECT_EQ(window.outcome, episode.outcome);
  ExpectTheStepsOf(episode, 6, window);
  EXPECT_TRUE(window.PairFlag(usv::kInRange, 0, 1, 0));  // episode step 7 is the window's step 1
  // The crash of step 2 happened before the window: pursuer 0 is dead in all of it, without an event.
  ASSERT_EQ(window.events.size(), 2u);
  EXPECT_EQ(window.KindName(window.events[0]), "evader_killed");
  EXPECT_EQ(window.events[0].step, 2);
  EXPECT_EQ(window.events[0].others, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(window.KindName(window.events[1]), "boundary_exit");
  EXPECT_EQ(window.events[1].step, 3);
  for (int t = 0; t <= 4; ++t) EXPECT_EQ(window.alive[window.StateIndex(t, 0)], 0);
}

TEST(LastStepsTest, EdgesOfTheWindow) {
  const EpisodeRecord episode = TenSteps();
  const EpisodeRecord whole = LastSteps(episode, 10);
  EXPECT_EQ(whole.length, 10);
  EXPECT_EQ(whole.events.size(), episode.events.size());
  EXPECT_EQ(LastSteps(episode, 25).field_values, episode.field_values);
  // No step: the last state alone, and an event of the last step is outside it.
  const EpisodeRecord last = LastSteps(episode, 0);
  ASSERT_NO_THROW(last.Validate("last state"));
  EXPECT_EQ(last.length, 0);
  EXPECT_EQ(last.field_values[usv::kSpeed][last.StateIndex(0, 4)], episode.field_values[usv::kSpeed][episode.StateIndex(10, 4)]);
  EXPECT_TRUE(last.events.empty());
  // One step: the kill of step 8 is before it, so only events of step 10 would remain (none).
  EXPECT_TRUE(LastSteps(episode, 1).events.empty());
  EXPECT_EQ(LastSteps(episode, 2).events.size(), 1u);  // the exit on step 9
  EXPECT_THROW(LastSteps(episode, -1), ConfigError);
}

TEST(FirstStepsTest, CutsStatesStepsAndEventsAfterTheStep) {
  const EpisodeRecord episode = TenSteps();
  const EpisodeRecord prefix = FirstSteps(episode, 8);  // states 0..8, steps 1..8
  ASSERT_NO_THROW(prefix.Validate("prefix"));
  EXPECT_EQ(prefix.length, 8);
  EXPECT_EQ(prefix.id, 17);
  EXPECT_EQ(prefix.seed, 99u);
  EXPECT_EQ(prefix.outcome, Outcome::kTimeout);
  ExpectTheStepsOf(episode, 0, prefix);
  // The crash of step 2 and the kill of step 8 happened; the exit of step 9 not yet.
  ASSERT_EQ(prefix.events.size(), 2u);
  EXPECT_EQ(prefix.KindName(prefix.events[1]), "evader_killed");
  EXPECT_EQ(prefix.events[1].step, 8);
  EXPECT_EQ(FirstSteps(episode, 7).events.size(), 1u);
  EXPECT_EQ(FirstSteps(episode, 0).length, 0);
  EXPECT_TRUE(FirstSteps(episode, 0).events.empty());
  EXPECT_EQ(FirstSteps(episode, 10).outcome, episode.outcome);  // the whole episode
  EXPECT_THROW(FirstSteps(episode, -1), ConfigError);
}

TEST(LastStepsTest, TheMyopicTeacherJudgesTheWindowWithEvidenceInTheWholeEpisode) {
  const EpisodeRecord episode = TenSteps();
  const auto teacher = LoadedRegistry().Create<Teacher>("myopic", YAML::Load("{steps: 4}"));
  teacher->Attach(LoadedRegistry().Create<Evaluator>("in_circle"));
  const AgentAnswer answer = teacher->LabelEpisode(episode, 1);
  ASSERT_TRUE(answer.answered);
  EXPECT_EQ(answer.record.source, "teacher:myopic(steps=4)");
  // The crash on step 2 is not seen; the exit on step 9 is, and its evidence names step 9.
  EXPECT_EQ(answer.record.agents[0].verdict, Verdict::kGood);
  ASSERT_EQ(answer.record.agents[2].verdict, Verdict::kPoor);
  EXPECT_EQ(answer.record.agents[2].evidence.at(0).kind, "crash");
  EXPECT_EQ(answer.record.agents[2].evidence.at(0).step, 9);
  // Seeing the whole episode, the oracle sees both.
  const auto oracle = LoadedRegistry().Create<Teacher>("oracle");
  oracle->Attach(LoadedRegistry().Create<Evaluator>("in_circle"));
  const LabelRecord whole = oracle->LabelEpisode(episode, 1).record;
  EXPECT_EQ(whole.agents[0].verdict, Verdict::kPoor);
  EXPECT_EQ(whole.agents[2].evidence.at(0).step, 9);
}

}  // namespace
}  // namespace prefmarl

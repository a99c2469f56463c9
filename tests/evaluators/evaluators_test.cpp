// The three criteria of shared/spec/criteria.md on hand-built episodes (each rule, both sides of
// each threshold) and on the golden episodes' recorded verdicts.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "usv_domain/episode_builder.hpp"
#include "support/golden.hpp"

namespace prefmarl {
namespace {


std::shared_ptr<Evaluator> Make(const std::string& name, const std::string& params_yaml = "{}") {
  return LoadedRegistry().Create<Evaluator>(name, YAML::Load(params_yaml));
}

std::vector<std::string> Verdicts(const LabelRecord& record) {
  std::vector<std::string> out;
  for (const auto& agent : record.agents) out.push_back(ToString(agent.verdict));
  return out;
}

const Evidence* Find(const AgentLabel& label, const std::string& kind) {
  for (const auto& evidence : label.evidence) {
    if (evidence.kind == kind) return &evidence;
  }
  return nullptr;
}

// ---- InCircle ----

TEST(InCircleTest, BoundaryIsInsideAndJustBeyondIsOutside) {
  usv::EpisodeBuilder b(3, 1, 4);
  b.Place(0, 2, 700.0, 0.0);        // exactly on the circle: still inside
  b.Place(1, 3, 0.0, -700.01);      // just outside from state 3
  const LabelRecord r = Make("in_circle")->Evaluate(b.Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"good", "poor", "good"}));
  const Evidence* outside = Find(r.agents[1], "first_outside");
  ASSERT_NE(outside, nullptr);
  EXPECT_EQ(outside->step, 3);
  EXPECT_NEAR(outside->y, -700.01, 1e-3);
  EXPECT_NEAR(outside->value, 700.01, 1e-3);
  EXPECT_EQ(Find(r.agents[0], "first_outside"), nullptr);
  const Evidence* farthest = Find(r.agents[0], "max_distance");
  ASSERT_NE(farthest, nullptr);
  EXPECT_EQ(farthest->step, 2);
  EXPECT_NEAR(farthest->value, 700.0, 1e-3);
  EXPECT_DOUBLE_EQ(r.TeamShare(), 2.0 / 3.0);
}

TEST(InCircleTest, TheStateOfTheDeathStepIsNotChecked) {
  usv::EpisodeBuilder b(2, 1, 5);
  b.Place(0, 3, 900.0, 0.0).Kill(0, 3);  // outside only in states where it is no longer alive
  b.Place(1, 3, 900.0, 0.0).Kill(1, 4);  // alive and outside in state 3
  const LabelRecord r = Make("in_circle")->Evaluate(b.Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"good", "poor"}));
}

TEST(InCircleTest, RadiusIsAParameter) {
  usv::EpisodeBuilder b(1, 1, 2);
  b.Place(0, 0, 300.0, 400.0);  // 500 m in every state
  EXPECT_EQ(Verdicts(Make("in_circle", "{circle_radius: 499}")->Evaluate(b.Record())),
            (std::vector<std::string>{"poor"}));
  EXPECT_EQ(Verdicts(Make("in_circle", "{circle_radius: 500}")->Evaluate(b.Record())),
            (std::vector<std::string>{"good"}));
}

TEST(CommonRuleTest, ACrashIsPoorUnderEveryCriterionUnlessSwitchedOff) {
  usv::EpisodeBuilder b(2, 2, 6);
  b.Place(0, 0, 0.0, -150.0).Place(0, 3, 0.0, -100.0).Crash(0, 3);  // hits the island on step 3
  b.Place(1, 0, 1100.0, 0.0);
  b.Engage(2, 0, 0).Engage(2, 1, 1);  // engages what the tests below assign, so only the crash counts
  for (const char* name : {"in_circle", "crossing", "assignment"}) {
    SCOPED_TRACE(name);
    const LabelRecord r = Make(name)->Evaluate(b.Record());
    EXPECT_EQ(r.agents[0].verdict, Verdict::kPoor);
    const Evidence* crash = Find(r.agents[0], "crash");
    ASSERT_NE(crash, nullptr);
    EXPECT_EQ(crash->step, 3);
    EXPECT_NEAR(crash->y, -100.0, 1e-3);
    const LabelRecord lenient = Make(name, "{crash_is_poor: false}")->Evaluate(b.Record());
    EXPECT_EQ(Find(lenient.agents[0], "crash"), nullptr);
  }
  EXPECT_EQ(Make("in_circle", "{crash_is_poor: false}")->Evaluate(b.Record()).agents[0].verdict, Verdict::kGood);
  EXPECT_EQ(Make("crossing", "{crash_is_poor: false}")->Evaluate(b.Record()).agents[0].verdict, Verdict::kGood);
}

// ---- Crossing ----

// Pursuer 0 moves (-100, 0) -> (100, 0) on step 1 (states 0 -> 1); pursuer 1 moves from a0 to a1
// on step s+1 (states s -> s+1) and stands still otherwise.
usv::EpisodeBuilder CrossingEpisode(int s, double ax0, double ay0, double ax1, double ay1, int length = 24) {
  usv::EpisodeBuilder b(3, 1, length);
  b.Place(0, 0, -100.0, 0.0).Place(0, 1, 100.0, 0.0);
  b.Place(1, 0, ax0, ay0).Place(1, s + 1, ax1, ay1);
  return b;
}

TEST(CrossingTest, CrossingPathsAreBothPoorWithThePointAndSteps) {
  const LabelRecord r = Make("crossing")->Evaluate(CrossingEpisode(0, 20.0, -50.0, 20.0, 50.0).Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"poor", "poor", "good"}));
  const Evidence* e0 = Find(r.agents[0], "crossing");
  const Evidence* e1 = Find(r.agents[1], "crossing");
  ASSERT_NE(e0, nullptr);
  ASSERT_NE(e1, nullptr);
  EXPECT_EQ(e0->other, 1);
  EXPECT_EQ(e1->other, 0);
  EXPECT_EQ(e0->step, 0);
  EXPECT_EQ(e0->other_step, 0);
  EXPECT_NEAR(e0->x, 20.0, 1e-4);
  EXPECT_NEAR(e0->y, 0.0, 1e-4);
  EXPECT_NEAR(e1->x, 20.0, 1e-4);
}

TEST(CrossingTest, WindowBoundsTheStepDifference) {
  const LabelRecord inside = Make("crossing")->Evaluate(CrossingEpisode(10, 0.0, -50.0, 0.0, 50.0).Record());
  EXPECT_EQ(Verdicts(inside), (std::vector<std::string>{"poor", "poor", "good"}));
  const Evidence* e1 = Find(inside.agents[1], "crossing");
  ASSERT_NE(e1, nullptr);
  EXPECT_EQ(e1->step, 10);
  EXPECT_EQ(e1->other_step, 0);
  const LabelRecord outside = Make("crossing")->Evaluate(CrossingEpisode(11, 0.0, -50.0, 0.0, 50.0).Record());
  EXPECT_EQ(Verdicts(outside), (std::vector<std::string>{"good", "good", "good"}));
  const LabelRecord wider =
      Make("crossing", "{crossing_window: 11}")->Evaluate(CrossingEpisode(11, 0.0, -50.0, 0.0, 50.0).Record());
  EXPECT_EQ(Verdicts(wider), (std::vector<std::string>{"poor", "poor", "good"}));
}

TEST(CrossingTest, TouchingCountsAndAHairAwayDoesNot) {
  const LabelRecord touch = Make("crossing")->Evaluate(CrossingEpisode(2, 30.0, 50.0, 30.0, 0.0).Record());
  EXPECT_EQ(Verdicts(touch), (std::vector<std::string>{"poor", "poor", "good"}));
  const Evidence* e = Find(touch.agents[0], "crossing");
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(e->x, 30.0, 1e-4);
  EXPECT_NEAR(e->y, 0.0, 1e-4);
  const LabelRecord apart = Make("crossing")->Evaluate(CrossingEpisode(2, 30.0, 50.0, 30.0, 0.01).Record());
  EXPECT_EQ(Verdicts(apart), (std::vector<std::string>{"good", "good", "good"}));
}

TEST(CrossingTest, ParallelPathsDoNotCrossAndCollinearOverlapDoes) {
  const LabelRecord parallel = Make("crossing")->Evaluate(CrossingEpisode(0, -100.0, 10.0, 100.0, 10.0).Record());
  EXPECT_EQ(Verdicts(parallel), (std::vector<std::string>{"good", "good", "good"}));
  const LabelRecord overlap = Make("crossing")->Evaluate(CrossingEpisode(3, 50.0, 0.0, 200.0, 0.0).Record());
  EXPECT_EQ(Verdicts(overlap), (std::vector<std::string>{"poor", "poor", "good"}));
  const Evidence* e = Find(overlap.agents[1], "crossing");
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(e->y, 0.0, 1e-4);
  EXPECT_GE(e->x, 50.0 - 1e-4);
  EXPECT_LE(e->x, 100.0 + 1e-4);
  const LabelRecord disjoint = Make("crossing")->Evaluate(CrossingEpisode(3, 150.0, 0.0, 300.0, 0.0).Record());
  EXPECT_EQ(Verdicts(disjoint), (std::vector<std::string>{"good", "good", "good"}));
}

TEST(CrossingTest, MovesOfADeadPursuerDoNotCount) {
  // Pursuer 1's crossing move ends in a state where it is no longer alive.
  usv::EpisodeBuilder b = CrossingEpisode(0, 0.0, -50.0, 0.0, 50.0);
  b.Kill(1, 1);
  EXPECT_EQ(Verdicts(Make("crossing")->Evaluate(b.Record())), (std::vector<std::string>{"good", "good", "good"}));
}

// ---- Assignment ----

// Two pursuers and two evaders placed so that the min-sum matching is p0 -> e1, p1 -> e0 although
// e0 is p0's nearest evader: costs |p0e0| = 100, |p0e1| = 200, |p1e0| = 150, |p1e1| = 1000.
usv::EpisodeBuilder AssignmentEpisode(int length = 8) {
  usv::EpisodeBuilder b(2, 2, length);
  b.Place(0, 0, 0.0, 0.0).Place(2, 0, 100.0, 0.0);   // e0 (agent 2)
  b.Place(3, 0, 0.0, 200.0);                         // e1 (agent 3)
  b.Place(1, 0, 100.0, -150.0);                      // p1: 150 from e0, ~1005 from e1
  return b;
}

TEST(AssignmentTest, MatchingIsMinSumNotGreedy) {
  usv::EpisodeBuilder b = AssignmentEpisode();
  b.Engage(2, 0, 1).Engage(3, 1, 0);
  const LabelRecord r = Make("assignment")->Evaluate(b.Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"good", "good"}));
  const Evidence* assigned = Find(r.agents[0], "assigned");
  ASSERT_NE(assigned, nullptr);
  EXPECT_EQ(assigned->other, 3);
  EXPECT_EQ(assigned->step, 0);
  EXPECT_NEAR(assigned->value, 200.0, 1e-3);
  const Evidence* first = Find(r.agents[1], "first_engagement");
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->step, 3);
  EXPECT_EQ(first->other, 2);
}

TEST(AssignmentTest, NeverEngagingTheAssignedEvaderIsPoor) {
  usv::EpisodeBuilder b = AssignmentEpisode();
  b.Engage(2, 0, 1);
  const LabelRecord r = Make("assignment")->Evaluate(b.Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"good", "poor"}));
  const Evidence* never = Find(r.agents[1], "never_engaged");
  ASSERT_NE(never, nullptr);
  EXPECT_EQ(never->other, 2);
}

TEST(AssignmentTest, EngagingAnotherWhileTheAssignedLivesIsPoor) {
  usv::EpisodeBuilder b = AssignmentEpisode();
  b.Engage(2, 0, 1).Engage(4, 0, 0);  // p0 engages e0 while e1 is alive
  b.Engage(3, 1, 0);
  const LabelRecord r = Make("assignment")->Evaluate(b.Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"poor", "good"}));
  const Evidence* other = Find(r.agents[0], "engaged_other");
  ASSERT_NE(other, nullptr);
  EXPECT_EQ(other->step, 4);
  EXPECT_EQ(other->other, 2);
}

TEST(AssignmentTest, DoubleEngagementOnOneStepIsPoor) {
  usv::EpisodeBuilder b = AssignmentEpisode();
  b.Engage(2, 0, 1).Engage(2, 0, 0).Engage(3, 1, 0);
  EXPECT_EQ(Verdicts(Make("assignment")->Evaluate(b.Record())), (std::vector<std::string>{"poor", "good"}));
}

TEST(AssignmentTest, EngagingAnotherAfterTheAssignedDiedIsFine) {
  usv::EpisodeBuilder b = AssignmentEpisode();
  b.Engage(2, 0, 1).Kill(3, 2);  // p0 kills e1 on step 2
  b.Engage(3, 0, 0);             // then engages e0 on step 3: e1 is no longer alive before combat
  b.Engage(3, 1, 0);
  EXPECT_EQ(Verdicts(Make("assignment")->Evaluate(b.Record())), (std::vector<std::string>{"good", "good"}));
  // On the killing step itself the assigned evader is alive before combat.
  usv::EpisodeBuilder same = AssignmentEpisode();
  same.Engage(2, 0, 1).Engage(2, 0, 0).Kill(3, 2).Engage(3, 1, 0);
  EXPECT_EQ(Verdicts(Make("assignment")->Evaluate(same.Record())), (std::vector<std::string>{"poor", "good"}));
}

TEST(AssignmentTest, MorePursuersThanEvaders) {
  // Three pursuers, one evader at the origin; p1 is nearest, so p0 and p2 are unassigned.
  auto episode = [] {
    usv::EpisodeBuilder b(3, 1, 6);
    b.Place(3, 0, 0.0, 0.0);
    b.Place(0, 0, 300.0, 0.0).Place(1, 0, 0.0, 100.0).Place(2, 0, -300.0, 0.0);
    b.Engage(1, 1, 0);
    return b;
  };
  usv::EpisodeBuilder b = episode();
  b.Engage(2, 0, 0);  // p0 engages p1's evader while p1 is alive
  const LabelRecord r = Make("assignment")->Evaluate(b.Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"poor", "good", "good"}));
  EXPECT_EQ(Find(r.agents[0], "assigned"), nullptr);
  const Evidence* other = Find(r.agents[0], "engaged_other");
  ASSERT_NE(other, nullptr);
  EXPECT_EQ(other->other, 3);
  usv::EpisodeBuilder after = episode();
  after.Kill(1, 3).Engage(4, 0, 0);  // p1 died on step 3: p0 may engage from step 4 on
  EXPECT_EQ(Verdicts(Make("assignment")->Evaluate(after.Record())), (std::vector<std::string>{"good", "good", "good"}));
  usv::EpisodeBuilder crashed = episode();
  crashed.Crash(1, 4).Engage(4, 0, 0);  // p1 hits the island on step 4, before its combat
  EXPECT_EQ(Verdicts(Make("assignment")->Evaluate(crashed.Record())), (std::vector<std::string>{"good", "poor", "good"}));
}

TEST(AssignmentTest, MoreEvadersThanPursuers) {
  usv::EpisodeBuilder b(1, 3, 6);
  b.Place(0, 0, 0.0, 0.0).Place(1, 0, 500.0, 0.0).Place(2, 0, 200.0, 0.0).Place(3, 0, 900.0, 0.0);
  b.Engage(1, 0, 1);
  const LabelRecord r = Make("assignment")->Evaluate(b.Record());
  EXPECT_EQ(Verdicts(r), (std::vector<std::string>{"good"}));
  EXPECT_EQ(Find(r.agents[0], "assigned")->other, 2);
  b.Engage(2, 0, 2);  // an unassigned evader while its own is alive
  EXPECT_EQ(Verdicts(Make("assignment")->Evaluate(b.Record())), (std::vector<std::string>{"poor"}));
}

TEST(AssignmentTest, EqualDistancesGoToTheLexicographicallySmallestMatching) {
  // Both pursuers are 100 m from both evaders: p0 gets e0.
  usv::EpisodeBuilder b(2, 2, 3);
  b.Place(0, 0, 0.0, 0.0).Place(1, 0, 0.0, 200.0).Place(2, 0, 100.0, 100.0).Place(3, 0, -100.0, 100.0);
  const LabelRecord r = Make("assignment")->Evaluate(b.Record());
  EXPECT_EQ(Find(r.agents[0], "assigned")->other, 2);
  EXPECT_EQ(Find(r.agents[1], "assigned")->other, 3);
}

// ---- Margins ----

constexpr double kInfinity = std::numeric_limits<double>::infinity();

TEST(MarginsTest, InCircleMeasuresHowFarInsideTheCircleAPursuerStayed) {
  usv::EpisodeBuilder b(4, 1, 4);
  b.Place(0, 2, 700.0, 0.0);    // on the circle: good by 0 m
  b.Place(1, 3, 0.0, -700.01);  // 0.01 m out
  b.Place(3, 0, 0.0, -150.0).Place(3, 3, 0.0, -100.0).Crash(3, 3);  // a crash is poor with no degree
  const auto in_circle = Make("in_circle");
  ASSERT_TRUE(in_circle->MeasuresMargins());
  const std::vector<double> margins = in_circle->Margins(b.Record());
  ASSERT_EQ(margins.size(), 4u);
  EXPECT_DOUBLE_EQ(margins[0], 0.0);
  EXPECT_NEAR(margins[1], -0.01, 1e-4);  // positions are stored as float
  EXPECT_NEAR(margins[2], 700.0 - 500.0, 1e-9);  // pursuer 2 stands at (0, -500)
  EXPECT_EQ(margins[3], -kInfinity);
  // With the crash rule off, the crashed pursuer is measured like the others while alive (150 m
  // from the centre).
  EXPECT_NEAR(Make("in_circle", "{crash_is_poor: false}")->Margins(b.Record())[3], 550.0, 1e-9);
}

TEST(MarginsTest, CrossingMeasuresTheClosestApproachOrTheDeepestCrossing) {
  const auto crossing = Make("crossing");
  ASSERT_TRUE(crossing->MeasuresMargins());
  // A full cross: pursuer 1's move (20, -50) -> (20, 50) ends 50 m beyond pursuer 0's path.
  const std::vector<double> cross = crossing->Margins(CrossingEpisode(0, 20.0, -50.0, 20.0, 50.0).Record());
  EXPECT_DOUBLE_EQ(cross[0], -50.0);
  EXPECT_DOUBLE_EQ(cross[1], -50.0);
  // Pursuer 2 stands at (0, -500); the closest move of another was pursuer 1's start at (20, -50).
  EXPECT_NEAR(cross[2], std::hypot(20.0, 450.0), 1e-9);
  // Touching is a crossing of depth 0; a hair away is good by the hair.
  const std::vector<double> touch = crossing->Margins(CrossingEpisode(2, 30.0, 50.0, 30.0, 0.0).Record());
  EXPECT_LE(touch[0], 0.0);  // minus a distance of 0, up to rounding in the segment arithmetic
  EXPECT_NEAR(touch[0], 0.0, 1e-9);
  EXPECT_EQ(crossing->Evaluate(CrossingEpisode(2, 30.0, 50.0, 30.0, 0.0).Record()).agents[0].verdict, Verdict::kPoor);
  const std::vector<double> apart = crossing->Margins(CrossingEpisode(2, 30.0, 50.0, 30.0, 0.01).Record());
  EXPECT_NEAR(apart[0], 0.01, 1e-9);
  EXPECT_NEAR(apart[1], 0.01, 1e-9);
  // Outside the window the crossing moves are not compared: the closest moves within it are
  // pursuer 0's on step 1 and pursuer 1 waiting at (0, -50), 50 m apart.
  const std::vector<double> late = crossing->Margins(CrossingEpisode(11, 0.0, -50.0, 0.0, 50.0).Record());
  EXPECT_DOUBLE_EQ(late[0], 50.0);
  EXPECT_DOUBLE_EQ(late[1], 50.0);
}

TEST(MarginsTest, AssignmentMeasuresNoneAndSaysSo) {
  const auto assignment = Make("assignment");
  EXPECT_FALSE(assignment->MeasuresMargins());
  try {
    assignment->Margins(AssignmentEpisode().Record());
    ADD_FAILURE() << "Margins() answered for assignment";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("evaluator 'assignment' measures no margins"), std::string::npos) << e.what();
  }
}

// ---- Golden episodes ----

TEST(GoldenVerdictsTest, EveryRecordedVerdictIsReproduced) {
  const auto& golden = testing::GoldenEpisodes();
  ASSERT_FALSE(golden.empty());
  int compared = 0;
  for (const auto& episode : golden) {
    for (const auto& [criterion, expected] : episode.verdicts) {
      SCOPED_TRACE("episode " + std::to_string(episode.record.id) + " (" + episode.label + "), " + criterion);
      EXPECT_EQ(Verdicts(Make(criterion)->Evaluate(episode.record)), expected);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 3 * static_cast<int>(golden.size()));
}

}  // namespace
}  // namespace prefmarl

// The scripted `heuristic` pursuers: they defend the island on fixed seeds without wrecking a
// boat, keep the exact initial assignment, and refuse a batch they cannot read.
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/matching.hpp"
#include "usv_test_util.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::testing {
namespace {

// Plays episodes 0..episodes-1 of `seed` with the heuristic on `num_envs` games.
CollectSummary Play(int num_envs, int episodes, uint64_t seed, const std::function<void(EpisodeRecord&&)>& sink) {
  auto env = MakeUsv("{num_envs: " + std::to_string(num_envs) + "}");
  auto policy = LoadedRegistry().Create<Policy>("heuristic");
  CollectOptions options;
  options.episodes = episodes;
  options.seed = seed;
  options.with_observations = false;
  return CollectEpisodes(*env, *policy, options, sink);
}

TEST(Heuristic, DefendsTheIslandWithoutWreckingABoat) {
  int wrecks = 0, engaged_assigned = 0, pursuers = 0;
  const CollectSummary summary = Play(8, 40, 1, [&](EpisodeRecord&& r) {
    for (const auto& ev : r.events) {
      wrecks += r.KindName(ev) == "island_collision" || r.KindName(ev) == "boundary_exit";
    }
    // The exact min-sum assignment of state 0: each pursuer should meet its own evader.
    const int P = r.num_learning, E = r.NumOthers();
    std::vector<double> cost(static_cast<std::size_t>(P) * E);
    for (int i = 0; i < P; ++i) {
      for (int j = 0; j < E; ++j) {
        const std::size_t a = r.StateIndex(0, i), b = r.StateIndex(0, P + j);
        cost[i * E + j] = std::hypot(static_cast<double>(r.x[b]) - r.x[a], static_cast<double>(r.y[b]) - r.y[a]);
      }
    }
    const Matching m = MinSumMatching(P, E, cost);
    for (int i = 0; i < P; ++i) {
      ++pursuers;
      for (int t = 0; t < r.length; ++t) {
        if (r.PairFlag(usv::kInRange, t, i, m.row_to_col[i])) {
          ++engaged_assigned;
          break;
        }
      }
    }
  });
  EXPECT_GE(summary.successes, 38) << "of 40";
  EXPECT_EQ(wrecks, 0);
  EXPECT_GE(engaged_assigned, pursuers * 9 / 10);
}

TEST(Heuristic, IsDeterministic) {
  auto play = [] {
    std::vector<int8_t> actions;
    Play(2, 3, 8, [&](EpisodeRecord&& r) { actions.insert(actions.end(), r.action.begin(), r.action.end()); });
    return actions;
  };
  EXPECT_EQ(play(), play());
}

TEST(Heuristic, NegativeSafetyMarginIsRefused) {
  try {
    LoadedRegistry().Create<Policy>("heuristic", YAML::Load("{safety_margin: -1}"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("safety_margin"), std::string::npos);
  }
}

}  // namespace
}  // namespace prefmarl::testing

// The out-of-tree example plugin, found through PREFMARL_PLUGIN_PATH, created and run by name.
#include <gtest/gtest.h>

#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "support/golden.hpp"

namespace prefmarl {
namespace {

TEST(OutOfTreePlugin, IsFoundThroughThePluginPathAndLabelsEpisodes) {
  Registry& registry = LoadedRegistry();
  ASSERT_TRUE(registry.Contains("evaluator", "survivor"));
  EXPECT_NE(registry.Find("evaluator", "survivor").source.find("survivor_build/plugins"), std::string::npos);
  auto survivor = registry.Create<Evaluator>("survivor");
  for (const auto& golden : testing::GoldenEpisodes()) {
    const EpisodeRecord& episode = golden.record;
    const LabelRecord labels = survivor->Evaluate(episode);
    for (int p = 0; p < episode.num_learning; ++p) {
      const bool alive = episode.alive[episode.StateIndex(episode.length, p)] != 0;
      EXPECT_EQ(labels.agents[p].verdict == Verdict::kGood, alive) << "episode " << episode.id << " pursuer " << p;
    }
  }
}

TEST(OutOfTreePlugin, ItsParametersAreValidated) {
  EXPECT_THROW(LoadedRegistry().Create<Evaluator>("survivor", YAML::Load("{min_engagements: -1}")), ConfigError);
}

}  // namespace
}  // namespace prefmarl

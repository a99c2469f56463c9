// The QuerySelector conformance suite (conformance.hpp) over every registered selector, and
// selectors that break one promise each, which fail the check that names it.
#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/testing/testing.hpp"

namespace prefmarl {
namespace {

class QuerySelectorConformance : public ::testing::TestWithParam<std::string> {};

TEST_P(QuerySelectorConformance, PassesTheSuite) {
  EXPECT_TRUE(testing::PassesConformance(QuerySelector::kInterfaceName, GetParam()));
}

INSTANTIATE_TEST_SUITE_P(AllQuerySelectors, QuerySelectorConformance,
                         ::testing::ValuesIn(testing::ComponentNames(QuerySelector::kInterfaceName)),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

TEST(QuerySelectorConformanceTest, TheFiveSelectorsAreRegistered) {
  const auto names = testing::ComponentNames(QuerySelector::kInterfaceName);
  for (const char* expected : {"uniform", "disagreement", "entropy", "pair_error", "kcenter"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
}

// The first `batch` queries in pool order, with one fault each (or none).
class WrongSelector final : public QuerySelector {
 public:
  enum class Fault { kNone, kLabelledEpisodes, kAskedPairs, kOneShort, kSeedIgnoredByCount, kLoose };
  explicit WrongSelector(Fault fault) : fault_(fault) {}

 protected:
  std::vector<Query> DoSelect(const SelectionInput& input, int batch, uint64_t seed) const override {
    std::vector<Query> queries;
    const std::size_t n = input.episodes.size(), wanted = static_cast<std::size_t>(batch);
    // kSeedIgnoredByCount: another batch on every call, as a selector drawing from a clock would.
    const std::size_t shift = fault_ == Fault::kSeedIgnoredByCount ? calls_++ % 2 * 2 : 0;
    if (input.level == FeedbackLevel::kTeam) {
      // Pairs (a, b), a < b, in pool order; the asked ones skipped unless that is the fault.
      for (std::size_t a = 0; a < n; ++a) {
        for (std::size_t b = a + 1; b < n && queries.size() < wanted; ++b) {
          const Query pair{input.episodes[a], input.episodes[b]};
          const bool asked = std::any_of(input.asked.begin(), input.asked.end(), [&](const Query& q) {
            return std::minmax(q.episode, q.other) == std::minmax(pair.episode, pair.other);
          });
          if (!asked || fault_ == Fault::kAskedPairs) queries.push_back(pair);
        }
      }
    } else {
      for (std::size_t a = 0; a < n && queries.size() < wanted; ++a) {
        const std::size_t e = (a + shift) % n;
        if (!input.labelled[e] || fault_ == Fault::kLabelledEpisodes) queries.push_back({input.episodes[e], -1});
      }
    }
    if (fault_ == Fault::kOneShort && !queries.empty()) queries.pop_back();
    return queries;
  }
  int DoMinimumMembers() const override { return fault_ == Fault::kLoose ? 0 : 1; }

 private:
  Fault fault_;
  mutable std::size_t calls_ = 0;
};

ComponentChecks CheckWrong(const std::string& name, WrongSelector::Fault fault) {
  Registry registry;
  ComponentInfo info;
  info.interface_name = QuerySelector::kInterfaceName;
  info.name = name;
  info.source = "<test>";
  info.factory = [fault](const Params&) { return std::make_unique<WrongSelector>(fault); };
  registry.Add(info);
  return CheckComponent(registry, registry.Find(QuerySelector::kInterfaceName, name));
}

TEST(QuerySelectorConformanceTest, WrongSelectorsFailTheCheckOfTheirFault) {
  using Fault = WrongSelector::Fault;
  EXPECT_TRUE(testing::FailsCheck(CheckWrong("labelled", Fault::kLabelledEpisodes), "agent_level_picks_unlabelled_episodes",
                                  "query selector 'labelled' proposed episode 100, which is labelled"));
  EXPECT_TRUE(testing::FailsCheck(CheckWrong("asked", Fault::kAskedPairs), "team_level_picks_unasked_pairs",
                                  "query selector 'asked' proposed the pair (100, 107), which was asked before"));
  const ComponentChecks short_batch = CheckWrong("one_short", Fault::kOneShort);
  EXPECT_TRUE(testing::FailsCheck(short_batch, "agent_level_picks_unlabelled_episodes",
                                  "returned 4 queries for a batch of 5 from a pool with 20 left; expected 5"));
  EXPECT_TRUE(testing::FailsCheck(short_batch, "batch_larger_than_the_pool", "returned 5 queries for a batch of 50"));
  EXPECT_TRUE(testing::FailsCheck(CheckWrong("unseeded", Fault::kSeedIgnoredByCount), "reproducible_from_the_seed",
                                  "agent level, 40 episodes, 3 members: seed 5 picked twice gave two batches"));
  EXPECT_TRUE(testing::FailsCheck(CheckWrong("loose", Fault::kLoose), "creates_with_defaults", "MinimumMembers() is 0"));
  // Without a fault the same selector passes every check: the faults above are what fail.
  EXPECT_TRUE(testing::AllChecksPass(CheckWrong("plain", Fault::kNone)));
}

}  // namespace
}  // namespace prefmarl

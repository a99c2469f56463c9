// The QuerySelector suite (conformance.hpp). Select() itself refuses what a plugin returns outside
// its contract (a labelled episode, an asked pair, a repeat, too few queries); these checks call
// it on pools built here and name the pool when it does.
#include <algorithm>
#include <limits>
#include <set>

#include "check_list.hpp"
#include "prefmarl/core/query_selector.hpp"

namespace prefmarl {

using conformance::Fail;
using conformance::Require;

namespace {

// `count` episodes with ids 100, 107, 114, ... (not positions), `members` members' rewards drawn
// from a fixed stream, every third episode labelled; at team level a few pairs asked.
SelectionInput Pool(FeedbackLevel level, int members, std::size_t count, int agents = 3) {
  SelectionInput input;
  input.level = level;
  input.members = members;
  input.agents = agents;
  for (std::size_t e = 0; e < count; ++e) {
    input.episodes.push_back(100 + 7 * static_cast<int64_t>(e));
    input.labelled.push_back(e % 3 == 0 ? 1 : 0);
  }
  Rng rng(0x5e1ec7);
  input.rewards.resize(static_cast<std::size_t>(members) * count * agents);
  for (float& r : input.rewards) r = static_cast<float>(2.0 * rng.Normal());
  if (level == FeedbackLevel::kTeam) {
    for (std::size_t e = 0; e + 1 < count && e < 6; e += 2) input.asked.push_back({input.episodes[e + 1], input.episodes[e]});
  }
  return input;
}

std::string Describe(const SelectionInput& input) {
  return std::string(ToString(input.level)) + " level, " + std::to_string(input.episodes.size()) + " episodes, " +
         std::to_string(input.members) + " members";
}

std::set<std::pair<int64_t, int64_t>> Unordered(const std::vector<Query>& queries) {
  std::set<std::pair<int64_t, int64_t>> pairs;
  for (const Query& q : queries) pairs.insert(std::minmax(q.episode, q.other));
  return pairs;
}

// Select() must refuse `input` with a one-line ConfigError; `what` names the fault.
void RequireRefused(const QuerySelector& selector, const SelectionInput& input, int batch, const std::string& what) {
  try {
    selector.Select(input, batch, 1);
  } catch (const ConfigError& e) {
    Require(std::string(e.what()).find('\n') == std::string::npos, what + ": the refusal is not one line: " + e.what());
    return;
  }
  Fail(what + " was accepted");
}

}  // namespace

std::vector<CheckResult> CheckQuerySelector(const Registry& registry, const std::string& name) {
  conformance::CheckList checks;
  std::shared_ptr<QuerySelector> selector;
  checks.Run("creates_with_defaults", [&] {
    selector = registry.Create<QuerySelector>(name);
    Require(selector->MinimumMembers() >= 1 && selector->MinimumMembers() <= 16,
            "MinimumMembers() is " + std::to_string(selector->MinimumMembers()) + "; expected 1 to 16");
  });
  if (!selector) return checks.Take();
  const int members = std::max(3, selector->MinimumMembers());

  checks.Run("agent_level_picks_unlabelled_episodes", [&] {
    const SelectionInput input = Pool(FeedbackLevel::kAgent, members, 30);
    const std::vector<Query> queries = selector->Select(input, 5, 11);
    Require(queries.size() == 5, Describe(input) + ": " + std::to_string(queries.size()) + " queries for a batch of 5");
  });

  checks.Run("team_level_picks_unasked_pairs", [&] {
    const SelectionInput input = Pool(FeedbackLevel::kTeam, members, 30);
    const std::vector<Query> queries = selector->Select(input, 8, 11);
    Require(Unordered(queries).size() == 8, Describe(input) + ": " + std::to_string(queries.size()) +
                                                " queries, " + std::to_string(Unordered(queries).size()) +
                                                " distinct pairs, for a batch of 8");
  });

  checks.Run("works_with_the_fewest_members", [&] {
    for (const FeedbackLevel level : {FeedbackLevel::kAgent, FeedbackLevel::kTeam}) {
      selector->Select(Pool(level, selector->MinimumMembers(), 20), 4, 3);
    }
  });

  checks.Run("reproducible_from_the_seed", [&] {
    for (const FeedbackLevel level : {FeedbackLevel::kAgent, FeedbackLevel::kTeam}) {
      const SelectionInput input = Pool(level, members, 40);
      const std::vector<Query> first = selector->Select(input, 6, 5);
      Require(selector->Select(input, 6, 5) == first, Describe(input) + ": seed 5 picked twice gave two batches");
      Require(registry.Create<QuerySelector>(name)->Select(input, 6, 5) == first,
              Describe(input) + ": a second selector object picks otherwise from seed 5");
    }
  });

  checks.Run("batch_larger_than_the_pool", [&] {
    SelectionInput input = Pool(FeedbackLevel::kAgent, members, 9);  // 6 unlabelled
    const std::vector<Query> episodes = selector->Select(input, 50, 2);
    Require(episodes.size() == 6, Describe(input) + ": " + std::to_string(episodes.size()) + " queries of 6 unlabelled episodes");
    input = Pool(FeedbackLevel::kTeam, members, 5);  // 10 pairs, 2 asked
    const std::vector<Query> pairs = selector->Select(input, 50, 2);
    Require(Unordered(pairs).size() == 8, Describe(input) + ": " + std::to_string(Unordered(pairs).size()) +
                                              " distinct pairs of the 8 not asked");
    input.labelled.assign(input.labelled.size(), 1);
    input.level = FeedbackLevel::kAgent;
    input.asked.clear();
    Require(selector->Select(input, 3, 2).empty(), Describe(input) + " all labelled: queries proposed");
    input = Pool(FeedbackLevel::kTeam, members, 3);
    input.asked = {{input.episodes[0], input.episodes[1]}, {input.episodes[2], input.episodes[1]},
                   {input.episodes[0], input.episodes[2]}};
    Require(selector->Select(input, 3, 2).empty(), Describe(input) + " every pair asked: queries proposed");
  });

  checks.Run("refuses_bad_input", [&] {
    const SelectionInput good = Pool(FeedbackLevel::kTeam, members, 12);
    SelectionInput bad = good;
    bad.rewards.pop_back();
    RequireRefused(*selector, bad, 2, "rewards one value short");
    bad = good;
    bad.labelled.pop_back();
    RequireRefused(*selector, bad, 2, "labelled one entry short");
    bad = good;
    bad.members = std::max(0, selector->MinimumMembers() - 1);
    bad.rewards.resize(static_cast<std::size_t>(bad.members) * bad.episodes.size() * bad.agents);
    RequireRefused(*selector, bad, 2, std::to_string(bad.members) + " members");
    bad = good;
    bad.asked.push_back({good.episodes[0], 99});
    RequireRefused(*selector, bad, 2, "an asked pair naming an episode outside the pool");
    bad = good;
    bad.episodes[1] = bad.episodes[0];
    RequireRefused(*selector, bad, 2, "an episode id twice in the pool");
    bad = good;
    bad.rewards[5] = std::numeric_limits<float>::quiet_NaN();
    RequireRefused(*selector, bad, 2, "a NaN reward");
    RequireRefused(*selector, good, 0, "a batch of 0");
  });

  checks.Run("refuses_unknown_parameters", [&] { conformance::RequireUnknownParameterRefused<QuerySelector>(registry, name); });
  return checks.Take();
}

}  // namespace prefmarl

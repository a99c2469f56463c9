// QuerySelector's checked entry point and the pool helpers selector plugins share
// (query_selector.hpp).
#include "prefmarl/core/query_selector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

using Positions = std::unordered_map<int64_t, std::size_t>;

Positions EpisodePositions(const SelectionInput& input) {
  Positions positions;
  positions.reserve(input.episodes.size());
  for (std::size_t e = 0; e < input.episodes.size(); ++e) positions.emplace(input.episodes[e], e);
  return positions;
}

// One key per unordered pair of positions.
uint64_t PairKey(std::size_t a, std::size_t b, std::size_t n) {
  if (a > b) std::swap(a, b);
  return static_cast<uint64_t>(a) * n + b;
}

// The distinct asked pairs; every asked episode must be in `positions`.
std::unordered_set<uint64_t> AskedKeys(const SelectionInput& input, const Positions& positions) {
  std::unordered_set<uint64_t> keys;
  keys.reserve(input.asked.size());
  const std::size_t n = input.episodes.size();
  for (const Query& q : input.asked) keys.insert(PairKey(positions.at(q.episode), positions.at(q.other), n));
  return keys;
}

uint64_t AllPairs(std::size_t n) { return n < 2 ? 0 : static_cast<uint64_t>(n) * (n - 1) / 2; }

uint64_t Remaining(const SelectionInput& input, std::size_t asked_pairs) {
  if (input.level == FeedbackLevel::kTeam) return AllPairs(input.episodes.size()) - asked_pairs;
  return static_cast<uint64_t>(std::count(input.labelled.begin(), input.labelled.end(), uint8_t{0}));
}

// Uniform in [0, n), n > 0, also past 32 bits.
std::size_t Draw(Rng& rng, std::size_t n) {
  return n <= std::numeric_limits<uint32_t>::max() ? rng.Below(static_cast<uint32_t>(n)) : rng.Next() % n;
}

}  // namespace

uint64_t RemainingQueries(const SelectionInput& input) {
  const std::size_t asked = input.level == FeedbackLevel::kTeam ? AskedKeys(input, EpisodePositions(input)).size() : 0;
  return Remaining(input, asked);
}

std::vector<EpisodePair> DrawUnaskedPairs(const SelectionInput& input, std::size_t count, Rng& rng) {
  const std::size_t n = input.episodes.size();
  const std::unordered_set<uint64_t> asked = AskedKeys(input, EpisodePositions(input));
  const uint64_t available = AllPairs(n) - asked.size();
  const std::size_t want = static_cast<std::size_t>(std::min<uint64_t>(count, available));
  std::vector<EpisodePair> pairs;
  if (want == 0) return pairs;
  if (2 * static_cast<uint64_t>(want) <= available) {
    // At least half the pairs are free, so rejection needs fewer than two draws per pair.
    std::unordered_set<uint64_t> taken;
    taken.reserve(2 * want);
    pairs.reserve(want);
    while (pairs.size() < want) {
      const std::size_t a = Draw(rng, n);
      std::size_t b = Draw(rng, n - 1);
      if (b >= a) ++b;
      const uint64_t key = PairKey(a, b, n);
      if (asked.count(key) || !taken.insert(key).second) continue;
      pairs.push_back({a, b});
    }
    return pairs;
  }
  // Fewer than 2 * want pairs are free: list them all (at most 2 * want + asked) and draw from them.
  pairs.reserve(static_cast<std::size_t>(available));
  for (std::size_t a = 0; a + 1 < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      if (!asked.count(PairKey(a, b, n))) pairs.push_back({a, b});
    }
  }
  for (std::size_t k = 0; k < want; ++k) {
    std::swap(pairs[k], pairs[k + Draw(rng, pairs.size() - k)]);
    if (rng.Below(2)) std::swap(pairs[k].first, pairs[k].second);
  }
  pairs.resize(want);
  return pairs;
}

std::vector<Query> QuerySelector::Select(const SelectionInput& input, int batch, uint64_t seed) const {
  const std::string context = "query selector '" + ComponentName() + "'";
  const auto refuse = [&](const std::string& what) { throw ConfigError(context + ": " + what); };
  const std::size_t n = input.episodes.size();
  if (batch < 1) refuse("batch " + std::to_string(batch) + " is below 1");
  if (input.members < 1) refuse("members " + std::to_string(input.members) + " is below 1");
  if (input.members < MinimumMembers()) {
    refuse("needs an ensemble of at least " + std::to_string(MinimumMembers()) +
           " members (it measures their disagreement); it was given " + std::to_string(input.members));
  }
  if (input.agents < 1) refuse("agents " + std::to_string(input.agents) + " is below 1");
  if (n > static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
    refuse("a pool of " + std::to_string(n) + " episodes is more than 2^31 - 1");
  }
  if (input.labelled.size() != n) {
    refuse("labelled has " + std::to_string(input.labelled.size()) + " entries for " + std::to_string(n) + " episodes");
  }
  const std::size_t expected = static_cast<std::size_t>(input.members) * n * static_cast<std::size_t>(input.agents);
  if (input.rewards.size() != expected) {
    refuse("rewards has " + std::to_string(input.rewards.size()) + " values; " + std::to_string(input.members) +
           " members x " + std::to_string(n) + " episodes x " + std::to_string(input.agents) + " agents need " +
           std::to_string(expected));
  }
  for (std::size_t r = 0; r < expected; ++r) {
    if (std::isfinite(input.rewards[r])) continue;
    const std::size_t agent = r % input.agents, episode = r / input.agents % n, member = r / input.agents / n;
    refuse("member " + std::to_string(member) + "'s reward of agent " + std::to_string(agent) + " of episode " +
           std::to_string(input.episodes[episode]) + " is not finite (" + std::to_string(input.rewards[r]) + ")");
  }
  const Positions positions = EpisodePositions(input);
  if (positions.size() != n) {
    Positions seen;
    for (const int64_t id : input.episodes) {
      if (!seen.emplace(id, 0).second) refuse("episode " + std::to_string(id) + " is in the pool twice");
    }
  }
  if (input.level == FeedbackLevel::kAgent && !input.asked.empty()) {
    refuse("asked must be empty at agent level, where labelled says which episodes were asked (it holds " +
           std::to_string(input.asked.size()) + ")");
  }
  const auto pair_text = [](const Query& q) {
    return "(" + std::to_string(q.episode) + ", " + std::to_string(q.other) + ")";
  };
  for (const Query& q : input.asked) {
    for (const int64_t id : {q.episode, q.other}) {
      if (!positions.count(id)) refuse("asked pair " + pair_text(q) + " names episode " + std::to_string(id) + ", which is not in the pool");
    }
    if (q.episode == q.other) refuse("asked pair " + pair_text(q) + " is one episode twice");
  }

  const std::unordered_set<uint64_t> asked = AskedKeys(input, positions);
  std::vector<Query> queries = DoSelect(input, batch, seed);

  const auto broken = [&](const std::string& what) { throw Error(context + " " + what); };
  const uint64_t owed = std::min<uint64_t>(static_cast<uint64_t>(batch), Remaining(input, asked.size()));
  if (queries.size() != owed) {
    broken("returned " + std::to_string(queries.size()) + " queries for a batch of " + std::to_string(batch) +
           " from a pool with " + std::to_string(Remaining(input, asked.size())) + " left; expected " + std::to_string(owed));
  }
  std::unordered_set<uint64_t> proposed;
  for (const Query& q : queries) {
    const auto episode = positions.find(q.episode);
    if (episode == positions.end()) broken("proposed episode " + std::to_string(q.episode) + ", which is not in the pool");
    if (input.level == FeedbackLevel::kAgent) {
      if (q.other != -1) broken("proposed the pair " + pair_text(q) + " at agent level, where a query is one episode");
      if (input.labelled[episode->second]) broken("proposed episode " + std::to_string(q.episode) + ", which is labelled");
      if (!proposed.insert(episode->second).second) broken("proposed episode " + std::to_string(q.episode) + " twice");
      continue;
    }
    const auto other = positions.find(q.other);
    if (other == positions.end() || q.other == q.episode) {
      broken("proposed the pair " + pair_text(q) + ", which is not two episodes of the pool");
    }
    const uint64_t key = PairKey(episode->second, other->second, n);
    if (asked.count(key)) broken("proposed the pair " + pair_text(q) + ", which was asked before");
    if (!proposed.insert(key).second) broken("proposed the pair " + pair_text(q) + " twice");
  }
  return queries;
}

}  // namespace prefmarl

#include "prefmarl/core/feedback.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <set>
#include <unordered_map>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/random.hpp"

namespace prefmarl {
namespace {

void CheckNoiseLevel(double p) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw ConfigError("label noise level " + std::to_string(p) + " is outside [0, 1]; give a fraction, e.g. 0.05 for 5 %");
  }
}

// Chooses k distinct indices of [0, n) uniformly (partial Fisher-Yates), in draw order.
std::vector<std::size_t> ChooseDistinct(std::size_t n, std::size_t k, uint64_t seed) {
  std::vector<std::size_t> indices(n);
  std::iota(indices.begin(), indices.end(), std::size_t{0});
  Rng rng(seed);
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t j = i + rng.Below(static_cast<uint32_t>(n - i));
    std::swap(indices[i], indices[j]);
  }
  indices.resize(k);
  return indices;
}

}  // namespace

std::vector<PreferencePair> AgentLevelPairs(std::span<const LabelRecord> records) {
  std::vector<PreferencePair> pairs;
  for (const auto& record : records) {
    const int n = static_cast<int>(record.agents.size());
    for (int better = 0; better < n; ++better) {
      if (record.agents[better].verdict != Verdict::kGood) continue;
      for (int worse = 0; worse < n; ++worse) {
        if (record.agents[worse].verdict == Verdict::kPoor) pairs.push_back(PreferencePair::Agents(record.episode, better, worse));
      }
    }
  }
  return pairs;
}

std::vector<PreferencePair> CrossEpisodePairs(std::span<const PreferencePair> within) {
  using Agent = std::pair<int64_t, int32_t>;  // (episode, agent)
  std::vector<Agent> good, poor;
  std::set<Agent> seen_good, seen_poor;
  for (const PreferencePair& p : within) {
    if (p.level != FeedbackLevel::kAgent || p.better_episode != p.worse_episode) {
      throw ConfigError("cross-episode pairs: they are formed from agent-level pairs within one episode");
    }
    if (seen_good.insert({p.better_episode, p.better_agent}).second) good.push_back({p.better_episode, p.better_agent});
    if (seen_poor.insert({p.worse_episode, p.worse_agent}).second) poor.push_back({p.worse_episode, p.worse_agent});
  }
  std::vector<PreferencePair> pairs;
  for (const auto& [good_episode, good_agent] : good) {
    for (const auto& [poor_episode, poor_agent] : poor) {
      if (good_episode != poor_episode) {
        pairs.push_back({FeedbackLevel::kAgent, good_episode, poor_episode, good_agent, poor_agent});
      }
    }
  }
  return pairs;
}

std::vector<PreferencePair> TeamLevelPairs(std::span<const LabelRecord> records, std::size_t count, uint64_t seed) {
  const std::size_t n = records.size();
  std::unordered_map<int64_t, std::size_t> seen_ids;
  for (std::size_t i = 0; i < n; ++i) {
    const auto [it, added] = seen_ids.emplace(records[i].episode, i);
    if (!added) {
      throw ConfigError("team-level pairs: episode " + std::to_string(records[i].episode) +
                        " appears twice in the pool (records " + std::to_string(it->second) + " and " +
                        std::to_string(i) + "); give one label record per episode");
    }
  }
  std::vector<int> good(n), agents(n);
  for (std::size_t i = 0; i < n; ++i) {
    good[i] = records[i].GoodCount();
    agents[i] = static_cast<int>(records[i].agents.size());
  }
  // Shares compared exactly (good_a / n_a vs good_b / n_b by cross-multiplication).
  auto compare = [&](std::size_t a, std::size_t b) {
    const int64_t lhs = static_cast<int64_t>(good[a]) * agents[b];
    const int64_t rhs = static_cast<int64_t>(good[b]) * agents[a];
    return (lhs > rhs) - (lhs < rhs);
  };
  // Untied pairs = all pairs minus the pairs within each group of equal share.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return compare(a, b) < 0; });
  std::size_t untied = n * (n - (n > 0)) / 2;
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin + 1;
    while (end < n && compare(order[begin], order[end]) == 0) ++end;
    const std::size_t size = end - begin;
    untied -= size * (size - 1) / 2;
    begin = end;
  }
  if (count > untied) {
    throw ConfigError("team-level pairs: asked for " + std::to_string(count) + " pairs, but the " +
                      std::to_string(n) + " episodes give only " + std::to_string(untied) +
                      " pairs with unequal team shares; label more episodes");
  }

  std::vector<PreferencePair> pairs;
  pairs.reserve(count);
  Rng rng(seed);
  auto add = [&](std::size_t a, std::size_t b) {
    if (compare(a, b) < 0) std::swap(a, b);
    pairs.push_back(PreferencePair::Teams(records[a].episode, records[b].episode));
  };
  if (2 * count > untied) {
    // Dense request: enumerate the untied pairs and take a uniform subset.
    std::vector<std::pair<std::size_t, std::size_t>> all;
    all.reserve(untied);
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n; ++b) {
        if (compare(a, b) != 0) all.emplace_back(a, b);
      }
    }
    for (const std::size_t k : ChooseDistinct(all.size(), count, rng.Next())) add(all[k].first, all[k].second);
    return pairs;
  }
  // Sparse request: rejection sampling, at least half of the draws are accepted.
  std::unordered_set<uint64_t> taken;
  while (pairs.size() < count) {
    std::size_t a = rng.Below(static_cast<uint32_t>(n));
    std::size_t b = rng.Below(static_cast<uint32_t>(n));
    if (a == b || compare(a, b) == 0) continue;
    if (a > b) std::swap(a, b);
    if (!taken.insert(static_cast<uint64_t>(a) * n + b).second) continue;
    add(a, b);
  }
  return pairs;
}

EpisodeSplit SplitByEpisode(std::span<const int64_t> episode_ids, double train_fraction, uint64_t seed) {
  if (!(train_fraction >= 0.0 && train_fraction <= 1.0)) {
    throw ConfigError("train fraction " + std::to_string(train_fraction) + " is outside [0, 1]");
  }
  std::vector<int64_t> ids(episode_ids.begin(), episode_ids.end());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  const std::size_t num_train = static_cast<std::size_t>(std::llround(train_fraction * static_cast<double>(ids.size())));
  EpisodeSplit split;
  for (const std::size_t k : ChooseDistinct(ids.size(), ids.size(), seed)) {
    (split.train.size() < num_train ? split.train : split.eval).push_back(ids[k]);
  }
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.eval.begin(), split.eval.end());
  split.train_set.insert(split.train.begin(), split.train.end());
  return split;
}

EpisodeSplit SplitByEpisodeGroup(std::span<const PreferencePair> pairs, std::span<const int64_t> episode_ids,
                                 double train_fraction, uint64_t seed) {
  // Union-find over the episodes; a group is named by its smallest id.
  std::unordered_map<int64_t, int64_t> parent;
  for (const int64_t id : episode_ids) parent.emplace(id, id);
  const auto root = [&](int64_t id) {
    while (parent.at(id) != id) id = parent[id] = parent.at(parent.at(id));
    return id;
  };
  for (const PreferencePair& pair : pairs) {
    if (!parent.count(pair.better_episode) || !parent.count(pair.worse_episode)) continue;
    const int64_t a = root(pair.better_episode), b = root(pair.worse_episode);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<int64_t> groups;
  for (const auto& [id, up] : parent) {
    if (id == up) groups.push_back(id);
  }
  const EpisodeSplit by_group = SplitByEpisode(groups, train_fraction, seed);
  EpisodeSplit split;
  for (const auto& [id, up] : parent) (by_group.IsTrain(root(id)) ? split.train : split.eval).push_back(id);
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.eval.begin(), split.eval.end());
  split.train_set.insert(split.train.begin(), split.train.end());
  return split;
}

std::size_t NoiseFlipCount(double p, std::size_t n) {
  CheckNoiseLevel(p);
  return static_cast<std::size_t>(std::llround(p * static_cast<double>(n)));
}

std::size_t FlipAgentLabels(std::vector<LabelRecord>& records, const EpisodeSplit& split, double p, uint64_t seed) {
  std::vector<std::pair<std::size_t, std::size_t>> candidates;  // (record, agent) of the training split
  for (std::size_t r = 0; r < records.size(); ++r) {
    if (!split.IsTrain(records[r].episode)) continue;
    for (std::size_t a = 0; a < records[r].agents.size(); ++a) candidates.emplace_back(r, a);
  }
  const std::size_t k = NoiseFlipCount(p, candidates.size());
  for (const std::size_t index : ChooseDistinct(candidates.size(), k, seed)) {
    AgentLabel& label = records[candidates[index].first].agents[candidates[index].second];
    label.verdict = label.verdict == Verdict::kGood ? Verdict::kPoor : Verdict::kGood;
    Evidence flip;
    flip.kind = "noise_flip";
    label.evidence.push_back(flip);
  }
  return k;
}

std::size_t FlipTeamPairs(std::vector<PreferencePair>& pairs, double p, uint64_t seed) {
  const std::size_t k = NoiseFlipCount(p, pairs.size());
  for (const std::size_t index : ChooseDistinct(pairs.size(), k, seed)) {
    PreferencePair& pair = pairs[index];
    if (pair.level != FeedbackLevel::kTeam) throw ConfigError("team-level noise: pair " + std::to_string(index) + " is an agent-level pair");
    std::swap(pair.better_episode, pair.worse_episode);
  }
  return k;
}

double PreferenceSatisfaction(std::span<const LabelRecord> records) {
  if (records.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& record : records) sum += record.TeamShare();
  return sum / static_cast<double>(records.size());
}

SatisfactionStats SummarizeSatisfaction(std::span<const LabelRecord> records) {
  SatisfactionStats stats;
  stats.episodes = records.size();
  stats.satisfaction = PreferenceSatisfaction(records);
  double squares = 0.0;
  for (const auto& record : records) {
    const std::size_t good = static_cast<std::size_t>(record.GoodCount());
    const std::size_t total = record.agents.size();
    stats.agents += total;
    stats.good_agents += good;
    stats.agent_pairs += good * (total - good);
    if (good == 0 || good == total) ++stats.no_pair_episodes;
    const double deviation = record.TeamShare() - stats.satisfaction;
    squares += deviation * deviation;
  }
  if (stats.episodes < 2) {
    stats.ci_low = stats.ci_high = std::nan("");
    return stats;
  }
  const double half_width =
      1.96 * std::sqrt(squares / static_cast<double>(stats.episodes - 1)) / std::sqrt(static_cast<double>(stats.episodes));
  stats.ci_low = std::max(0.0, stats.satisfaction - half_width);
  stats.ci_high = std::min(1.0, stats.satisfaction + half_width);
  return stats;
}

std::string SatisfactionStats::IntervalText() const {
  char text[64];
  if (std::isfinite(ci_low) && std::isfinite(ci_high)) {
    std::snprintf(text, sizeof(text), "[%.1f, %.1f]", 100.0 * ci_low, 100.0 * ci_high);
  } else {
    std::snprintf(text, sizeof(text), "(no interval from %zu episode%s)", episodes, episodes == 1 ? "" : "s");
  }
  return text;
}

std::string SatisfactionStats::BriefReport() const {
  char text[256];
  std::snprintf(text, sizeof(text),
                "satisfaction %.1f %% %s over %zu episodes (%zu agents); %zu agent pairs; "
                "%.1f %% of episodes give no pairs",
                100.0 * satisfaction, IntervalText().c_str(), episodes, agents, agent_pairs, 100.0 * NoPairShare());
  return text;
}

nlohmann::ordered_json SatisfactionStats::ToJson() const {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(); };
  nlohmann::ordered_json out;
  out["episodes"] = episodes;
  out["agents"] = agents;
  out["good_agents"] = good_agents;
  out["satisfaction"] = satisfaction;
  out["ci95"] = {number(ci_low), number(ci_high)};
  out["agent_pairs"] = agent_pairs;
  out["no_pair_share"] = NoPairShare();
  return out;
}

}  // namespace prefmarl

// The Bradley-Terry optimum over free per-item scores, for the fit-reward report.
#include <chrono>
#include <map>

#include "prefmarl/core/bradley_terry.hpp"
#include "prefmarl/reward/reward_training.hpp"

namespace prefmarl {
namespace {

// Strongly connected components of a directed graph (Tarjan, iterative): component id per node.
std::vector<int32_t> StrongComponents(int32_t n, const std::vector<std::vector<int32_t>>& out) {
  std::vector<int32_t> index(n, -1), low(n, 0), component(n, -1), stack;
  std::vector<uint8_t> on_stack(n, 0);
  std::vector<std::pair<int32_t, std::size_t>> frames;  // (node, next edge)
  int32_t next_index = 0, next_component = 0;
  for (int32_t root = 0; root < n; ++root) {
    if (index[root] >= 0) continue;
    frames.emplace_back(root, 0);
    while (!frames.empty()) {
      auto& [v, edge] = frames.back();
      if (edge == 0 && index[v] < 0) {
        index[v] = low[v] = next_index++;
        stack.push_back(v);
        on_stack[v] = 1;
      }
      if (edge < out[v].size()) {
        const int32_t w = out[v][edge++];
        if (index[w] < 0) {
          frames.emplace_back(w, 0);
        } else if (on_stack[w]) {
          low[v] = std::min(low[v], index[w]);
        }
        continue;
      }
      if (low[v] == index[v]) {
        int32_t w;
        do {
          w = stack.back();
          stack.pop_back();
          on_stack[w] = 0;
          component[w] = next_component;
        } while (w != v);
        ++next_component;
      }
      const int32_t done = v;
      frames.pop_back();
      if (!frames.empty()) low[frames.back().first] = std::min(low[frames.back().first], low[done]);
    }
  }
  return component;
}

}  // namespace

PairOptimum BradleyTerryOptimum(std::span<const PreferencePair> pairs) {
  const auto start = std::chrono::steady_clock::now();
  PairOptimum result;
  result.pairs = pairs.size();
  std::map<std::pair<int64_t, int32_t>, int32_t> item_of;
  auto item = [&](int64_t episode, int32_t agent) {
    return item_of.emplace(std::make_pair(episode, agent), static_cast<int32_t>(item_of.size())).first->second;
  };
  std::vector<BtComparison> comparisons;
  for (const PreferencePair& p : pairs) {
    comparisons.push_back({item(p.better_episode, p.better_agent), item(p.worse_episode, p.worse_agent), 1.0});
  }
  const int32_t n = static_cast<int32_t>(item_of.size());
  std::vector<std::vector<int32_t>> out(n);
  for (const auto& c : comparisons) out[c.winner].push_back(c.loser);
  const std::vector<int32_t> component = StrongComponents(n, out);
  // Each group with a cycle is fitted on its own; its items renumbered from 0.
  std::map<int32_t, std::vector<BtComparison>> inside;
  for (const auto& c : comparisons) {
    if (component[c.winner] == component[c.loser]) inside[component[c.winner]].push_back(c);
  }
  double total = 0.0;
  for (auto& [group, list] : inside) {
    std::map<int32_t, int32_t> local;
    for (auto& c : list) {
      c.winner = local.emplace(c.winner, static_cast<int32_t>(local.size())).first->second;
      c.loser = local.emplace(c.loser, static_cast<int32_t>(local.size())).first->second;
    }
    BtFitOptions options;
    options.compute_standard_errors = false;
    total -= FitBradleyTerry(static_cast<int32_t>(local.size()), list, options).log_likelihood;
    result.pairs_in_cycles += list.size();
    ++result.groups;
  }
  result.mean_nll = pairs.empty() ? 0.0 : total / static_cast<double>(pairs.size());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace prefmarl

// Hand-built episode records for evaluator tests and the evaluator conformance suite
// (conformance.hpp), of any environment's declaration: every agent alive and standing still at a
// spot of its own, every state field 0 and every pair flag clear, unless a test moves, kills,
// flags or sets it. Agents 0..L-1 are the learning agents, L..L+O-1 the others; state t is the
// state after step t (state 0 = the reset state), as in episode.hpp. A game's own builder adds its
// words on top (the USV game's: usv_domain/episode_builder.hpp).
//
//   EnvironmentSpec declaration;
//   declaration.event_kinds = {"collision"};
//   const EpisodeRecord episode = testing::EpisodeBuilder(2, 1, 10, declaration)
//                                     .Track(0, {{0, 0}, {10, 0}}).Event("collision", 1, 4).Kill(1, 4).Record();
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/error.hpp"

namespace prefmarl::testing {

class EpisodeBuilder {
 public:
  // Learning agent i stands at (-400 + 200 i, -500), other agent j at (-400 + 200 j, 1500). The
  // record carries the declaration's state fields, pair flags and event kinds (the rest of
  // `declaration` is not read).
  EpisodeBuilder(int learning, int others, int length, const EnvironmentSpec& declaration = {}) {
    record_.num_learning = learning;
    record_.num_agents = learning + others;
    record_.environment = "hand_built";
    record_.event_kinds = declaration.event_kinds;
    record_.state_fields = declaration.state_fields;
    record_.pair_flags = declaration.pair_flags;
    record_.Allocate(length, /*with_observations=*/false);
    for (int a = 0; a < record_.num_agents; ++a) {
      const bool is_learning = a < learning;
      const int k = is_learning ? a : a - learning;
      for (int t = 0; t <= length; ++t) {
        const std::size_t i = record_.StateIndex(t, a);
        record_.x[i] = static_cast<float>(-400.0 + 200.0 * k);
        record_.y[i] = is_learning ? -500.0f : 1500.0f;
        record_.alive[i] = 1;
      }
    }
  }

  // Puts `agent` at (x, y) in state t and every later state.
  EpisodeBuilder& Place(int agent, int t, double x, double y) {
    for (int s = t; s <= record_.length; ++s) {
      record_.x[record_.StateIndex(s, agent)] = static_cast<float>(x);
      record_.y[record_.StateIndex(s, agent)] = static_cast<float>(y);
    }
    return *this;
  }
  // Puts `agent` at track[k] in state k, and at the track's last point after it ends.
  EpisodeBuilder& Track(int agent, const std::vector<std::pair<double, double>>& track) {
    for (std::size_t k = 0; k < track.size() && static_cast<int>(k) <= record_.length; ++k) {
      Place(agent, static_cast<int>(k), track[k].first, track[k].second);
    }
    return *this;
  }
  // Sets state field `field` of `agent` to `value` in state t and every later state.
  EpisodeBuilder& Set(std::string_view field, int agent, int t, double value) {
    std::vector<float>& values = record_.field_values[Position(record_.FieldIndex(field), "state field", field)];
    for (int s = t; s <= record_.length; ++s) values[record_.StateIndex(s, agent)] = static_cast<float>(value);
    return *this;
  }
  // Sets state field `field` of every agent in every state.
  EpisodeBuilder& Fill(std::string_view field, double value) {
    std::vector<float>& values = record_.field_values[Position(record_.FieldIndex(field), "state field", field)];
    std::fill(values.begin(), values.end(), static_cast<float>(value));
    return *this;
  }
  // Not alive from state t on (it died on step t).
  EpisodeBuilder& Kill(int agent, int t) {
    for (int s = t; s <= record_.length; ++s) record_.alive[record_.StateIndex(s, agent)] = 0;
    return *this;
  }
  // Pair flag `flag` of learning agent `learning` and other agent `other` (0-based among the
  // others) on step t (1..length).
  EpisodeBuilder& Flag(std::string_view flag, int t, int learning, int other) {
    const std::size_t at = (static_cast<std::size_t>(t - 1) * record_.num_learning + learning) * record_.NumOthers() + other;
    record_.flag_values[Position(record_.PairFlagIndex(flag), "pair flag", flag)][at] = 1;
    return *this;
  }
  // An event of kind `kind` to `agent` on step t, with the agents involved and those that ever
  // damaged it (global indices; Event in episode.hpp). The agent stays alive unless Kill() says otherwise.
  EpisodeBuilder& Event(std::string_view kind, int agent, int t, const std::vector<int32_t>& involved = {},
                        const std::vector<int32_t>& damaged_by = {}) {
    record_.events.push_back({Position(record_.EventKind(kind), "event kind", kind), t, agent, involved, damaged_by});
    return *this;
  }
  EpisodeBuilder& Id(int64_t id) {
    record_.id = id;
    return *this;
  }
  const EpisodeRecord& Record() const { return record_; }

 private:
  // A declared name's position; a test that names an undeclared one is wrong, and says so.
  static int Position(int index, const char* what, std::string_view name) {
    if (index < 0) throw ConfigError("EpisodeBuilder: " + std::string(what) + " '" + std::string(name) + "' is not declared");
    return index;
  }
  EpisodeRecord record_;
};

}  // namespace prefmarl::testing

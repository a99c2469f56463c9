// The Teacher suite (conformance.hpp).
#include <algorithm>
#include <map>
#include <utility>

#include "check_list.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/teacher.hpp"

namespace prefmarl {

using conformance::Fail;
using conformance::Require;

namespace {

constexpr uint64_t kQuerySeeds[] = {1, 2, 0x5eedULL};

std::string PairName(const EpisodeRecord& a, const EpisodeRecord& b) {
  return "episodes " + std::to_string(a.id) + " and " + std::to_string(b.id);
}

// An answer as one line, for comparing answers: the JSON of the record and the kind.
std::string AgentText(const AgentAnswer& answer) {
  return (answer.answered ? "answered " : "skipped ") + ToJsonLine(answer.record);
}
std::string TeamText(const TeamAnswer& answer) {
  return std::string(ToString(answer.kind)) + " " + ToJsonLine(answer.record);
}

// The team-level queries asked, as (first, second) indices: each episode with the next one and
// with the one half the list on (pairs of all the episodes would cost the square of their number).
std::vector<std::pair<std::size_t, std::size_t>> QueryPairs(std::size_t n) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < n; ++i) {
    for (const std::size_t step : {std::size_t{1}, n / 2}) {
      const std::size_t j = (i + step) % n;
      if (j != i && std::find(pairs.begin(), pairs.end(), std::make_pair(i, j)) == pairs.end()) pairs.emplace_back(i, j);
    }
  }
  return pairs;
}

}  // namespace

std::vector<CheckResult> CheckTeacher(const Registry& registry, const std::string& name,
                                      std::span<const EpisodeRecord> given) {
  // Answers depend on the ids, which must then be those of one dataset: distinct.
  std::vector<EpisodeRecord> episodes(given.begin(), given.end());
  for (std::size_t k = 0; k < episodes.size(); ++k) episodes[k].id = static_cast<int64_t>(k);
  conformance::CheckList checks;
  std::vector<std::shared_ptr<const Evaluator>> evaluators;
  checks.Run("evaluator_available", [&] {
    for (const ComponentInfo* info : registry.List(Evaluator::kInterfaceName)) {
      evaluators.push_back(registry.Create<Evaluator>(info->name));
    }
    Require(!evaluators.empty(), "a teacher answers from an evaluator's verdicts, and none is registered "
                                 "(put one on PREFMARL_PLUGIN_PATH)");
  });
  if (evaluators.empty()) return checks.Take();
  // A teacher may refuse evaluators it cannot answer from (Teacher::Refusal): it is checked on
  // those it accepts, and attaching a refused one must fail with its reason.
  checks.Run("accepts_an_evaluator", [&] {
    const auto probe = registry.Create<Teacher>(name);
    std::vector<std::shared_ptr<const Evaluator>> accepted;
    for (const auto& evaluator : evaluators) {
      const std::string refusal = probe->Refusal(*evaluator);
      if (refusal.empty()) {
        accepted.push_back(evaluator);
        continue;
      }
      try {
        registry.Create<Teacher>(name)->Attach(evaluator);
      } catch (const ConfigError& e) {
        Require(std::string(e.what()).find(refusal) != std::string::npos,
                "attaching evaluator '" + evaluator->ComponentName() + "' failed with '" + e.what() +
                    "', not with its refusal '" + refusal + "'");
        continue;
      }
      Fail("refuses evaluator '" + evaluator->ComponentName() + "' (" + refusal + ") but attaching it succeeds");
    }
    evaluators = std::move(accepted);
    Require(!evaluators.empty(), "refuses every registered evaluator");
  });
  if (evaluators.empty()) return checks.Take();
  // One teacher object per evaluator, and a second set made afresh to compare against.
  const auto make = [&] {
    std::vector<std::shared_ptr<Teacher>> teachers;
    for (const auto& evaluator : evaluators) {
      teachers.push_back(registry.Create<Teacher>(name));
      teachers.back()->Attach(evaluator);
    }
    return teachers;
  };
  std::vector<std::shared_ptr<Teacher>> teachers, fresh;
  checks.Run("creates_with_defaults", [&] {
    teachers = make();
    fresh = make();
  });
  if (teachers.empty()) return checks.Take();
  const auto pairs = QueryPairs(episodes.size());
  // Every query of every teacher, by the query, asked in order or in reverse order: each
  // episode, then the pairs.
  const auto ask_all = [&](const std::vector<std::shared_ptr<Teacher>>& asked, bool reversed) {
    std::map<std::string, std::string> answers;
    for (std::size_t t = 0; t < asked.size(); ++t) {
      for (const uint64_t seed : kQuerySeeds) {
        const std::string prefix = "evaluator '" + evaluators[t]->ComponentName() + "', seed " + std::to_string(seed) + ", ";
        for (std::size_t k = 0; k < episodes.size(); ++k) {
          const EpisodeRecord& episode = episodes[reversed ? episodes.size() - 1 - k : k];
          answers[prefix + "episode " + std::to_string(episode.id)] = AgentText(asked[t]->LabelEpisode(episode, seed));
        }
        for (std::size_t k = 0; k < pairs.size(); ++k) {
          const auto [i, j] = pairs[reversed ? pairs.size() - 1 - k : k];
          answers[prefix + PairName(episodes[i], episodes[j])] = TeamText(asked[t]->CompareTeams(episodes[i], episodes[j], seed));
        }
      }
    }
    return answers;
  };

  std::vector<AgentAnswer> answered;  // some answered records, for the JSON round trip
  bool agent_answers_valid = false;
  checks.Run("agent_answers", [&] {
    for (std::size_t t = 0; t < teachers.size(); ++t) {
      const std::string criterion = evaluators[t]->ComponentName();
      for (const uint64_t seed : kQuerySeeds) {
        for (const EpisodeRecord& episode : episodes) {
          const std::string where = "with evaluator '" + criterion + "', seed " + std::to_string(seed) + ", episode " +
                                    std::to_string(episode.id);
          AgentAnswer answer;
          try {
            answer = teachers[t]->LabelEpisode(episode, seed);
          } catch (const Error& e) {
            Fail(where + ": " + e.what());
          }
          const LabelRecord& record = answer.record;
          Require(record.episode == episode.id, where + ": the record names episode " + std::to_string(record.episode));
          Require(record.criterion == criterion, where + ": criterion '" + record.criterion + "'");
          Require(record.source.rfind("teacher:", 0) == 0,
                  where + ": source '" + record.source + "' does not name a teacher (\"teacher:...\")");
          for (std::size_t i = 0; i < record.agents.size(); ++i) {
            const AgentLabel& label = record.agents[i];
            Require(label.verdict == Verdict::kGood || !label.evidence.empty(),
                    where + ", agent " + std::to_string(i) + ": a poor verdict without evidence");
            for (const Evidence& evidence : label.evidence) {
              for (const int32_t step : {evidence.step, evidence.other_step}) {
                Require(step >= -1 && step <= episode.length,
                        where + ", agent " + std::to_string(i) + ": evidence '" + evidence.kind + "' points at step " +
                            std::to_string(step) + ", outside the episode (0.." + std::to_string(episode.length) + ")");
              }
            }
          }
          if (answer.answered) answered.push_back(std::move(answer));
        }
      }
    }
    agent_answers_valid = true;
  });

  std::vector<TeamAnswer> preferences;
  bool team_answers_valid = false;
  checks.Run("team_answers", [&] {
    for (std::size_t t = 0; t < teachers.size(); ++t) {
      const std::string criterion = evaluators[t]->ComponentName();
      for (const uint64_t seed : kQuerySeeds) {
        for (const auto& [i, j] : pairs) {
          const EpisodeRecord& a = episodes[i];
          const EpisodeRecord& b = episodes[j];
          const std::string where = "with evaluator '" + criterion + "', seed " + std::to_string(seed) + ", " + PairName(a, b);
          TeamAnswer answer;
          try {
            answer = teachers[t]->CompareTeams(a, b, seed);
          } catch (const Error& e) {
            Fail(where + ": " + e.what());
          }
          Require(answer.record.criterion == criterion, where + ": criterion '" + answer.record.criterion + "'");
          Require(answer.record.source.rfind("teacher:", 0) == 0,
                  where + ": source '" + answer.record.source + "' does not name a teacher (\"teacher:...\")");
          if (answer.kind == TeamAnswer::Kind::kPreference) {
            Require(answer.record.better != answer.record.worse &&
                        (answer.record.better == a.id || answer.record.better == b.id) &&
                        (answer.record.worse == a.id || answer.record.worse == b.id),
                    where + ": prefers " + std::to_string(answer.record.better) + " over " +
                        std::to_string(answer.record.worse));
            preferences.push_back(std::move(answer));
          }
        }
      }
    }
    team_answers_valid = true;
  });

  checks.Run("team_answers_symmetric", [&] {
    for (std::size_t t = 0; t < teachers.size(); ++t) {
      for (const auto& [i, j] : pairs) {
        const std::string forward = TeamText(teachers[t]->CompareTeams(episodes[i], episodes[j], kQuerySeeds[0]));
        const std::string backward = TeamText(teachers[t]->CompareTeams(episodes[j], episodes[i], kQuerySeeds[0]));
        Require(forward == backward, "with evaluator '" + evaluators[t]->ComponentName() + "', " +
                                         PairName(episodes[i], episodes[j]) + " answer '" + forward +
                                         "', asked the other way round '" + backward + "'");
      }
    }
  });

  if (!agent_answers_valid || !team_answers_valid) return checks.Take();  // the checks below ask them again
  // "" when `b` answers every query of `a` as `a` does, else the first query that differs.
  const auto first_difference = [](const std::map<std::string, std::string>& a, const std::map<std::string, std::string>& b) {
    for (const auto& [query, answer] : a) {
      const auto it = b.find(query);
      const std::string again = it == b.end() ? "(none)" : it->second;
      if (again != answer) return query + ": '" + answer + "', then '" + again + "'";
    }
    return std::string();
  };
  checks.Run("deterministic", [&] {
    const auto first = ask_all(teachers, false);
    const std::string again = first_difference(first, ask_all(teachers, false));
    Require(again.empty(), "asked twice: " + again);
    const std::string other = first_difference(first, ask_all(fresh, false));
    Require(other.empty(), "a second teacher object: " + other);
  });
  checks.Run("order_independent", [&] {
    const std::string reversed = first_difference(ask_all(make(), false), ask_all(make(), true));
    Require(reversed.empty(), "the queries asked in reverse order: " + reversed);
  });

  checks.Run("json_round_trip", [&] {
    for (const AgentAnswer& answer : answered) {
      const std::string line = ToJsonLine(answer.record);
      Require(ToJsonLine(ParseLabelLine(line, "teacher '" + name + "'")) == line, "changes through JSON: " + line);
    }
    for (const TeamAnswer& answer : preferences) {
      const std::string line = ToJsonLine(answer.record);
      Require(ToJsonLine(ParseTeamLabelLine(line, "teacher '" + name + "'")) == line, "changes through JSON: " + line);
    }
  });

  checks.Run("refuses_inconsistent_records", [&] {
    Require(!episodes.empty(), "no episode to break");
    EpisodeRecord broken = episodes.back();
    broken.x.pop_back();
    conformance::RequireThrows<FileError>([&] { teachers[0]->LabelEpisode(broken, 1); },
                                          "an agent-level query of a record with one x value short");
    conformance::RequireThrows<FileError>([&] { teachers[0]->CompareTeams(episodes.front(), broken, 1); },
                                          "a team-level query with a record one x value short");
  });

  checks.Run("refuses_unknown_parameters", [&] { conformance::RequireUnknownParameterRefused<Teacher>(registry, name); });
  return checks.Take();
}

}  // namespace prefmarl

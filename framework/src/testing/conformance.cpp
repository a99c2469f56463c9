// The conformance suites' shared pieces, the evaluator episodes, and checking whole components
// and libraries (conformance.hpp).
#include <stdlib.h>

#include <algorithm>
#include <filesystem>

#include "check_list.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/query_selector.hpp"
#include "prefmarl/testing/episode_builder.hpp"

namespace prefmarl {
namespace conformance {

void CheckList::Run(const std::string& name, const std::function<void()>& body) {
  CheckResult result{name, true, ""};
  try {
    body();
  } catch (const CheckFailure& e) {
    result = {name, false, e.what()};
  } catch (const std::exception& e) {
    result = {name, false, std::string("threw: ") + e.what()};
  }
  results_.push_back(std::move(result));
}

std::map<int64_t, EpisodeRecord> PlayRecorded(Environment& env, Policy& policy, uint64_t seed, int steps) {
  std::map<int64_t, EpisodeRecord> records;
  env.SetRecorder([&](EpisodeRecord&& r) { records.emplace(r.id, std::move(r)); });
  env.Reset(seed);
  std::vector<int32_t> actions(static_cast<std::size_t>(env.Spec().num_envs) * env.Spec().num_learning);
  for (int t = 0; t < steps; ++t) {
    policy.Act(env, false, actions);
    env.Step(actions);
  }
  env.SetRecorder({});
  return records;
}

ScratchFile::ScratchFile(const std::string& stem) {
  std::string pattern = (std::filesystem::temp_directory_path() / "prefmarl_conformance_XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw FileError("cannot create a temporary folder " + pattern);
  path_ = pattern + "/" + stem;
}

ScratchFile::~ScratchFile() {
  std::error_code ignored;
  std::filesystem::remove_all(std::filesystem::path(path_).parent_path(), ignored);
}

}  // namespace conformance

bool ConformanceOptions::IsValid(const Registry& registry, std::string* error) const {
  if (environment.empty() || registry.Contains(Environment::kInterfaceName, environment)) return true;
  std::string names;
  for (const ComponentInfo* info : registry.List(Environment::kInterfaceName)) names += (names.empty() ? "" : ", ") + info->name;
  *error = "ConformanceOptions::environment '" + environment + "' is not a registered environment (registered: " +
           (names.empty() ? "none" : names) + ")";
  return false;
}

bool AllPassed(std::span<const CheckResult> checks) {
  return std::all_of(checks.begin(), checks.end(), [](const CheckResult& c) { return c.passed; });
}

bool ComponentChecks::Passed() const { return AllPassed(checks); }

std::vector<EpisodeRecord> ConformanceEpisodes(const EnvironmentSpec& declaration) {
  using testing::EpisodeBuilder;
  std::vector<EpisodeRecord> episodes;
  auto add = [&](EpisodeBuilder& builder) { episodes.push_back(builder.Id(static_cast<int64_t>(episodes.size())).Record()); };
  EpisodeBuilder no_step(3, 3, 0, declaration);
  add(no_step);
  // More learning agents than others, one on a track across the origin, one dead after step 2.
  EpisodeBuilder more_learning(4, 2, 3, declaration);
  more_learning.Track(1, {{-300, -300}, {-100, -100}, {100, 100}, {300, 300}}).Kill(0, 2);
  add(more_learning);
  EpisodeBuilder more_others(2, 5, 3, declaration);
  more_others.Kill(3, 1);
  add(more_others);
  // Learning agents 0 and 1 flagged with other agent 3 (every pair flag) on steps 1..4; then, for
  // each declared kind, an event that ends learning agent 2 on step 2 (involving other agent 4)
  // and one that ends agent 3 on step 4 (involving, and damaged by, agents 0 and 1).
  auto flagged = [&] {
    EpisodeBuilder builder(3, 2, 6, declaration);
    for (const std::string& flag : declaration.pair_flags) {
      for (int t = 1; t <= 4; ++t) builder.Flag(flag, t, 0, 0).Flag(flag, t, 1, 0);
    }
    builder.Track(3, {{-400, 1500}, {-400, 1000}, {-400, 500}, {-400, 0}});
    return builder;
  };
  if (declaration.event_kinds.empty() && !declaration.pair_flags.empty()) {
    EpisodeBuilder builder = flagged();
    add(builder);
  }
  for (const std::string& kind : declaration.event_kinds) {
    EpisodeBuilder builder = flagged();
    builder.Event(kind, 2, 2, {4}).Kill(2, 2).Event(kind, 3, 4, {0, 1}, {0, 1}).Kill(3, 4);
    add(builder);
  }
  EpisodeBuilder all_dead(2, 2, 4, declaration);
  all_dead.Kill(0, 1).Kill(1, 1);
  add(all_dead);
  return episodes;
}

std::vector<EpisodeRecord> EvaluatorEpisodes(const Registry& registry, const std::string& environment) {
  if (environment.empty()) return ConformanceEpisodes();
  const auto env = CreateEnvironment(registry, environment, YAML::Node(), {2, 1});
  std::vector<EpisodeRecord> episodes = ConformanceEpisodes(env->Spec());
  const auto policy = registry.Create<Policy>("random");
  const int64_t first = static_cast<int64_t>(episodes.size());
  for (auto& [id, record] : conformance::PlayRecorded(*env, *policy, 7, 2 * env->Spec().max_steps)) {
    record.id = first + id;
    episodes.push_back(std::move(record));
    if (episodes.size() >= static_cast<std::size_t>(first) + 4) break;
  }
  return episodes;
}

namespace {

// The environment to check `info` on: the options' one, else the first of its own library,
// else the first registered ("" when there is none).
std::string CheckEnvironmentName(const Registry& registry, const ComponentInfo& info, const ConformanceOptions& options) {
  if (!options.environment.empty()) return options.environment;
  const auto environments = registry.List(Environment::kInterfaceName);
  for (const ComponentInfo* env : environments) {
    if (env->source == info.source) return env->name;
  }
  return environments.empty() ? "" : environments.front()->name;
}

std::string Canonical(const std::string& path) {
  std::error_code ec;
  const auto canonical = std::filesystem::weakly_canonical(path, ec);
  return ec ? path : canonical.string();
}

std::vector<CheckResult> RunSuite(const Registry& registry, const ComponentInfo& info, const std::string& environment,
                                  const ConformanceOptions& options) {
  const std::string& kind = info.interface_name;
  if (kind == Environment::kInterfaceName) return CheckEnvironment(registry, info.name);
  if (kind == "evaluator" || kind == "teacher") {
    std::vector<EpisodeRecord> episodes = EvaluatorEpisodes(registry, environment);
    episodes.insert(episodes.end(), options.extra_episodes.begin(), options.extra_episodes.end());
    return kind == "evaluator" ? CheckEvaluator(registry, info.name, episodes) : CheckTeacher(registry, info.name, episodes);
  }
  if (kind == QuerySelector::kInterfaceName) return CheckQuerySelector(registry, info.name);
  if (environment.empty()) {
    return {{"environment_available", false,
             "checking a " + kind + " plays an environment, and none is registered (put one on PREFMARL_PLUGIN_PATH)"}};
  }
  if (kind == Policy::kInterfaceName) return CheckPolicy(registry, info.name, environment);
  if (kind == "reward_model") return CheckRewardModel(registry, info.name, environment);
  if (kind == "algorithm") return CheckAlgorithm(registry, info.name, environment);
  return {{"known_interface", false, "no conformance suite for interface '" + kind + "'"}};
}

}  // namespace

ComponentChecks CheckComponent(const Registry& registry, const ComponentInfo& info, const ConformanceOptions& options) {
  ComponentChecks out{info.interface_name, info.name, info.source, {}};
  std::string invalid;
  if (!options.IsValid(registry, &invalid)) {
    out.checks = {{"suite_setup", false, invalid}};
    return out;
  }
  try {
    out.checks = RunSuite(registry, info, CheckEnvironmentName(registry, info, options), options);
  } catch (const std::exception& e) {  // what the suite needs besides the component (an environment to play)
    out.checks = {{"suite_setup", false, e.what()}};
  }
  return out;
}

std::vector<ComponentChecks> CheckPluginLibrary(const std::string& path, Registry& registry,
                                                const ConformanceOptions& options) {
  LoadPlugin(path, registry);
  const std::string library = Canonical(path);
  std::vector<ComponentChecks> out;
  for (const ComponentInfo* info : registry.List()) {
    if (Canonical(info->source) == library) out.push_back(CheckComponent(registry, *info, options));
  }
  return out;
}

}  // namespace prefmarl

#include "prefmarl/core/environment.hpp"

#include <algorithm>
#include <limits>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/parallel.hpp"

namespace prefmarl {
namespace {

// The batch parameters' names, here only: plugins and commands go through EnvironmentBatch.
constexpr const char* kNumEnvsKey = "num_envs";
constexpr const char* kNumThreadsKey = "num_threads";

}  // namespace

bool EnvironmentBatch::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& text) {
    if (error) *error = text;
    return false;
  };
  if (num_envs < 1) return fail("num_envs " + std::to_string(num_envs) + " must be >= 1");
  if (num_threads < 0) {
    return fail("num_threads " + std::to_string(num_threads) + " must be >= 0 (0 = the process's share of its cores)");
  }
  return true;
}

ParamSpecs EnvironmentBatch::Specs() {
  const EnvironmentBatch d;
  return {ParamSpec::Int(kNumEnvsKey, d.num_envs, "games in the batch").Min(1),
          ParamSpec::Int(kNumThreadsKey, d.num_threads,
                         "threads that step the batch, 0 = the process's share of its cores (results do not depend on it)")
              .Min(0)};
}

EnvironmentBatch EnvironmentBatch::FromParams(const Params& params) {
  EnvironmentBatch batch;
  batch.num_envs = static_cast<int>(params.GetInt(kNumEnvsKey));
  batch.num_threads = static_cast<int>(params.GetInt(kNumThreadsKey));
  return batch;
}

EnvironmentBatch EnvironmentBatch::FromYaml(const YAML::Node& params, const EnvironmentBatch& defaults,
                                            const std::string& where) {
  EnvironmentBatch batch = defaults;
  const auto read = [&](const char* key, int minimum, int* out) {
    if (!params || !params.IsMap() || !params[key]) return;
    const YAML::Node value = params[key];
    long long number = 0;
    if (!value.IsScalar() || !YAML::convert<long long>::decode(value, number) || number < minimum ||
        number > std::numeric_limits<int>::max()) {
      const std::string shown = value.IsScalar() ? "'" + value.Scalar() + "'" : "not a single value";
      throw ConfigError(where + ": " + key + " is " + shown + "; expected a whole number >= " + std::to_string(minimum));
    }
    *out = static_cast<int>(number);
  };
  read(kNumEnvsKey, 1, &batch.num_envs);
  read(kNumThreadsKey, 0, &batch.num_threads);
  return batch;
}

std::shared_ptr<Environment> CreateEnvironment(const Registry& registry, const std::string& name, const YAML::Node& params,
                                               const EnvironmentBatch& batch) {
  std::string error;
  if (!batch.IsValid(&error)) throw ConfigError("environment '" + name + "': " + error);
  // A new mapping over the given keys and values themselves, not a clone of them: a clone's nodes
  // are all "line 1", so messages would no longer name the line or the --set that gave a value.
  // The batch keys are not shared, so that setting them below leaves `params` as it was.
  YAML::Node given(YAML::NodeType::Map);
  if (params && params.IsMap()) {
    for (const auto& entry : params) {
      const std::string key = entry.first.Scalar();
      if (key != kNumEnvsKey && key != kNumThreadsKey) given[entry.first] = entry.second;
    }
  }
  given[kNumEnvsKey] = batch.num_envs;
  given[kNumThreadsKey] = batch.num_threads;
  return registry.Create<Environment>(name, given);
}

std::string DefaultEnvironment(const Registry& registry, const std::string& flag) {
  const auto environments = registry.List(Environment::kInterfaceName);
  if (environments.size() == 1) return environments.front()->name;
  std::string names;
  for (const auto* info : environments) names += (names.empty() ? "" : ", ") + info->name;
  throw ConfigError(environments.empty() ? "no environment is registered (load a plugin that has one)"
                                         : flag + " is required: several environments are registered (" + names + ")");
}

namespace {

// The environment that played an episode, from its recorded parameters, as a batch of one game.
std::shared_ptr<Environment> RecordedEnvironment(const Registry& registry, const std::string& environment,
                                                 const std::string& params_yaml) {
  YAML::Node params;
  try {
    params = YAML::Load(params_yaml);
  } catch (const YAML::Exception& e) {
    throw FileError("the recorded parameters of environment '" + environment + "' are not YAML (" + e.what() + ")");
  }
  return CreateEnvironment(registry, environment, params, EnvironmentBatch{});
}

}  // namespace

Scene RecordedScene(const Registry& registry, const std::string& environment, const std::string& params_yaml) {
  return RecordedEnvironment(registry, environment, params_yaml)->StaticScene();
}

EpisodeStyle RecordedStyle(const Registry& registry, const std::string& environment, const std::string& params_yaml) {
  return RecordedEnvironment(registry, environment, params_yaml)->Style();
}

Environment::~Environment() = default;

Scene Environment::StaticScene() const {
  Scene scene = DoStaticScene();
  ValidateScene(scene, "environment '" + ComponentName() + "'");
  return scene;
}

Scene Environment::DoStaticScene() const { return {}; }

EpisodeStyle Environment::Style() const {
  EpisodeStyle style = DoStyle();
  ValidateStyle(style, "environment '" + ComponentName() + "'");
  return style;
}

EpisodeStyle Environment::DoStyle() const { return {}; }

namespace {

bool IsSnakeCase(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// ConfigError when a name of `names` is not snake_case or repeats an earlier one.
void RequireDistinctSnakeCase(const std::vector<std::string>& names, const char* what, const std::string& where) {
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (!IsSnakeCase(names[k]) || std::find(names.begin(), names.begin() + k, names[k]) != names.begin() + k) {
      throw ConfigError(where + ": " + what + " '" + names[k] +
                        "' is empty, repeated or not snake_case (lower-case letters, digits and '_')");
    }
  }
}

}  // namespace

void ValidateDeclaration(const EnvironmentSpec& spec, const std::string& where) {
  // Episode files number the kinds in an int8 column and store their names.
  if (spec.event_kinds.size() > 127) {
    throw ConfigError(where + ": " + std::to_string(spec.event_kinds.size()) + " event kinds declared; at most 127");
  }
  RequireDistinctSnakeCase(spec.event_kinds, "event kind", where);
  RequireDistinctSnakeCase(spec.pair_flags, "pair flag", where);
  for (const std::string& flag : spec.pair_flags) {
    if (flag == "observation" || flag == "action" || flag == "reward") {
      throw ConfigError(where + ": pair flag '" + flag + "' is named as a per-step array every record has (observation, action, reward)");
    }
  }
  std::vector<std::string> fields;
  for (const StateFieldSpec& field : spec.state_fields) {
    if (field.name == "x" || field.name == "y" || field.name == "alive") {
      throw ConfigError(where + ": state field '" + field.name + "' is one every record has already (x, y, alive)");
    }
    fields.push_back(field.name);
  }
  RequireDistinctSnakeCase(fields, "state field", where);
}

void Environment::InitBatch(const EnvironmentSpec& spec) {
  if (spec.num_envs <= 0 || spec.num_learning <= 0 || spec.num_agents < spec.num_learning ||
      spec.obs_size <= 0 || spec.num_actions <= 0 || spec.max_steps <= 0) {
    throw ConfigError("environment: invalid batch sizes (num_envs " + std::to_string(spec.num_envs) +
                      ", learning agents " + std::to_string(spec.num_learning) + ")");
  }
  ValidateDeclaration(spec, "environment");
  spec_ = spec;
  const std::size_t agents = static_cast<std::size_t>(spec.num_envs) * spec.num_learning;
  observations_.assign(agents * spec.obs_size, 0.0f);
  final_observations_.assign(agents * spec.obs_size, 0.0f);
  rewards_.assign(agents, 0.0f);
  states_.assign(static_cast<std::size_t>(spec.num_envs) * spec.num_agents * StateRowWidth(spec), 0.0f);
  final_states_.assign(states_.size(), 0.0f);
  alive_.assign(agents, 0);
  agent_done_.assign(agents, 0);
  episode_done_.assign(spec.num_envs, 0);
  truncated_.assign(spec.num_envs, 0);
  last_episode_.assign(spec.num_envs, EpisodeSummary{});
  returns_.assign(spec.num_envs, 0.0);
  episode_id_.assign(spec.num_envs, -1);
  episode_seed_.assign(spec.num_envs, 0);
  episode_step_.assign(spec.num_envs, 0);
  action_rng_.assign(spec.num_envs, Rng(0));
  records_.assign(spec.num_envs, EpisodeRecord{});
  if (!pool_) pool_ = std::make_shared<ThreadPool>(1);
}

void Environment::SetNumThreads(int num_threads) {
  const int threads = ResolveThreadCount(num_threads);
  pool_ = std::make_shared<ThreadPool>(std::max(1, std::min(threads, spec_.num_envs > 0 ? spec_.num_envs : threads)));
}

void Environment::DoWriteState(int env, float* rows) const {
  const AgentStates state = State(env);
  const int width = StateRowWidth(spec_);
  for (int i = 0; i < state.NumAgents(); ++i) {
    float* row = rows + static_cast<std::size_t>(i) * width;
    row[kStateRowX] = static_cast<float>(state.x[i]);
    row[kStateRowY] = static_cast<float>(state.y[i]);
    for (std::size_t f = 0; f < state.fields.size(); ++f) row[kStateRowFirstField + f] = static_cast<float>(state.fields[f][i]);
    row[StateRowAlive(spec_)] = state.alive[i] ? 1.0f : 0.0f;
  }
}

void Environment::WriteState(int env) {
  DoWriteState(env, states_.data() + static_cast<std::size_t>(env) * spec_.num_agents * StateRowWidth(spec_));
}

void Environment::StartEpisode(int env, int64_t id, uint64_t seed) {
  episode_id_[env] = id;
  episode_seed_[env] = seed;
  episode_step_[env] = 0;
  returns_[env] = 0.0;
  WriteState(env);
  action_rng_[env].Seed(DeriveSeed(seed, 0x5eedac7105ULL));
  if (sink_) {
    EpisodeRecord& record = records_[env];
    record.id = id;
    record.seed = seed;
    record.environment = ComponentName();
    record.params_yaml = ResolvedParams().ToYamlString();
    record.state_fields = spec_.state_fields;
    record.pair_flags = spec_.pair_flags;
    record.event_kinds = spec_.event_kinds;
    record.events.clear();
    DoBeginRecord(env, record);
  }
}

void Environment::Reset(uint64_t seed, int64_t first_episode) {
  seed_ = seed;
  next_episode_ = first_episode;
  std::fill(episode_done_.begin(), episode_done_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  std::fill(agent_done_.begin(), agent_done_.end(), 0);
  std::fill(rewards_.begin(), rewards_.end(), 0.0f);
  for (int e = 0; e < spec_.num_envs; ++e) {
    const int64_t id = next_episode_++;
    const uint64_t episode_seed = DeriveSeed(seed_, static_cast<uint64_t>(id));
    DoResetEnv(e, episode_seed);
    StartEpisode(e, id, episode_seed);
  }
}

void Environment::ResetFromState(int env, const AgentStates& state, int64_t episode_id, uint64_t action_seed) {
  if (env < 0 || env >= spec_.num_envs) {
    throw ConfigError("environment: game index " + std::to_string(env) + " out of range [0, " +
                      std::to_string(spec_.num_envs) + ")");
  }
  if (state.NumAgents() != spec_.num_agents) {
    throw ConfigError("environment: a state of " + std::to_string(state.NumAgents()) +
                      " agents was given, the game has " + std::to_string(spec_.num_agents));
  }
  if (state.fields.size() != spec_.state_fields.size()) {
    throw ConfigError("environment: a state of " + std::to_string(state.fields.size()) + " fields was given, the game declares " +
                      std::to_string(spec_.state_fields.size()));
  }
  DoResetFromState(env, state);
  StartEpisode(env, episode_id, 0);
  action_rng_[env].Seed(action_seed);
}

void Environment::Step(std::span<const int32_t> actions) {
  const std::size_t expected = static_cast<std::size_t>(spec_.num_envs) * spec_.num_learning;
  if (actions.size() != expected) {
    throw ConfigError("environment '" + ComponentName() + "': Step() got " + std::to_string(actions.size()) +
                      " actions, expected " + std::to_string(expected) + " (games x learning agents)");
  }
  for (std::size_t i = 0; i < expected; ++i) {
    if (alive_[i] && (actions[i] < 0 || actions[i] >= spec_.num_actions)) {
      throw ConfigError("environment '" + ComponentName() + "': action " + std::to_string(actions[i]) +
                        " of game " + std::to_string(i / spec_.num_learning) + ", agent " +
                        std::to_string(i % spec_.num_learning) + " is outside [0, " +
                        std::to_string(spec_.num_actions) + ")");
    }
  }
  pool_->ParallelFor(spec_.num_envs, [&](int64_t begin, int64_t end) {
    DoStep(actions, static_cast<int>(begin), static_cast<int>(end));
  });
  // Bookkeeping and auto-reset run in game order, so episode numbers do not depend on threads.
  const int agents = spec_.num_learning;
  const std::size_t obs_block = static_cast<std::size_t>(agents) * spec_.obs_size;
  const std::size_t state_block = static_cast<std::size_t>(spec_.num_agents) * StateRowWidth(spec_);
  for (int e = 0; e < spec_.num_envs; ++e) {
    ++episode_step_[e];
    WriteState(e);
    double sum = 0.0;
    for (int i = 0; i < agents; ++i) sum += rewards_[static_cast<std::size_t>(e) * agents + i];
    returns_[e] += sum / agents;
    if (!episode_done_[e]) continue;
    EpisodeSummary& summary = last_episode_[e];
    summary.id = episode_id_[e];
    summary.seed = episode_seed_[e];
    summary.length = episode_step_[e];
    summary.outcome = DoOutcome(e);
    summary.mean_return = returns_[e];
    std::copy_n(observations_.begin() + e * obs_block, obs_block, final_observations_.begin() + e * obs_block);
    std::copy_n(states_.begin() + e * state_block, state_block, final_states_.begin() + e * state_block);
    if (sink_) {
      EpisodeRecord& record = records_[e];
      record.outcome = summary.outcome;
      record.Validate("environment '" + ComponentName() + "' recorder");
      sink_(std::move(record));
      record = EpisodeRecord{};
    }
    const int64_t id = next_episode_++;
    const uint64_t episode_seed = DeriveSeed(seed_, static_cast<uint64_t>(id));
    DoResetEnv(e, episode_seed);
    StartEpisode(e, id, episode_seed);
  }
}

void Environment::SetRecorder(EpisodeSink sink, bool with_observations) {
  sink_ = std::move(sink);
  record_observations_ = with_observations;
}

}  // namespace prefmarl

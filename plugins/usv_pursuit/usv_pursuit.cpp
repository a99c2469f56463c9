#include "usv_pursuit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "prefmarl/core/error.hpp"
#include "usv_domain/events.hpp"
#include "usv_domain/schema.hpp"
#include "usv_domain/style.hpp"

namespace prefmarl::usv {

double WrapAngle(double angle) {
  if (angle >= -kPi && angle < kPi) return angle;
  constexpr double kTwoPi = 2.0 * kPi;
  double wrapped = angle - kTwoPi * std::floor((angle + kPi) / kTwoPi);
  // floor() can land one ulp outside the interval.
  if (wrapped >= kPi) wrapped -= kTwoPi;
  if (wrapped < -kPi) wrapped += kTwoPi;
  return wrapped;
}

double GameConfig::Turn(double relative) const {
  const double limit = max_turn_rate * dt;
  return std::clamp(WrapAngle(relative), -limit, limit);
}

ParamSpecs UsvPursuit::Specs() {
  const double a = kPi / 16.0;
  ParamSpecs specs = {
      ParamSpec::Double("area_half_width", 1700.0, "m; operating square [-L, L]^2, binding pursuers only")
          .Positive(),
      ParamSpec::Double("island_radius", 120.0, "m; island disc at the origin (obstacle and evaders' target)")
          .Positive(),
      ParamSpec::Double("dt", 1.0, "s; time step").Positive(),
      ParamSpec::Int("max_steps", 300, "steps; an episode that reaches it ends as a timeout (success)").Min(1),
      ParamSpec::Int("num_pursuers", 5, "learning agents 0..n-1").Min(1),
      ParamSpec::Int("num_evaders", 5, "scripted agents n..n+m-1").Min(1),
      ParamSpec::Double("pursuer_speed_kn", 25.0, "kn; constant pursuer speed (1 kn = 1852/3600 m/s)").Positive(),
      ParamSpec::Double("evader_speed_kn", 35.0, "kn; constant evader speed").Positive(),
      ParamSpec::Int("pursuer_life", 3, "initial life of every pursuer").Min(1),
      ParamSpec::Int("evader_life", 3, "initial life of every evader").Min(1),
      ParamSpec::Double("detection_range", 1500.0, "m; others within it are visible in an observation").Positive(),
      ParamSpec::Double("attack_range", 150.0, "m; combat damages opponents within it").Positive(),
      ParamSpec::Double("pursuer_spawn_radius", 200.0, "m; pursuer k starts at this radius, angle 2*pi*k/n")
          .Positive(),
      ParamSpec::Double("evader_spawn_radius_min", 1650.0, "m; evader start radius drawn from [min, max]")
          .Positive(),
      ParamSpec::Double("evader_spawn_radius_max", 1900.0, "m; see evader_spawn_radius_min").Positive(),
      ParamSpec::DoubleList("heading_actions", {-a, 0.0, a}, "rad; relative heading change of each action"),
      ParamSpec::Double("max_turn_rate", a, "rad/s; the heading controller's turn-rate limit").Positive(),
      ParamSpec::Bool("evaders_attack", false, "evaders damage pursuers in attack range as pursuers do them"),
      ParamSpec::Double("reward_win", 10.0, "shared, on the step the last evader is terminated"),
      ParamSpec::Double("reward_lose", -10.0, "shared, on the step an evader arrives or the last pursuer dies"),
      ParamSpec::Double("reward_collision", -5.0, "to one pursuer, on the step it hits the island or leaves"),
      ParamSpec::Double("reward_intercept", 1.0, "shared, for each evader terminated on the step"),
      ParamSpec::String("evader_policy", "rush", "evader behaviour (see docs/usv_pursuit.md)")
          .Choices(EvaderBehaviourNames()),
  };
  for (ParamSpec& spec : EnvironmentBatch::Specs()) specs.push_back(std::move(spec));
  return specs;
}

GameConfig GameConfig::FromParams(const Params& p) {
  GameConfig c;
  c.area_half_width = p.GetDouble("area_half_width");
  c.island_radius = p.GetDouble("island_radius");
  c.dt = p.GetDouble("dt");
  c.max_steps = static_cast<int>(p.GetInt("max_steps"));
  c.num_pursuers = static_cast<int>(p.GetInt("num_pursuers"));
  c.num_evaders = static_cast<int>(p.GetInt("num_evaders"));
  c.pursuer_speed = p.GetDouble("pursuer_speed_kn") * kKnot;
  c.evader_speed = p.GetDouble("evader_speed_kn") * kKnot;
  c.pursuer_life = static_cast<int>(p.GetInt("pursuer_life"));
  c.evader_life = static_cast<int>(p.GetInt("evader_life"));
  c.detection_range = p.GetDouble("detection_range");
  c.attack_range = p.GetDouble("attack_range");
  c.pursuer_spawn_radius = p.GetDouble("pursuer_spawn_radius");
  c.evader_spawn_radius_min = p.GetDouble("evader_spawn_radius_min");
  c.evader_spawn_radius_max = p.GetDouble("evader_spawn_radius_max");
  c.heading_actions = p.GetDoubles("heading_actions");
  c.max_turn_rate = p.GetDouble("max_turn_rate");
  c.evaders_attack = p.GetBool("evaders_attack");
  c.reward_win = p.GetDouble("reward_win");
  c.reward_lose = p.GetDouble("reward_lose");
  c.reward_collision = p.GetDouble("reward_collision");
  c.reward_intercept = p.GetDouble("reward_intercept");
  c.evader_policy = p.GetString("evader_policy");
  const std::string context = "environment 'usv_pursuit': ";
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof(text), "%g", v);
    return std::string(text);
  };
  if (c.evader_spawn_radius_max < c.evader_spawn_radius_min) {
    throw ConfigError(context + "evader_spawn_radius_max (" + number(c.evader_spawn_radius_max) +
                      ") must be >= evader_spawn_radius_min (" + number(c.evader_spawn_radius_min) + ")");
  }
  if (c.island_radius >= c.area_half_width) {
    throw ConfigError(context + "island_radius (" + number(c.island_radius) + ") must be < area_half_width (" +
                      number(c.area_half_width) + ")");
  }
  if (c.pursuer_spawn_radius <= c.island_radius || c.pursuer_spawn_radius >= c.area_half_width) {
    throw ConfigError(context + "pursuer_spawn_radius (" + number(c.pursuer_spawn_radius) +
                      ") must lie between island_radius (" + number(c.island_radius) + ") and area_half_width (" +
                      number(c.area_half_width) + "), or pursuers are wrecked at reset");
  }
  // Episode records store actions as int8.
  if (c.heading_actions.size() > 127) {
    throw ConfigError(context + "heading_actions has " + std::to_string(c.heading_actions.size()) +
                      " entries, at most 127 are supported");
  }
  return c;
}

UsvPursuit::UsvPursuit(const Params& params)
    : config_(GameConfig::FromParams(params)),
      num_agents_(config_.NumAgents()),
      obs_size_(config_.ObsSize()),
      evader_behaviour_(FindEvaderBehaviour(config_.evader_policy)) {
  const EnvironmentBatch batch = EnvironmentBatch::FromParams(params);
  EnvironmentSpec spec;
  spec.num_envs = batch.num_envs;
  spec.num_learning = config_.num_pursuers;
  spec.num_agents = num_agents_;
  spec.obs_size = obs_size_;
  spec.num_actions = static_cast<int>(config_.heading_actions.size());
  spec.max_steps = config_.max_steps;
  spec.event_kinds = EventKinds();
  spec.state_fields = StateFields();
  spec.pair_flags = PairFlags();
  InitBatch(spec);
  SetNumThreads(batch.num_threads);
  for (double a : config_.heading_actions) {
    action_turn_.push_back(config_.Turn(a));
    action_cos_.push_back(std::cos(action_turn_.back()));
    action_sin_.push_back(std::sin(action_turn_.back()));
  }
  const std::size_t agents = static_cast<std::size_t>(spec.num_envs) * num_agents_;
  for (auto* v : {&x_, &y_, &theta_, &cos_, &sin_, &v_}) v->assign(agents, 0.0);
  life_.assign(agents, 0);
  alive_.assign(agents, 0);
  alive_start_.assign(agents, 0);
  collided_.assign(agents, 0);
  sort_key_.assign(agents, 0.0);
  sort_index_.assign(agents, 0);
  desired_.assign(static_cast<std::size_t>(spec.num_envs) * config_.num_evaders, 0.0);
  const std::size_t pairs = static_cast<std::size_t>(spec.num_envs) * config_.num_pursuers * config_.num_evaders;
  in_range_.assign(pairs, 0);
  damaged_.assign(pairs, 0);
  outcome_.assign(spec.num_envs, Outcome::kTimeout);
  Reset(0);
}

GameView UsvPursuit::View(int env) const {
  const std::size_t b = AgentIndex(env, 0);
  GameView view;
  view.config = &config_;
  view.x = &x_[b];
  view.y = &y_[b];
  view.theta = &theta_[b];
  view.cos_theta = &cos_[b];
  view.sin_theta = &sin_[b];
  view.life = &life_[b];
  view.alive = &alive_[b];
  view.step = EpisodeStep(env);
  return view;
}

Scene UsvPursuit::DoStaticScene() const {
  const double half = config_.area_half_width;
  return {SceneShape::Rectangle(SceneShape::Role::kBoundary, "area", "operating square", 0.0, 0.0, half, half),
          SceneShape::Circle(SceneShape::Role::kObstacle, "island", "island", 0.0, 0.0, config_.island_radius)};
}

EpisodeStyle UsvPursuit::DoStyle() const { return usv::Style(); }  // not the member Style(), which calls this

AgentStates UsvPursuit::State(int env) const {
  AgentStates s;
  s.Resize(num_agents_, static_cast<int>(Spec().state_fields.size()));
  const std::size_t b = AgentIndex(env, 0);
  for (int i = 0; i < num_agents_; ++i) {
    s.x[i] = x_[b + i];
    s.y[i] = y_[b + i];
    s.fields[kTheta][i] = theta_[b + i];
    s.fields[kSpeed][i] = v_[b + i];
    s.fields[kLife][i] = life_[b + i];
    s.alive[i] = alive_[b + i];
  }
  return s;
}

void UsvPursuit::DoWriteState(int env, float* rows) const {
  const std::size_t b = AgentIndex(env, 0);
  for (int i = 0; i < num_agents_; ++i) {
    float* row = rows + static_cast<std::size_t>(i) * kNumStateFields;
    row[kStateX] = static_cast<float>(x_[b + i]);
    row[kStateY] = static_cast<float>(y_[b + i]);
    row[kStateTheta] = static_cast<float>(theta_[b + i]);
    row[kStateSpeed] = static_cast<float>(v_[b + i]);
    row[kStateLife] = static_cast<float>(life_[b + i]);
    row[kStateAlive] = alive_[b + i] ? 1.0f : 0.0f;
  }
}

void UsvPursuit::DoResetEnv(int env, uint64_t seed) {
  // Draw order (documented in docs/usv_pursuit.md): the heading of every agent 0..P+E-1, then
  // for each evader its radius and its angle.
  Rng rng(seed);
  const int P = config_.num_pursuers;
  const std::size_t b = AgentIndex(env, 0);
  for (int i = 0; i < num_agents_; ++i) theta_[b + i] = WrapAngle(rng.Uniform(0.0, 2.0 * kPi));
  for (int k = 0; k < P; ++k) {
    const double angle = 2.0 * kPi * k / P;
    x_[b + k] = config_.pursuer_spawn_radius * std::cos(angle);
    y_[b + k] = config_.pursuer_spawn_radius * std::sin(angle);
    v_[b + k] = config_.pursuer_speed;
    life_[b + k] = config_.pursuer_life;
    alive_[b + k] = 1;
  }
  for (int j = P; j < num_agents_; ++j) {
    const double radius = rng.Uniform(config_.evader_spawn_radius_min, config_.evader_spawn_radius_max);
    const double angle = rng.Uniform(0.0, 2.0 * kPi);
    x_[b + j] = radius * std::cos(angle);
    y_[b + j] = radius * std::sin(angle);
    v_[b + j] = config_.evader_speed;
    life_[b + j] = config_.evader_life;
    alive_[b + j] = 1;
  }
  BeginEpisode(env);
}

void UsvPursuit::DoResetFromState(int env, const AgentStates& state) {
  const std::size_t b = AgentIndex(env, 0);
  for (int i = 0; i < num_agents_; ++i) {
    x_[b + i] = state.x[i];
    y_[b + i] = state.y[i];
    theta_[b + i] = WrapAngle(state.fields[kTheta][i]);
    v_[b + i] = state.fields[kSpeed][i];
    life_[b + i] = static_cast<int>(state.fields[kLife][i]);
    alive_[b + i] = state.alive[i] ? 1 : 0;
  }
  BeginEpisode(env);
}

void UsvPursuit::BeginEpisode(int env) {
  const std::size_t b = AgentIndex(env, 0);
  for (int i = 0; i < num_agents_; ++i) {
    cos_[b + i] = std::cos(theta_[b + i]);
    sin_[b + i] = std::sin(theta_[b + i]);
  }
  const int P = config_.num_pursuers, E = config_.num_evaders;
  std::fill_n(damaged_.begin() + static_cast<std::ptrdiff_t>(env) * P * E, P * E, 0);
  outcome_[env] = Outcome::kTimeout;
  WriteObservations(env, MutableObservations().data() + static_cast<std::size_t>(env) * P * obs_size_);
  std::copy_n(alive_.begin() + static_cast<std::ptrdiff_t>(b), P,
              MutableAlive().begin() + static_cast<std::ptrdiff_t>(env) * P);
}

void UsvPursuit::WriteObservations(int env, float* out) {
  const int P = config_.num_pursuers;
  const std::size_t b = AgentIndex(env, 0);
  const double* x = &x_[b];
  const double* y = &y_[b];
  const double inv_l = 1.0 / config_.area_half_width;
  const double range2 = config_.detection_range * config_.detection_range;
  double* key = &sort_key_[b];
  int* index = &sort_index_[b];
  for (int i = 0; i < P; ++i) {
    float* o = out + static_cast<std::size_t>(i) * obs_size_;
    if (!alive_[b + i]) {
      std::fill_n(o, obs_size_, 0.0f);
      continue;
    }
    o[0] = static_cast<float>(x[i] * inv_l);
    o[1] = static_cast<float>(y[i] * inv_l);
    o[2] = static_cast<float>(cos_[b + i]);
    o[3] = static_cast<float>(sin_[b + i]);
    o[4] = static_cast<float>(v_[b + i] / config_.evader_speed);
    o[5] = static_cast<float>(static_cast<double>(life_[b + i]) / config_.pursuer_life);
    o[6] = static_cast<float>(-x[i] * inv_l);
    o[7] = static_cast<float>(-y[i] * inv_l);
    o[8] = static_cast<float>(std::sqrt(x[i] * x[i] + y[i] * y[i]) * inv_l);
    const double xi = x[i], yi = y[i];
    float* slot = o + 9;
    // Two groups (other pursuers, then evaders): visible agents nearest first, ties by index
    // (insertion sort keeps index order among equal keys), then empty slots.
    for (int group = 0; group < 2; ++group) {
      const int first = group == 0 ? 0 : P;
      const int last = group == 0 ? P : num_agents_;
      const int slots = group == 0 ? P - 1 : num_agents_ - P;
      int count = 0;
      for (int j = first; j < last; ++j) {
        if (j == i || !alive_[b + j]) continue;
        const double dx = x[j] - xi, dy = y[j] - yi;
        const double d2 = dx * dx + dy * dy;
        if (d2 > range2) continue;
        int k = count++;
        while (k > 0 && key[k - 1] > d2) {
          key[k] = key[k - 1];
          index[k] = index[k - 1];
          --k;
        }
        key[k] = d2;
        index[k] = j;
      }
      for (int s = 0; s < count; ++s) {
        const int j = index[s];
        slot[0] = 1.0f;
        slot[1] = static_cast<float>((x[j] - xi) * inv_l);
        slot[2] = static_cast<float>((y[j] - yi) * inv_l);
        slot[3] = static_cast<float>(cos_[b + j]);
        slot[4] = static_cast<float>(sin_[b + j]);
        slot += 5;
      }
      std::fill_n(slot, 5 * (slots - count), 0.0f);
      slot += 5 * (slots - count);
    }
  }
}

void UsvPursuit::DoStep(std::span<const int32_t> actions, int begin, int end) {
  for (int e = begin; e < end; ++e) {
    StepGame(e, actions.data() + static_cast<std::size_t>(e) * config_.num_pursuers);
  }
}

void UsvPursuit::StepGame(int env, const int32_t* actions) {
  const int P = config_.num_pursuers, E = config_.num_evaders, A = num_agents_;
  const std::size_t b = AgentIndex(env, 0);
  double* x = &x_[b];
  double* y = &y_[b];
  double* theta = &theta_[b];
  double* c = &cos_[b];
  double* s = &sin_[b];
  const double* v = &v_[b];
  int32_t* life = &life_[b];
  uint8_t* alive = &alive_[b];
  uint8_t* alive_start = &alive_start_[b];
  uint8_t* collided = &collided_[b];
  uint8_t* in_range = &in_range_[static_cast<std::size_t>(env) * P * E];
  uint8_t* damaged = &damaged_[static_cast<std::size_t>(env) * P * E];
  float* obs = MutableObservations().data() + static_cast<std::size_t>(env) * P * obs_size_;
  const int step = EpisodeStep(env) + 1;  // the step being played, 1..max_steps

  EpisodeRecord* record = Recording() ? &MutableRecord(env) : nullptr;
  if (record) {
    record->Allocate(step, RecordingObservations());
    const std::size_t row = static_cast<std::size_t>(step - 1) * P;
    if (RecordingObservations()) {
      std::copy_n(obs, static_cast<std::size_t>(P) * obs_size_, record->observation.begin() + row * obs_size_);
    }
    for (int i = 0; i < P; ++i) record->action[row + i] = static_cast<int8_t>(alive[i] ? actions[i] : -1);
  }

  // 1. Heading control: the evaders' desired headings (the pursuers' turns are their actions).
  std::copy_n(alive, A, alive_start);
  double* desired = &desired_[static_cast<std::size_t>(env) * E];
  evader_behaviour_(View(env), desired);
  // 2. Kinematics with the heading held at the start of the step, then the turn. A pursuer's
  // turn is one of a few constants, so its cosine and sine are rotated by a precomputed rotation
  // instead of evaluated (the difference is rounding, ~1e-15 over an episode).
  const double dt = config_.dt;
  for (int i = 0; i < P; ++i) {
    if (!alive[i]) continue;
    x[i] += v[i] * c[i] * dt;
    y[i] += v[i] * s[i] * dt;
    const int a = actions[i];
    theta[i] = WrapAngle(theta[i] + action_turn_[a]);
    const double rc = action_cos_[a], rs = action_sin_[a];
    const double ci = c[i] * rc - s[i] * rs;
    s[i] = s[i] * rc + c[i] * rs;
    c[i] = ci;
  }
  for (int j = P; j < A; ++j) {
    if (!alive[j]) continue;
    x[j] += v[j] * c[j] * dt;
    y[j] += v[j] * s[j] * dt;
    const double turn = config_.Turn(desired[j - P] - theta[j]);
    theta[j] = WrapAngle(theta[j] + turn);
    ::sincos(theta[j], &s[j], &c[j]);
  }
  // 3. Island and boundary.
  const double island2 = config_.island_radius * config_.island_radius;
  const double half = config_.area_half_width;
  bool arrived = false;
  for (int i = 0; i < A; ++i) {
    collided[i] = 0;
    if (!alive[i]) continue;
    const bool on_island = x[i] * x[i] + y[i] * y[i] <= island2;
    if (i < P) {
      const bool outside = std::abs(x[i]) > half || std::abs(y[i]) > half;
      if (!on_island && !outside) continue;
      collided[i] = 1;
      life[i] = 0;
      alive[i] = 0;
      if (record) {
        record->events.push_back(
            Event{on_island ? usv::kIslandCollision : usv::kBoundaryExit, step, i, {}, {}});
      }
    } else if (on_island) {
      arrived = true;
      if (record) record->events.push_back(Event{usv::kArrival, step, i, {}, {}});
    }
  }
  // 4. Combat, simultaneous: count hits from the alive flags after movement, then apply them.
  const double attack2 = config_.attack_range * config_.attack_range;
  for (int i = 0; i < P; ++i) {
    for (int j = 0; j < E; ++j) {
      const int k = P + j;
      const double dx = x[k] - x[i], dy = y[k] - y[i];
      in_range[i * E + j] = alive[i] && alive[k] && dx * dx + dy * dy <= attack2;
    }
  }
  for (int j = 0; j < E; ++j) {
    int hits = 0;
    for (int i = 0; i < P; ++i) {
      hits += in_range[i * E + j];
      damaged[j * P + i] |= in_range[i * E + j];
    }
    life[P + j] -= hits;
  }
  if (config_.evaders_attack) {
    for (int i = 0; i < P; ++i) {
      int hits = 0;
      for (int j = 0; j < E; ++j) hits += in_range[i * E + j];
      life[i] -= hits;
    }
  }
  int kills = 0;
  for (int j = 0; j < E; ++j) {
    const int k = P + j;
    if (!alive[k] || life[k] > 0) continue;
    life[k] = 0;
    alive[k] = 0;
    ++kills;
    if (record) {
      Event event{usv::kEvaderKilled, step, k, {}, {}};
      for (int i = 0; i < P; ++i) {
        if (in_range[i * E + j]) event.others.push_back(i);
        if (damaged[j * P + i]) event.damaged_by.push_back(i);
      }
      record->events.push_back(std::move(event));
    }
  }
  for (int i = 0; i < P; ++i) {
    if (!alive[i] || life[i] > 0) continue;
    life[i] = 0;
    alive[i] = 0;
    if (record) {
      Event event{usv::kPursuerKilled, step, i, {}, {}};
      for (int j = 0; j < E; ++j) {
        if (in_range[i * E + j]) event.others.push_back(P + j);
      }
      record->events.push_back(std::move(event));
    }
  }
  // 5. Termination: an arrival is a loss even if the last evader died on the same step; the last
  // evader and the last pursuer dying together is a win.
  bool evaders_left = false, pursuers_left = false;
  for (int j = P; j < A; ++j) evaders_left |= alive[j] != 0;
  for (int i = 0; i < P; ++i) pursuers_left |= alive[i] != 0;
  bool done = true, truncated = false;
  double shared = kills * config_.reward_intercept;
  if (arrived) {
    outcome_[env] = Outcome::kLoss;
    shared += config_.reward_lose;
  } else if (!evaders_left) {
    outcome_[env] = Outcome::kWin;
    shared += config_.reward_win;
  } else if (!pursuers_left) {
    outcome_[env] = Outcome::kLoss;
    shared += config_.reward_lose;
  } else if (step >= config_.max_steps) {
    outcome_[env] = Outcome::kTimeout;
    truncated = true;
  } else {
    done = false;
  }

  float* reward = MutableRewards().data() + static_cast<std::size_t>(env) * P;
  uint8_t* agent_done = MutableAgentDone().data() + static_cast<std::size_t>(env) * P;
  uint8_t* alive_out = MutableAlive().data() + static_cast<std::size_t>(env) * P;
  for (int i = 0; i < P; ++i) {
    const bool acted = alive_start[i] != 0;
    reward[i] = acted ? static_cast<float>(shared + (collided[i] ? config_.reward_collision : 0.0)) : 0.0f;
    agent_done[i] = acted && (done || !alive[i]);
    alive_out[i] = alive[i];
  }
  MutableEpisodeDone()[env] = done;
  MutableTruncated()[env] = truncated;
  WriteObservations(env, obs);

  if (record) {
    const std::size_t row = static_cast<std::size_t>(step - 1) * P;
    std::copy_n(reward, P, record->reward.begin() + row);
    std::copy_n(in_range, P * E, record->flag_values[0].begin() + row * E);  // the one flag: in range
    AppendRecordState(env, *record, step);
  }
}

void UsvPursuit::AppendRecordState(int env, EpisodeRecord& record, int t) const {
  const std::size_t b = AgentIndex(env, 0);
  const std::size_t row = record.StateIndex(t, 0);
  for (int i = 0; i < num_agents_; ++i) {
    record.x[row + i] = static_cast<float>(x_[b + i]);
    record.y[row + i] = static_cast<float>(y_[b + i]);
    record.field_values[kTheta][row + i] = static_cast<float>(theta_[b + i]);
    record.field_values[kSpeed][row + i] = static_cast<float>(v_[b + i]);
    record.field_values[kLife][row + i] = static_cast<float>(life_[b + i]);
    record.alive[row + i] = alive_[b + i];
  }
}

void UsvPursuit::DoBeginRecord(int env, EpisodeRecord& record) const {
  record.num_learning = config_.num_pursuers;
  record.num_agents = num_agents_;
  record.obs_size = obs_size_;
  record.Allocate(0, RecordingObservations());
  // Room for the longest episode up front, so recording a step does not reallocate.
  const std::size_t states = static_cast<std::size_t>(config_.max_steps + 1) * num_agents_;
  const std::size_t steps = static_cast<std::size_t>(config_.max_steps) * config_.num_pursuers;
  for (auto* v : {&record.x, &record.y}) v->reserve(states);
  for (auto& v : record.field_values) v.reserve(states);
  record.alive.reserve(states);
  if (RecordingObservations()) record.observation.reserve(steps * obs_size_);
  record.action.reserve(steps);
  record.reward.reserve(steps);
  for (auto& v : record.flag_values) v.reserve(steps * config_.num_evaders);
  AppendRecordState(env, record, 0);
}

}  // namespace prefmarl::usv

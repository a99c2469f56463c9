// spread: cooperative navigation in the style of MPE's simple_spread. N agents (all learning) move
// on a plane by accelerating in one of four directions (or coasting) with damping, and share one
// reward: minus the sum over N landmarks of the distance to the nearest agent, minus a penalty
// per pair of agents that overlap. Rules, parameters and outcome: docs/spread.md.
//
// The landmarks are fixed by the parameters (landmark_seed), not drawn per episode as in MPE: a
// replay (ResetFromState) restores agents only, and the static scene that pictures draw is the
// environment's, not an episode's.
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/plugin.hpp"

namespace {

class Spread final : public prefmarl::Environment {
 public:
  // Positions in EnvironmentSpec::state_fields and ::event_kinds.
  static constexpr int kVx = 0, kVy = 1, kContacts = 2;
  static constexpr int32_t kCollision = 0;
  static constexpr int kNumFields = 3;

  explicit Spread(const prefmarl::Params& params)
      : agents_(static_cast<int>(params.GetInt("num_agents"))),
        radius_(params.GetDouble("agent_radius")),
        cover_distance_(params.GetDouble("cover_distance")),
        collision_penalty_(params.GetDouble("collision_penalty")),
        acceleration_(params.GetDouble("acceleration")),
        damping_(params.GetDouble("damping")),
        dt_(params.GetDouble("dt")) {
    const prefmarl::EnvironmentBatch batch = prefmarl::EnvironmentBatch::FromParams(params);
    prefmarl::EnvironmentSpec spec;
    spec.num_envs = batch.num_envs;
    spec.num_learning = agents_;
    spec.num_agents = agents_;  // no opponents: every agent learns
    // Own velocity, own position, each landmark's offset, each other agent's offset (as MPE).
    spec.obs_size = 4 + 2 * agents_ + 2 * (agents_ - 1);
    spec.num_actions = 5;  // coast, +x, -x, +y, -y
    spec.max_steps = static_cast<int>(params.GetInt("max_steps"));
    spec.event_kinds = {"collision"};
    // contacts: how many other agents this one overlaps in this state (a count, derived from the
    // positions, so a replayed state needs none given).
    spec.state_fields = {{"vx", prefmarl::FieldType::kReal},
                         {"vy", prefmarl::FieldType::kReal},
                         {"contacts", prefmarl::FieldType::kCount}};
    // No pair flags: they pair a learning agent with a non-learning one, and there are none.
    InitBatch(spec);
    SetNumThreads(batch.num_threads);
    PlaceLandmarks(static_cast<uint64_t>(params.GetInt("landmark_seed")), params.GetDouble("landmark_half_width"));
    const std::size_t slots = static_cast<std::size_t>(spec.num_envs) * agents_;
    x_.assign(slots, 0.0);
    y_.assign(slots, 0.0);
    vx_.assign(slots, 0.0);
    vy_.assign(slots, 0.0);
    contacts_.assign(slots, 0);
  }

  static prefmarl::ParamSpecs Parameters() {
    prefmarl::ParamSpecs specs = {
        prefmarl::ParamSpec::Int("num_agents", 3, "agents per game, and as many landmarks").Range(2, 8),
        prefmarl::ParamSpec::Int("max_steps", 25, "steps of every episode").Positive(),
        prefmarl::ParamSpec::Double("agent_radius", 0.15, "an agent's radius; two agents closer than twice it collide")
            .Positive(),
        prefmarl::ParamSpec::Double("cover_distance", 0.2, "an agent this close to a landmark covers it (success)")
            .Positive(),
        prefmarl::ParamSpec::Double("collision_penalty", 1.0, "subtracted from the shared reward per colliding pair")
            .NonNegative(),
        prefmarl::ParamSpec::Double("acceleration", 5.0, "an action's acceleration, units/s^2").Positive(),
        prefmarl::ParamSpec::Double("damping", 0.25, "fraction of the velocity lost every step").Range(0.0, 1.0),
        prefmarl::ParamSpec::Double("dt", 0.1, "seconds per step").Positive(),
        prefmarl::ParamSpec::Int("landmark_seed", 1, "seed of the landmark layout (fixed for the environment)")
            .NonNegative(),
        prefmarl::ParamSpec::Double("landmark_half_width", 0.8, "landmarks lie in [-w, w]^2; agents start in [-1, 1]^2")
            .Positive()};
    for (prefmarl::ParamSpec& spec : prefmarl::EnvironmentBatch::Specs()) specs.push_back(std::move(spec));
    return specs;
  }

  prefmarl::AgentStates State(int env) const override {
    prefmarl::AgentStates state;
    state.Resize(agents_, kNumFields);
    for (int a = 0; a < agents_; ++a) {
      const std::size_t k = Index(env, a);
      state.x[a] = x_[k];
      state.y[a] = y_[k];
      state.fields[kVx][a] = vx_[k];
      state.fields[kVy][a] = vy_[k];
      state.fields[kContacts][a] = contacts_[k];
      state.alive[a] = 1;
    }
    return state;
  }

 protected:
  // Agents start at rest anywhere in [-1, 1]^2, from `seed` only.
  void DoResetEnv(int env, uint64_t seed) override {
    prefmarl::Rng rng(seed);
    for (int a = 0; a < agents_; ++a) {
      const std::size_t k = Index(env, a);
      x_[k] = rng.Uniform(-1.0, 1.0);
      y_[k] = rng.Uniform(-1.0, 1.0);
      vx_[k] = vy_[k] = 0.0;
    }
    CountContacts(env, 0, nullptr);
    Observe(env);
  }

  // Positions and velocities from the state (contacts are recomputed); every agent is alive.
  void DoResetFromState(int env, const prefmarl::AgentStates& state) override {
    for (int a = 0; a < agents_; ++a) {
      const std::size_t k = Index(env, a);
      x_[k] = state.x[a];
      y_[k] = state.y[a];
      vx_[k] = state.fields[kVx][a];
      vy_[k] = state.fields[kVy][a];
    }
    CountContacts(env, 0, nullptr);
    Observe(env);
  }

  void DoStep(std::span<const int32_t> actions, int begin, int end) override {
    static constexpr double kUx[] = {0, 1, -1, 0, 0}, kUy[] = {0, 0, 0, 1, -1};
    const int N = agents_;
    for (int env = begin; env < end; ++env) {
      const int step = EpisodeStep(env) + 1;  // the step being played, 1..max_steps
      const std::size_t slot = static_cast<std::size_t>(env) * N;
      prefmarl::EpisodeRecord* record = Recording() ? &MutableRecord(env) : nullptr;
      if (record) {  // the observations and actions of state step-1
        record->Allocate(step, RecordingObservations());
        const std::size_t row = static_cast<std::size_t>(step - 1) * N;
        if (RecordingObservations()) {
          const float* obs = Observations().data() + slot * Spec().obs_size;
          std::copy_n(obs, static_cast<std::size_t>(N) * Spec().obs_size, record->observation.begin() + row * Spec().obs_size);
        }
        for (int i = 0; i < N; ++i) record->action[row + i] = static_cast<int8_t>(actions[slot + i]);
      }
      // MPE's integration: damp, accelerate, then move with the new velocity.
      for (int i = 0; i < N; ++i) {
        const std::size_t k = slot + i;
        vx_[k] = vx_[k] * (1.0 - damping_) + kUx[actions[k]] * acceleration_ * dt_;
        vy_[k] = vy_[k] * (1.0 - damping_) + kUy[actions[k]] * acceleration_ * dt_;
        x_[k] += vx_[k] * dt_;
        y_[k] += vy_[k] * dt_;
      }
      const int colliding_pairs = CountContacts(env, step, record);
      const float reward = static_cast<float>(-CoverDistance(env) - collision_penalty_ * colliding_pairs);
      float* rewards = MutableRewards().data() + slot;
      std::fill_n(rewards, N, reward);
      const bool ended = step == Spec().max_steps;
      MutableEpisodeDone()[env] = ended;
      MutableTruncated()[env] = 0;  // every episode ends in a win or a loss at max_steps
      std::fill_n(MutableAgentDone().data() + slot, N, static_cast<uint8_t>(ended));
      Observe(env);
      if (record) {
        std::fill_n(record->reward.begin() + static_cast<std::ptrdiff_t>((step - 1) * N), N, reward);
        WriteRecordState(env, *record, step);
      }
    }
  }

  prefmarl::Outcome DoOutcome(int env) const override {
    return AllCovered(env) ? prefmarl::Outcome::kWin : prefmarl::Outcome::kLoss;
  }

  void DoBeginRecord(int env, prefmarl::EpisodeRecord& record) const override {
    record.num_learning = agents_;
    record.num_agents = agents_;
    record.obs_size = Spec().obs_size;
    record.num_actions = Spec().num_actions;
    record.Allocate(0, RecordingObservations());
    WriteRecordState(env, record, 0);
  }

  void DoWriteState(int env, float* rows) const override {
    const int width = prefmarl::StateRowWidth(Spec());
    for (int a = 0; a < agents_; ++a) {
      const std::size_t k = Index(env, a);
      float* row = rows + static_cast<std::size_t>(a) * width;
      row[prefmarl::kStateRowX] = static_cast<float>(x_[k]);
      row[prefmarl::kStateRowY] = static_cast<float>(y_[k]);
      row[prefmarl::kStateRowFirstField + kVx] = static_cast<float>(vx_[k]);
      row[prefmarl::kStateRowFirstField + kVy] = static_cast<float>(vy_[k]);
      row[prefmarl::kStateRowFirstField + kContacts] = static_cast<float>(contacts_[k]);
      row[prefmarl::StateRowAlive(Spec())] = 1.0f;
    }
  }

  // Each landmark as a region of radius cover_distance: an agent inside covers it.
  prefmarl::Scene DoStaticScene() const override {
    prefmarl::Scene scene;
    for (int l = 0; l < agents_; ++l) {
      scene.push_back(prefmarl::SceneShape::Circle(prefmarl::SceneShape::Role::kRegion, "landmark-" + std::to_string(l),
                                                   "landmark " + std::to_string(l), landmark_x_[l], landmark_y_[l],
                                                   cover_distance_));
    }
    return scene;
  }

 private:
  std::size_t Index(int env, int agent) const { return static_cast<std::size_t>(env) * agents_ + agent; }

  // Landmarks uniform in [-w, w]^2 from `seed`, redrawn while two are closer than 3 agent radii,
  // so that every layout can be covered without a collision.
  void PlaceLandmarks(uint64_t seed, double half_width) {
    prefmarl::Rng rng(seed);
    landmark_x_.assign(agents_, 0.0);
    landmark_y_.assign(agents_, 0.0);
    for (int l = 0; l < agents_; ++l) {
      for (int attempt = 0; attempt < 1000; ++attempt) {
        landmark_x_[l] = rng.Uniform(-half_width, half_width);
        landmark_y_[l] = rng.Uniform(-half_width, half_width);
        bool apart = true;
        for (int m = 0; m < l; ++m) {
          apart = apart && std::hypot(landmark_x_[l] - landmark_x_[m], landmark_y_[l] - landmark_y_[m]) >= 3.0 * radius_;
        }
        if (apart) break;
      }
    }
  }

  // Sum over landmarks of the distance to the nearest agent.
  double CoverDistance(int env) const {
    double total = 0.0;
    for (int l = 0; l < agents_; ++l) total += NearestAgentDistance(env, l);
    return total;
  }
  double NearestAgentDistance(int env, int landmark) const {
    double nearest = INFINITY;
    for (int a = 0; a < agents_; ++a) {
      const std::size_t k = Index(env, a);
      nearest = std::min(nearest, std::hypot(x_[k] - landmark_x_[landmark], y_[k] - landmark_y_[landmark]));
    }
    return nearest;
  }
  bool AllCovered(int env) const {
    for (int l = 0; l < agents_; ++l) {
      if (NearestAgentDistance(env, l) > cover_distance_) return false;
    }
    return true;
  }

  // Sets every agent's contacts (others closer than two radii) and returns the number of
  // overlapping pairs; with a record, adds a collision event for each agent of each pair on `step`.
  int CountContacts(int env, int step, prefmarl::EpisodeRecord* record) {
    const std::size_t slot = static_cast<std::size_t>(env) * agents_;
    std::fill_n(contacts_.begin() + static_cast<std::ptrdiff_t>(slot), agents_, 0);
    int pairs = 0;
    for (int i = 0; i < agents_; ++i) {
      for (int j = i + 1; j < agents_; ++j) {
        if (std::hypot(x_[slot + i] - x_[slot + j], y_[slot + i] - y_[slot + j]) >= 2.0 * radius_) continue;
        ++pairs;
        ++contacts_[slot + i];
        ++contacts_[slot + j];
        if (record) {
          record->events.push_back({kCollision, step, i, {j}, {}});
          record->events.push_back({kCollision, step, j, {i}, {}});
        }
      }
    }
    return pairs;
  }

  void Observe(int env) {
    const int obs_size = Spec().obs_size;
    for (int i = 0; i < agents_; ++i) {
      const std::size_t k = Index(env, i);
      float* obs = MutableObservations().data() + k * obs_size;
      MutableAlive()[k] = 1;
      int o = 0;
      obs[o++] = static_cast<float>(vx_[k]);
      obs[o++] = static_cast<float>(vy_[k]);
      obs[o++] = static_cast<float>(x_[k]);
      obs[o++] = static_cast<float>(y_[k]);
      for (int l = 0; l < agents_; ++l) {
        obs[o++] = static_cast<float>(landmark_x_[l] - x_[k]);
        obs[o++] = static_cast<float>(landmark_y_[l] - y_[k]);
      }
      for (int j = 0; j < agents_; ++j) {
        if (j == i) continue;
        obs[o++] = static_cast<float>(x_[Index(env, j)] - x_[k]);
        obs[o++] = static_cast<float>(y_[Index(env, j)] - y_[k]);
      }
    }
  }

  void WriteRecordState(int env, prefmarl::EpisodeRecord& record, int t) const {
    for (int a = 0; a < agents_; ++a) {
      const std::size_t row = record.StateIndex(t, a), k = Index(env, a);
      record.x[row] = static_cast<float>(x_[k]);
      record.y[row] = static_cast<float>(y_[k]);
      record.field_values[kVx][row] = static_cast<float>(vx_[k]);
      record.field_values[kVy][row] = static_cast<float>(vy_[k]);
      record.field_values[kContacts][row] = static_cast<float>(contacts_[k]);
      record.alive[row] = 1;
    }
  }

  int agents_;
  double radius_, cover_distance_, collision_penalty_, acceleration_, damping_, dt_;
  std::vector<double> landmark_x_, landmark_y_;
  // [env][agent]: the state of every game.
  std::vector<double> x_, y_, vx_, vy_;
  std::vector<int> contacts_;
};

}  // namespace

PREFMARL_PLUGIN("spread") {
  registrar.Add<prefmarl::Environment>("spread", "Cooperative navigation: agents spread out to cover landmarks (MPE simple_spread)",
                                       Spread::Parameters(),
                                       [](const prefmarl::Params& p) { return std::make_unique<Spread>(p); });
}

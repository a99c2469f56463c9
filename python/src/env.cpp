// The batched environment: numpy views of the environment's own buffers, stepped with the GIL
// released.

#include <algorithm>
#include <optional>
#include <limits>

#include "bindings.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/render.hpp"

namespace prefmarl::python {
namespace {

std::string ShapeText(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < array.ndim(); ++d) {
    text += (d ? ", " : "") + std::to_string(array.shape(d));
  }
  return text + (array.ndim() == 1 ? ",)" : ")");
}

// Gymnasium's split of a final transition: by the time limit (truncated) or not (terminated).
void SplitFinalTransitions(PyEnvironment& e) {
  const auto& spec = e.env->Spec();
  const auto agent_done = e.env->AgentDone();
  const auto truncated = e.env->Truncated();
  for (int g = 0; g < spec.num_envs; ++g) {
    for (int i = 0; i < spec.num_learning; ++i) {
      const std::size_t k = static_cast<std::size_t>(g) * spec.num_learning + i;
      e.terminations[k] = agent_done[k] && !truncated[g];
      e.truncations[k] = agent_done[k] && truncated[g];
    }
  }
}

PyEnvironment& Env(const py::object& self) { return self.cast<PyEnvironment&>(); }

py::ssize_t N(const PyEnvironment& e) { return e.env->Spec().num_envs; }
py::ssize_t P(const PyEnvironment& e) { return e.env->Spec().num_learning; }

// Views of the environment's buffers: per learning agent, per agent with its observation, per game,
// per agent of the game with its state fields.
py::array PerLearningAgent(const py::object& self, std::span<const uint8_t> (Environment::*buffer)() const) {
  auto& e = Env(self);
  return BoolView({N(e), P(e)}, ((*e.env).*buffer)().data(), self);
}
py::array PerGame(const py::object& self, std::span<const uint8_t> (Environment::*buffer)() const) {
  auto& e = Env(self);
  return BoolView({N(e)}, ((*e.env).*buffer)().data(), self);
}
py::array PerObservation(const py::object& self, std::span<const float> (Environment::*buffer)() const) {
  auto& e = Env(self);
  return View({N(e), P(e), e.env->Spec().obs_size}, ((*e.env).*buffer)().data(), self);
}
py::array PerStateRow(const py::object& self, std::span<const float> (Environment::*buffer)() const) {
  auto& e = Env(self);
  return View({N(e), e.env->Spec().num_agents, StateRowWidth(e.env->Spec())}, ((*e.env).*buffer)().data(), self);
}

py::array Observations(const py::object& self) { return PerObservation(self, &Environment::Observations); }
py::array Rewards(const py::object& self) {
  auto& e = Env(self);
  return View({N(e), P(e)}, e.env->Rewards().data(), self);
}
py::array Terminations(const py::object& self) {
  auto& e = Env(self);
  return BoolView({N(e), P(e)}, e.terminations.data(), self);
}
py::array Truncations(const py::object& self) {
  auto& e = Env(self);
  return BoolView({N(e), P(e)}, e.truncations.data(), self);
}
py::array Alive(const py::object& self) { return PerLearningAgent(self, &Environment::Alive); }

void RequireReset(const PyEnvironment& e) {
  if (!e.reset_done) throw Error("environment '" + e.env->ComponentName() + "': call reset() before step()");
}

// One game's state rows (StateRows() or FinalStateRows()) as an episode of no steps, for a picture.
EpisodeRecord StateRecord(const Environment& env, int game, std::span<const float> rows) {
  const auto& spec = env.Spec();
  EpisodeRecord record;
  record.id = env.EpisodeId(game);
  record.seed = env.EpisodeSeed(game);
  record.num_learning = spec.num_learning;
  record.num_agents = spec.num_agents;
  record.obs_size = spec.obs_size;
  record.num_actions = spec.num_actions;
  record.environment = env.ComponentName();
  record.params_yaml = env.ResolvedParams().ToYamlString();
  record.state_fields = spec.state_fields;
  record.pair_flags = spec.pair_flags;
  record.Allocate(0, false);
  const int width = StateRowWidth(spec);
  const float* row = rows.data() + static_cast<std::size_t>(game) * spec.num_agents * width;
  for (int a = 0; a < spec.num_agents; ++a, row += width) {
    record.x[a] = row[kStateRowX];
    record.y[a] = row[kStateRowY];
    for (std::size_t f = 0; f < spec.state_fields.size(); ++f) record.field_values[f][a] = row[kStateRowFirstField + f];
    record.alive[a] = row[StateRowAlive(spec)] != 0.0f;
  }
  return record;
}

int CheckedGame(const PyEnvironment& e, int game) {
  if (game < 0 || game >= e.env->Spec().num_envs) {
    throw ConfigError("environment '" + e.env->ComponentName() + "': game " + std::to_string(game) +
                      " is outside [0, " + std::to_string(e.env->Spec().num_envs) + ")");
  }
  return game;
}

}  // namespace

std::span<const int32_t> ActionsFromPython(PyEnvironment& e, const py::array& actions) {
  const auto& spec = e.env->Spec();
  const std::string where = "environment '" + e.env->ComponentName() + "': actions";
  const char kind = actions.dtype().kind();
  if (kind != 'i' && kind != 'u') {
    throw ConfigError(where + " must be an integer array (int32), got dtype " +
                      py::str(actions.dtype()).cast<std::string>());
  }
  if (actions.ndim() != 2 || actions.shape(0) != spec.num_envs || actions.shape(1) != spec.num_learning) {
    throw ConfigError(where + " must have shape (" + std::to_string(spec.num_envs) + ", " +
                      std::to_string(spec.num_learning) + ") (games, learning agents), got " + ShapeText(actions));
  }
  const std::size_t count = static_cast<std::size_t>(spec.num_envs) * spec.num_learning;
  if (actions.dtype().is(py::dtype::of<int32_t>()) && (actions.flags() & py::array::c_style)) {
    return {static_cast<const int32_t*>(actions.data()), count};
  }
  // Another integer type: through int64 exactly, and a value beyond int32 clamped to one that is
  // just as far outside the action set, so Step() refuses it as it is.
  const auto as_int64 = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(actions);
  if (!as_int64) throw py::error_already_set();
  e.converted_actions.resize(count);
  const int64_t* values = as_int64.data();
  for (std::size_t k = 0; k < count; ++k) {
    e.converted_actions[k] = static_cast<int32_t>(std::clamp<int64_t>(values[k], std::numeric_limits<int32_t>::min(),
                                                                      std::numeric_limits<int32_t>::max()));
  }
  return e.converted_actions;
}

void BindEnvironment(py::module_& m) {
  py::class_<PyEnvironment, std::shared_ptr<PyEnvironment>>(m, "Environment", R"doc(
A batch of games stepped together (environment.hpp). Observations, rewards, terminations,
truncations and the alive mask are read-only numpy arrays over the environment's own buffers:
the same memory on every step, overwritten by the next reset() or step().)doc")
      .def_property_readonly("name", [](const PyEnvironment& e) { return e.env->ComponentName(); })
      .def_property_readonly("params", [](const PyEnvironment& e) {
        return ParamsToPython(e.env->ResolvedParams(), LoadedRegistry().Find("environment", e.env->ComponentName()).params);
      })
      .def_property_readonly("num_envs", [](const PyEnvironment& e) { return e.env->Spec().num_envs; })
      .def_property_readonly("num_learning", [](const PyEnvironment& e) { return e.env->Spec().num_learning; })
      .def_property_readonly("num_agents", [](const PyEnvironment& e) { return e.env->Spec().num_agents; })
      .def_property_readonly("obs_size", [](const PyEnvironment& e) { return e.env->Spec().obs_size; })
      .def_property_readonly("num_actions", [](const PyEnvironment& e) { return e.env->Spec().num_actions; })
      .def_property_readonly("max_steps", [](const PyEnvironment& e) { return e.env->Spec().max_steps; })
      .def_property_readonly(
          "learning_agent", [](const PyEnvironment& e) { return e.env->Style().learning_agent; },
          "the environment's word for its learning agents in pictures (usv_pursuit: \"pursuer\")")
      .def_property_readonly("seed", [](const PyEnvironment& e) { return e.seed; })
      .def(
          "reset",
          [](const py::object& self, std::optional<uint64_t> seed, int64_t first_episode) {
            auto& e = Env(self);
            if (seed) e.seed = *seed;
            if (first_episode < 0) {
              throw ConfigError("environment '" + e.env->ComponentName() + "': first_episode must be >= 0, got " +
                                std::to_string(first_episode));
            }
            {
              py::gil_scoped_release release;
              e.env->Reset(e.seed, first_episode);
            }
            std::fill(e.terminations.begin(), e.terminations.end(), 0);
            std::fill(e.truncations.begin(), e.truncations.end(), 0);
            e.reset_done = true;
            return Observations(self);
          },
          py::arg("seed") = py::none(), py::arg("first_episode") = 0,
          "Starts episodes first_episode.. (one per game) from `seed` (default: the last seed given); returns the observations.")
      .def(
          "step",
          [](const py::object& self, const py::array& actions) {
            auto& e = Env(self);
            RequireReset(e);
            const std::span<const int32_t> applied = ActionsFromPython(e, actions);
            {
              py::gil_scoped_release release;
              e.env->Step(applied);
              SplitFinalTransitions(e);
              e.last_actions.assign(applied.begin(), applied.end());
            }
            return py::make_tuple(Observations(self), Rewards(self), Terminations(self), Truncations(self), Alive(self));
          },
          py::arg("actions"), R"doc(
Advances every game by one step; `actions` is an int array of shape (num_envs, num_learning) with
entries in [0, num_actions) for alive agents (others are ignored). Returns (observations, rewards,
terminations, truncations, alive). Games whose episode ended start their next one at once:
final_observations then holds the finished episode's last observation.)doc")
      .def_property_readonly("observations", &Observations, "(num_envs, num_learning, obs_size) float32")
      .def_property_readonly("rewards", &Rewards, "(num_envs, num_learning) float32: the last step's rewards")
      .def_property_readonly("terminations", &Terminations,
                             "(num_envs, num_learning) bool: the last step was the agent's final one, not by the time limit")
      .def_property_readonly("truncations", &Truncations,
                             "(num_envs, num_learning) bool: the last step was the agent's final one, by the time limit")
      .def_property_readonly("alive", &Alive, "(num_envs, num_learning) bool: acts on the next step")
      .def_property_readonly(
          "agent_done", [](const py::object& self) { return PerLearningAgent(self, &Environment::AgentDone); },
          "(num_envs, num_learning) bool: the last step was the agent's final transition")
      .def_property_readonly(
          "episode_done", [](const py::object& self) { return PerGame(self, &Environment::EpisodeDone); },
          "(num_envs,) bool: the game's episode ended on the last step")
      .def_property_readonly(
          "episode_truncated", [](const py::object& self) { return PerGame(self, &Environment::Truncated); },
          "(num_envs,) bool: the game's episode ended by the time limit on the last step")
      .def_property_readonly(
          "final_observations", [](const py::object& self) { return PerObservation(self, &Environment::FinalObservations); },
          "(num_envs, num_learning, obs_size) float32: after the final step of the episodes that just ended")
      .def_property_readonly(
          "states", [](const py::object& self) { return PerStateRow(self, &Environment::StateRows); },
          "(num_envs, num_agents, 3 + F) float32: x, y, the F declared state fields (state_columns), alive of every agent now")
      .def_property_readonly(
          "final_states", [](const py::object& self) { return PerStateRow(self, &Environment::FinalStateRows); },
          "(num_envs, num_agents, 3 + F) float32: the state after the final step of the episodes that just ended")
      .def_property_readonly(
          "state_columns",
          [](const PyEnvironment& e) {
            std::vector<std::string> columns = {"x", "y"};
            for (const StateFieldSpec& field : e.env->Spec().state_fields) columns.push_back(field.name);
            columns.push_back("alive");
            return columns;
          },
          "The names of the columns of `states`: x, y, the declared state fields, alive")
      .def(
          "episode_ids",
          [](const PyEnvironment& e) {
            py::array_t<int64_t> out(N(e));
            for (int g = 0; g < N(e); ++g) out.mutable_at(g) = e.env->EpisodeId(g);
            return out;
          },
          "The number of the episode each game plays now.")
      .def(
          "episode_steps",
          [](const PyEnvironment& e) {
            py::array_t<int32_t> out(N(e));
            for (int g = 0; g < N(e); ++g) out.mutable_at(g) = e.env->EpisodeStep(g);
            return out;
          },
          "Steps each game has played in its current episode.")
      .def(
          "last_episode",
          [](const PyEnvironment& e, int game) {
            const EpisodeSummary& s = e.env->LastEpisode(CheckedGame(e, game));
            py::dict out;
            out["id"] = s.id;
            out["seed"] = s.seed;
            out["length"] = s.length;
            out["outcome"] = ToString(s.outcome);
            out["success"] = IsSuccess(s.outcome);
            out["mean_return"] = s.mean_return;
            return out;
          },
          py::arg("game"), "The summary of the episode game `game` finished last (id -1 before any).")
      .def(
          "record",
          [](PyEnvironment& e, bool with_observations) {
            PyEnvironment* target = &e;
            e.env->SetRecorder([target](EpisodeRecord&& record) { target->finished.push_back(std::move(record)); },
                               with_observations);
          },
          py::arg("with_observations") = true,
          "Records the episodes that start from the next reset() on; take them with take_episodes().")
      .def(
          "stop_recording", [](PyEnvironment& e) { e.env->SetRecorder({}); }, "Stops recording.")
      .def(
          "take_episodes",
          [](PyEnvironment& e) {
            std::vector<std::shared_ptr<PyEpisode>> out;
            out.reserve(e.finished.size());
            for (auto& record : e.finished) out.push_back(std::make_shared<PyEpisode>(PyEpisode{std::move(record), ""}));
            e.finished.clear();
            return out;
          },
          "The episodes recorded since the last call, in the order they ended.")
      .def(
          "render",
          [](const PyEnvironment& e, int game, bool final, int size_px) {
            RenderOptions options;
            options.size_px = size_px;
            options.style = e.env->Style();
            const EpisodeRecord record =
                StateRecord(*e.env, CheckedGame(e, game), final ? e.env->FinalStateRows() : e.env->StateRows());
            return RenderEpisodeSvg(record, e.env->StaticScene(), {}, options);
          },
          py::arg("game") = 0, py::arg("final") = false, py::arg("size_px") = 900,
          "An SVG picture of game `game` now, or with `final` of the state its last episode ended in.");

  m.def(
      "make_env",
      [](const std::string& name, std::optional<int> num_envs, uint64_t seed, const py::object& params,
         std::optional<int> num_threads) {
        const YAML::Node given = ParamsFromPython(params, "environment '" + name + "'");
        EnvironmentBatch batch = EnvironmentBatch::FromYaml(given, EnvironmentBatch{}, "environment '" + name + "' params");
        if (num_envs) batch.num_envs = *num_envs;
        if (num_threads) batch.num_threads = *num_threads;
        auto e = std::make_shared<PyEnvironment>();
        e->env = CreateEnvironment(LoadedRegistry(), name, given, batch);
        e->seed = seed;
        const std::size_t agents = static_cast<std::size_t>(batch.num_envs) * e->env->Spec().num_learning;
        e->terminations.assign(agents, 0);
        e->truncations.assign(agents, 0);
        e->converted_actions.reserve(agents);
        e->last_actions.reserve(agents);
        return e;
      },
      py::arg("name"), py::arg("num_envs") = py::none(), py::arg("seed") = 0, py::arg("params") = py::none(),
      py::arg("num_threads") = py::none(), R"doc(
Creates environment `name` with `params` (a dict, validated as the CLI validates --set) as a batch
of `num_envs` games (default: the params' num_envs, else 1) on `num_threads` threads (0: the
process's share of the cores); reset() then starts from `seed`.)doc");
}

}  // namespace prefmarl::python

// Policies, rollouts, reward models (offline scores, the online path) and fitting one.
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "bindings.hpp"
#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/reward/reward_training.hpp"
#include "prefmarl/stages/rollout.hpp"
#include "prefmarl/stages/stage_commands.hpp"

namespace prefmarl::python {
namespace {

py::object JsonToPython(const nlohmann::ordered_json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// A batch of observations in the shape of an environment, for a policy to act on without a
// game: the policy reads its observations, alive mask and action streams; it has no state to
// step or draw.
class ObservationBatch final : public Environment {
 public:
  ObservationBatch(const EnvironmentSpec& spec, uint64_t seed) {
    InitBatch(spec);
    SetIdentity(kInterfaceName, "observations", Params());
    Reset(seed);
  }
  void Set(const float* observations, const uint8_t* alive) {
    std::copy_n(observations, MutableObservations().size(), MutableObservations().begin());
    std::copy_n(alive, MutableAlive().size(), MutableAlive().begin());
  }
  AgentStates State(int) const override {
    AgentStates states;
    states.Resize(Spec().num_agents, static_cast<int>(Spec().state_fields.size()));
    return states;
  }

 protected:
  void DoResetEnv(int, uint64_t) override {}
  void DoResetFromState(int, const AgentStates&) override {}
  void DoStep(std::span<const int32_t>, int, int) override {
    throw Error("a batch of observations is not a game: it cannot be stepped");
  }
  Outcome DoOutcome(int) const override { return Outcome::kTimeout; }
  void DoBeginRecord(int, EpisodeRecord&) const override {}
};

struct PyPolicy {
  std::shared_ptr<Policy> policy;
  // For act() on observations: the last batch's shape, and its action streams, kept across calls.
  std::unique_ptr<ObservationBatch> batch;
};

py::array_t<int32_t> ActOnEnvironment(PyPolicy& p, Environment& env, bool greedy) {
  const auto& spec = env.Spec();
  py::array_t<int32_t> actions({spec.num_envs, spec.num_learning});
  const std::span<int32_t> out(actions.mutable_data(), static_cast<std::size_t>(actions.size()));
  {
    py::gil_scoped_release release;
    p.policy->Act(env, greedy, out);
  }
  return actions;
}

py::array_t<int32_t> ActOnObservations(PyPolicy& p, const py::array& given, const py::object& alive_given, bool greedy,
                                       std::optional<int> num_actions, std::optional<uint64_t> seed) {
  const std::string where = "policy '" + p.policy->ComponentName() + "': act()";
  const auto observations = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(given);
  if (!observations || observations.ndim() != 3) {
    throw ConfigError(where + ": observations must be a float array of shape (games, learning agents, obs_size)");
  }
  EnvironmentSpec spec;
  spec.num_envs = static_cast<int>(observations.shape(0));
  spec.num_learning = spec.num_agents = static_cast<int>(observations.shape(1));
  spec.obs_size = static_cast<int>(observations.shape(2));
  spec.max_steps = 1;
  const Params& params = p.policy->ResolvedParams();
  if (num_actions) {
    spec.num_actions = *num_actions;
  } else if (params.Has("num_actions")) {
    spec.num_actions = static_cast<int>(params.GetInt("num_actions"));
  } else {
    throw ConfigError(where + ": pass num_actions (the policy does not say how many actions it chooses from)");
  }
  std::vector<uint8_t> alive(static_cast<std::size_t>(spec.num_envs) * spec.num_learning, 1);
  if (!alive_given.is_none()) {
    const auto mask = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(alive_given);
    if (!mask || mask.ndim() != 2 || mask.shape(0) != spec.num_envs || mask.shape(1) != spec.num_learning) {
      throw ConfigError(where + ": alive must be a bool array of shape (" + std::to_string(spec.num_envs) + ", " +
                        std::to_string(spec.num_learning) + ")");
    }
    for (std::size_t k = 0; k < alive.size(); ++k) alive[k] = mask.data()[k] != 0;
  }
  const auto& held = p.batch ? p.batch->Spec() : EnvironmentSpec{};
  if (!p.batch || seed || held.num_envs != spec.num_envs || held.num_learning != spec.num_learning ||
      held.obs_size != spec.obs_size || held.num_actions != spec.num_actions) {
    p.batch = std::make_unique<ObservationBatch>(spec, seed.value_or(0));
  }
  p.batch->Set(observations.data(), alive.data());
  return ActOnEnvironment(p, *p.batch, greedy);
}

struct PyRewardModel {
  std::shared_ptr<RewardModel> model;
  std::string path;
};

// key=value items as `--set` takes them, from a dict of parameters.
std::vector<std::string> OverridesFromPython(const py::object& params, const std::string& where) {
  std::vector<std::string> overrides;
  for (const auto& item : ParamsFromPython(params, where)) {
    YAML::Emitter value;
    value << YAML::Flow << item.second;
    overrides.push_back(item.first.as<std::string>() + "=" + value.c_str());
  }
  return overrides;
}

// Every float dataset under `group` into `out`, named by its path with '.' between the parts.
void ReadParameterTree(const h5::Group& group, const std::string& prefix, py::dict& out) {
  for (const auto& child : group.Children()) {
    H5O_info_t info;
    if (H5Oget_info_by_name2(group.id(), child.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
      throw FileError(group.Where(child) + ": cannot inspect");
    }
    if (info.type == H5O_TYPE_GROUP) {
      ReadParameterTree(group.OpenGroup(child), prefix + child + ".", out);
    } else if (info.type == H5O_TYPE_DATASET) {
      std::vector<uint64_t> shape;
      const std::vector<float> values = group.Read<float>(child, &shape);
      // A bias is stored as one row; PyTorch's is a vector.
      const bool bias = child.size() >= 4 && child.compare(child.size() - 4, 4, "bias") == 0;
      if (bias && shape.size() == 2 && shape[0] == 1) shape = {shape[1]};
      out[py::str(prefix + child)] = py::array_t<float>(std::vector<py::ssize_t>(shape.begin(), shape.end()), values.data());
    }
  }
}

// The state a policy saves in a checkpoint (Policy::SaveState), read back as arrays: written to a
// temporary HDF5 file, since the state is defined by what the policy writes there.
py::dict PolicyWeights(const Policy& policy) {
  static std::atomic<int> counter{0};
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("prefmarl_policy_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + ".h5");
  struct Removal {
    const std::filesystem::path& path;
    ~Removal() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  } removal{path};
  {
    h5::File file = h5::File::Create(path.string());
    policy.SaveState(file.Root());
    file.Commit();
  }
  const h5::File file = h5::File::OpenReadOnly(path.string());
  py::dict out;
  ReadParameterTree(file.Root(), "", out);
  return out;
}

}  // namespace

void BindModels(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy", "A policy (policy.hpp): chooses the actions of every learning agent of a batch.")
      .def_property_readonly("name", [](const PyPolicy& p) { return p.policy->ComponentName(); })
      .def(
          "act", [](PyPolicy& p, PyEnvironment& e, bool greedy) { return ActOnEnvironment(p, *e.env, greedy); },
          py::arg("env"), py::arg("greedy") = false, R"doc(
The actions for every game of `env` now: an int32 array (num_envs, num_learning), -1 for agents
that are not alive. Samples come from each game's own action stream (as `prefmarl rollout`), so a
seed gives the CLI's episodes; `greedy` takes the most likely actions.)doc")
      .def("act", &ActOnObservations, py::arg("observations"), py::arg("alive") = py::none(),
           py::arg("greedy") = false, py::arg("num_actions") = py::none(), py::arg("seed") = py::none(), R"doc(
The actions for a batch of observations (games, learning agents, obs_size), without a game: alive
(games, learning agents) defaults to every agent; num_actions defaults to the policy's parameter
of that name. Samples come from one stream per game, seeded by `seed` (default 0) on the first
call and whenever `seed` is given, and continued across calls. A policy that reads the game's
state (heuristic) needs the environment: act(env).)doc")
      .def(
          "weights", [](const PyPolicy& p) { return PolicyWeights(*p.policy); },
          "The policy's parameters as float32 arrays named as in its checkpoint, in PyTorch's layouts "
          "(\"actor.layers.0.weight\": nn.Linear.weight of the actor's first layer, biases as vectors); empty for a "
          "scripted policy.");

  m.def(
      "load_policy",
      [](const std::string& name_or_path, const py::object& params) {
        const YAML::Node given = ParamsFromPython(params, "policy '" + name_or_path + "'");
        return PyPolicy{MakePolicy(name_or_path, LoadedRegistry(), given), nullptr};
      },
      py::arg("name_or_path"), py::arg("params") = py::none(),
      "A registered policy by name (heuristic, random) with `params`, or a trained one from a checkpoint file.");

  m.def(
      "rollout",
      [](PyPolicy& policy, PyEnvironment& e, int64_t episodes, uint64_t seed, const std::string& out, bool greedy,
         bool with_observations) {
        if (episodes < 1) throw ConfigError("rollout: episodes must be >= 1, got " + std::to_string(episodes));
        CollectOptions options;
        options.episodes = episodes;
        options.seed = seed;
        options.greedy = greedy;
        options.with_observations = with_observations;
        CollectSummary summary;
        {
          py::gil_scoped_release release;
          summary = CollectToFile(*e.env, *policy.policy, options, out);
        }
        // CollectEpisodes leaves the games reset: reset() states where they stand.
        e.reset_done = true;
        py::dict result;
        result["out"] = out;
        result["episodes"] = summary.episodes;
        result["success_rate"] = summary.SuccessRate();
        result["mean_length"] = static_cast<double>(summary.env_steps) / static_cast<double>(summary.episodes);
        result["mean_return"] = summary.mean_return;
        result["seconds"] = summary.seconds;
        return result;
      },
      py::arg("policy"), py::arg("env"), py::arg("episodes"), py::arg("seed"), py::arg("out"), py::arg("greedy") = false,
      py::arg("with_observations") = true,
      "Plays episodes 0..episodes-1 from `seed` on `env` and writes them to the episode file `out` (as `prefmarl rollout`); "
      "leaves `env` reset and not recording.");

  py::class_<PyRewardModel>(m, "RewardModel", "A trained reward model (reward_model.hpp).")
      .def_property_readonly("name", [](const PyRewardModel& r) { return r.model->ComponentName(); })
      .def_property_readonly("path", [](const PyRewardModel& r) { return r.path; })
      .def(
          "score",
          [](PyRewardModel& r, const std::vector<std::shared_ptr<PyEpisode>>& episodes) {
            RewardData data;
            data.inputs = r.model->Inputs();
            for (const auto& episode : episodes) {
              data.index[episode->record.id] = data.episodes.size();
              data.episodes.push_back(r.model->Encode(episode->record));
            }
            std::vector<std::vector<float>> rewards;
            {
              py::gil_scoped_release release;
              rewards = PredictRewards(*r.model, data);
            }
            py::list out;
            for (const auto& row : rewards) out.append(py::array_t<float>(row.size(), row.data()));
            return out;
          },
          py::arg("episodes"),
          "Each episode's per-agent rewards R (float32 arrays of num_learning), as `prefmarl score-reward --rewards`.")
      .def(
          "score_dataset",
          [](PyRewardModel& r, const std::string& episodes_path, const std::string& labels_path) {
            const auto labels = ReadingFile(labels_path, [&] { return ReadLabelFile(labels_path); });
            const RewardData data =
                ReadingFile(episodes_path, [&] { return LoadRewardData(episodes_path, labels_path, labels, *r.model); });
            RewardScores scores;
            {
              py::gil_scoped_release release;
              scores = ScoreRewardModel(*r.model, data);
            }
            return JsonToPython(scores.ToJson(data, true));
          },
          py::arg("episodes"), py::arg("labels"),
          "Held-out and overall accuracy, NLL and every agent's reward on labelled episodes, as a dict.")
      .def(
          "begin", [](PyRewardModel& r, PyEnvironment& e) { r.model->Begin(*e.env); }, py::arg("env"),
          "Online: after every env.reset().")
      .def(
          "observe",
          [](PyRewardModel& r, PyEnvironment& e) {
            py::gil_scoped_release release;
            r.model->Observe(*e.env, e.last_actions);
          },
          py::arg("env"), "Online: after every env.step(), with the actions that step applied.")
      .def(
          "terminal_rewards",
          [](const py::object& self) {
            auto& r = self.cast<PyRewardModel&>();
            const auto rewards = r.model->TerminalRewards();
            const py::ssize_t agents = r.model->Inputs().num_learning;
            return View({static_cast<py::ssize_t>(rewards.size()) / agents, agents}, rewards.data(), self);
          },
          "(num_envs, num_learning) float32: R of each agent whose trajectory ended on the last observed step, raw; 0 elsewhere.")
      .def_property_readonly("scale", [](const PyRewardModel& r) {
        return py::make_tuple(r.model->Scale().mean, r.model->Scale().std);
      }, "(mean, std) of the predicted rewards on the training split.");

  m.def(
      "load_reward_model",
      [](const std::string& path) {
        return PyRewardModel{ReadingFile(path, [&] { return RewardModel::Load(path, LoadedRegistry()); }), path};
      },
      py::arg("path"), "A reward model saved by fit-reward (reward_model.h5).");

  m.def(
      "fit_reward",
      [](const std::string& episodes, const std::string& labels, const std::string& model, const std::string& out,
         const std::string& level, double noise, uint64_t seed, const py::object& params, bool resume) {
        FitRewardFlags flags;
        flags.episodes = episodes;
        flags.labels = labels;
        flags.model = model;
        flags.level = level;
        flags.noise = noise;
        flags.seed = seed;
        flags.overrides = OverridesFromPython(params, "fit_reward");
        FitRewardOptions options = FitRewardOptionsFrom(flags, LoadedRegistry());
        options.out_dir = out;
        options.resume = resume;
        FitRewardSummary summary;
        {
          py::gil_scoped_release release;
          summary = ReadingFile(labels, [&] { return ReadingFile(episodes, [&] { return FitRewardStage(options); }); });
        }
        nlohmann::ordered_json j = summary.training.ToJson();
        j["model_path"] = summary.model_path;
        j["criterion"] = summary.criterion;
        return JsonToPython(j);
      },
      py::arg("episodes"), py::arg("labels"), py::arg("model"), py::arg("out"), py::arg("level") = "",
      py::arg("noise") = 0.0, py::arg("seed") = 1, py::arg("params") = py::none(), py::arg("resume") = false, R"doc(
Trains reward model `model` on labelled episodes into the run folder `out`, as `prefmarl fit-reward`
(params: training options and model parameters, as its --set); returns its --json summary.)doc");
}

}  // namespace prefmarl::python

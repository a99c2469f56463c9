// Episode records and files, pictures of episodes, evaluators and label files.
#include <optional>

#include "bindings.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/render.hpp"

namespace prefmarl::python {
namespace {

py::ssize_t States(const EpisodeRecord& r) { return static_cast<py::ssize_t>(r.length) + 1; }

// Per-state arrays, [length+1][num_agents].
template <typename T>
py::array StateArray(const py::object& self, std::vector<T> EpisodeRecord::*field) {
  auto& r = self.cast<PyEpisode&>().record;
  return View({States(r), r.num_agents}, (r.*field).data(), self, true);
}

// State field `name` ([length+1][num_agents]: a float32 view, or for a count field its int32
// values) or pair flag `name` ([length][num_learning][num_agents - num_learning] bool view) of the
// environment's declaration; AttributeError naming what is declared otherwise.
py::object Declared(const py::object& self, const std::string& name) {
  auto& r = self.cast<PyEpisode&>().record;
  if (const int f = r.FieldIndex(name); f >= 0) {
    py::array values = View({States(r), r.num_agents}, r.field_values[static_cast<std::size_t>(f)].data(), self, true);
    if (r.state_fields[static_cast<std::size_t>(f)].type == FieldType::kReal) return values;
    return values.attr("astype")("int32");
  }
  if (const int k = r.PairFlagIndex(name); k >= 0) {
    return BoolView({r.length, r.num_learning, r.NumOthers()}, r.flag_values[static_cast<std::size_t>(k)].data(), self, true);
  }
  std::string declared;
  for (const StateFieldSpec& field : r.state_fields) declared += (declared.empty() ? "" : ", ") + field.name;
  for (const std::string& flag : r.pair_flags) declared += (declared.empty() ? "" : ", ") + flag;
  throw py::attribute_error("Episode has no attribute, state field or pair flag '" + name + "'; its environment declares " +
                            (declared.empty() ? std::string("none") : declared));
}

py::list EventsToPython(const EpisodeRecord& record) {
  py::list out;
  for (const auto& e : record.events) {
    py::dict event;
    event["type"] = record.KindName(e);
    event["step"] = e.step;
    event["agent"] = e.agent;
    event["others"] = e.others;
    event["damaged_by"] = e.damaged_by;
    out.append(event);
  }
  return out;
}

py::object JsonLoads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }
std::string JsonDumps(const py::handle& value) {
  return py::module_::import("json").attr("dumps")(value).cast<std::string>();
}

// Label records given as dicts, each checked as a line of a label file is (a team-level one has
// "better" and "worse"); ConfigError naming `where` and the record: it is a value given, not a file.
LabelFileRecords LabelRecordsFromPython(const py::list& records, const std::string& where) {
  LabelFileRecords parsed;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const std::string at = where + ": record " + std::to_string(i);
    try {
      const py::handle record = records[i];
      if (py::isinstance<py::dict>(record) && record.cast<py::dict>().contains("better")) {
        parsed.team.push_back(ParseTeamLabelLine(JsonDumps(record), at));
      } else {
        parsed.agent.push_back(ParseLabelLine(JsonDumps(record), at));
      }
    } catch (const FileError& e) {
      throw ConfigError(e.what());
    }
  }
  return parsed;
}

class PyEvaluator {
 public:
  explicit PyEvaluator(std::shared_ptr<Evaluator> evaluator) : evaluator_(std::move(evaluator)) {}
  const Evaluator& Get() const { return *evaluator_; }

 private:
  std::shared_ptr<Evaluator> evaluator_;
};

}  // namespace

void BindEpisodes(py::module_& m) {
  py::class_<PyEpisode, std::shared_ptr<PyEpisode>>(m, "Episode", R"doc(
One episode record (episode.hpp, docs/formats.md): per-state arrays of shape (length+1, num_agents),
per-step arrays of shape (length, num_learning[, ...]); numpy arrays over the record's memory.)doc")
      .def_property_readonly("id", [](const PyEpisode& e) { return e.record.id; })
      .def_property_readonly("seed", [](const PyEpisode& e) { return e.record.seed; })
      .def_property_readonly("length", [](const PyEpisode& e) { return e.record.length; })
      .def_property_readonly("num_learning", [](const PyEpisode& e) { return e.record.num_learning; })
      .def_property_readonly("num_agents", [](const PyEpisode& e) { return e.record.num_agents; })
      .def_property_readonly("obs_size", [](const PyEpisode& e) { return e.record.obs_size; })
      .def_property_readonly("num_actions", [](const PyEpisode& e) { return e.record.num_actions; })
      .def_property_readonly("outcome", [](const PyEpisode& e) { return std::string(ToString(e.record.outcome)); })
      .def_property_readonly("success", [](const PyEpisode& e) { return e.record.Success(); })
      .def_property_readonly("environment", [](const PyEpisode& e) { return e.record.environment; })
      .def_property_readonly("params_yaml", [](const PyEpisode& e) { return e.record.params_yaml; })
      .def_property_readonly("dataset", [](const PyEpisode& e) { return e.dataset; },
                             "Fingerprint of the file it was read from ('' for an episode not read from one).")
      .def_property_readonly("x", [](const py::object& self) { return StateArray(self, &EpisodeRecord::x); })
      .def_property_readonly("y", [](const py::object& self) { return StateArray(self, &EpisodeRecord::y); })
      .def_property_readonly(
          "state_fields",
          [](const PyEpisode& e) {
            py::list names;
            for (const StateFieldSpec& field : e.record.state_fields) names.append(field.name);
            return names;
          },
          "The state fields the environment declares beyond x, y and alive (episode.<name> or episode.field(name))")
      .def_property_readonly("pair_flags", [](const PyEpisode& e) { return e.record.pair_flags; },
                             "The per-step flags of (learning agent, other agent) pairs the environment declares")
      .def("field", &Declared, py::arg("name"),
           "State field or pair flag `name`: (length + 1, num_agents) float32 (int32 for a count field), or "
           "(length, num_learning, num_agents - num_learning) bool for a pair flag")
      .def("__getattr__", &Declared, py::arg("name"))
      .def_property_readonly("alive",
                             [](const py::object& self) {
                               auto& r = self.cast<PyEpisode&>().record;
                               return BoolView({States(r), r.num_agents}, r.alive.data(), self, true);
                             })
      .def_property_readonly("observation",
                             [](const py::object& self) -> py::object {
                               auto& r = self.cast<PyEpisode&>().record;
                               if (r.observation.empty()) return py::none();
                               return View({r.length, r.num_learning, r.obs_size}, r.observation.data(), self, true);
                             },
                             "(length, num_learning, obs_size) float32, None when the file has no observations")
      .def_property_readonly("action",
                             [](const py::object& self) {
                               auto& r = self.cast<PyEpisode&>().record;
                               return View({r.length, r.num_learning}, r.action.data(), self, true);
                             },
                             "(length, num_learning) int8, -1 for an agent that was not alive")
      .def_property_readonly("reward",
                             [](const py::object& self) {
                               auto& r = self.cast<PyEpisode&>().record;
                               return View({r.length, r.num_learning}, r.reward.data(), self, true);
                             })
      .def_property_readonly("events", [](const PyEpisode& e) { return EventsToPython(e.record); })
      .def("__repr__", [](const PyEpisode& e) {
        return "<prefmarl.Episode " + std::to_string(e.record.id) + " of " + e.record.environment + ": " +
               std::to_string(e.record.length) + " steps, " + ToString(e.record.outcome) + ">";
      });

  py::class_<EpisodeReader>(m, "EpisodeFile", "An episode dataset file (HDF5), read one episode at a time.")
      .def(py::init([](const std::string& path) { return ReadingFile(path, [&] { return EpisodeReader(path); }); }),
           py::arg("path"))
      .def("__len__", &EpisodeReader::NumEpisodes)
      .def(
          "__getitem__",
          [](const EpisodeReader& reader, int64_t index) {
            if (index < 0) index += reader.NumEpisodes();
            auto episode = std::make_shared<PyEpisode>();
            episode->record = reader.Read(index);
            episode->dataset = reader.Fingerprint();
            return episode;
          },
          py::arg("index"))
      .def_property_readonly("path", &EpisodeReader::Path)
      .def_property_readonly("fingerprint", &EpisodeReader::Fingerprint)
      .def_property_readonly("environment", [](const EpisodeReader& r) { return r.Header().environment; })
      .def_property_readonly("params_yaml", [](const EpisodeReader& r) { return r.Header().params_yaml; })
      .def_property_readonly("num_learning", [](const EpisodeReader& r) { return r.Header().num_learning; })
      .def_property_readonly("num_agents", [](const EpisodeReader& r) { return r.Header().num_agents; })
      .def_property_readonly("obs_size", [](const EpisodeReader& r) { return r.Header().obs_size; })
      .def_property_readonly("num_actions", [](const EpisodeReader& r) { return r.Header().num_actions; })
      .def_property_readonly("with_observations", [](const EpisodeReader& r) { return r.Header().with_observations; })
      .def_property_readonly("lengths", [](const EpisodeReader& r) { return py::array_t<int32_t>(r.Lengths().size(), r.Lengths().data()); })
      .def_property_readonly("outcomes", [](const EpisodeReader& r) {
        py::list out;
        for (const int8_t o : r.Outcomes()) out.append(ToString(static_cast<Outcome>(o)));
        return out;
      });

  m.def(
      "write_episodes",
      [](const std::string& path, const std::vector<std::shared_ptr<PyEpisode>>& episodes) {
        if (episodes.empty()) throw ConfigError("write_episodes: no episodes to write to " + path);
        const EpisodeRecord& first = episodes.front()->record;
        EpisodeWriter writer(path, EpisodeFileHeader::ForRecord(first));
        for (const auto& episode : episodes) writer.Append(episode->record);
        writer.Close();
      },
      py::arg("path"), py::arg("episodes"),
      "Writes `episodes` (of one environment) to an episode file, atomically; the first one gives the header.");

  m.def(
      "render_episode",
      [](const PyEpisode& episode, const std::vector<std::string>& evaluators, bool animate, int size_px) {
        const EpisodeRecord& record = episode.record;
        Scene scene = RecordedScene(LoadedRegistry(), record.environment, record.params_yaml);
        std::vector<LabelRecord> labels;
        for (const auto& name : evaluators) {
          const auto evaluator = LoadedRegistry().Create<Evaluator>(name);
          for (SceneShape& shape : evaluator->Overlay()) scene.push_back(std::move(shape));
          labels.push_back(evaluator->Evaluate(record));
        }
        RenderOptions options;
        options.animate = animate;
        options.size_px = size_px;
        options.style = RecordedStyle(LoadedRegistry(), record.environment, record.params_yaml);
        return RenderEpisodeSvg(record, scene, labels, options);
      },
      py::arg("episode"), py::arg("evaluators") = std::vector<std::string>{}, py::arg("animate") = false,
      py::arg("size_px") = 900, "An SVG picture of `episode`, with the regions and verdicts of `evaluators` drawn on it.");

  py::class_<PyEvaluator>(m, "Evaluator", "An evaluator (evaluator.hpp): labels episodes by one criterion.")
      .def_property_readonly("name", [](const PyEvaluator& e) { return e.Get().ComponentName(); })
      .def_property_readonly("params", [](const PyEvaluator& e) {
        return ParamsToPython(e.Get().ResolvedParams(), LoadedRegistry().Find("evaluator", e.Get().ComponentName()).params);
      })
      .def(
          "label",
          [](const PyEvaluator& e, const PyEpisode& episode) {
            LabelRecord record = e.Get().Evaluate(episode.record);
            record.dataset = episode.dataset;
            return JsonLoads(ToJsonLine(record));
          },
          py::arg("episode"), "The label record of `episode` as a dict, as in a label file (docs/formats.md).");

  m.def(
      "make_evaluator",
      [](const std::string& name, const py::object& params) {
        return PyEvaluator(LoadedRegistry().Create<Evaluator>(name, ParamsFromPython(params, "evaluator '" + name + "'")));
      },
      py::arg("name"), py::arg("params") = py::none(), "Creates evaluator `name` with `params` (a dict).");

  m.def(
      "read_labels",
      [](const std::string& path) {
        const LabelFileRecords records = ReadingFile(path, [&] { return ReadAnyLabelFile(path); });
        py::list out;
        for (const auto& r : records.agent) out.append(JsonLoads(ToJsonLine(r)));
        for (const auto& r : records.team) out.append(JsonLoads(ToJsonLine(r)));
        return out;
      },
      py::arg("path"), "The records of a label file (either level) as dicts.");
  m.def(
      "write_labels",
      [](const std::string& path, const py::list& records) {
        const LabelFileRecords parsed = LabelRecordsFromPython(records, "write_labels");
        if (!parsed.agent.empty() && !parsed.team.empty()) {
          throw ConfigError("write_labels: the records mix agent-level and team-level ones; a label file holds one kind");
        }
        if (parsed.team.empty()) {
          WriteLabelFile(path, parsed.agent);
        } else {
          WriteTeamLabelFile(path, parsed.team);
        }
      },
      py::arg("path"), py::arg("records"),
      "Writes label records (dicts of one level, as label() and read_labels() give) to `path`, each checked as "
      "the reader checks it.");
  m.def(
      "preference_pairs",
      [](const py::list& records, const std::string& level, std::optional<std::size_t> count, uint64_t seed) {
        const std::vector<LabelRecord> agent = LabelRecordsFromPython(records, "preference_pairs").agent;
        std::vector<PreferencePair> pairs = AgentLevelPairs(agent);
        if (FeedbackLevelFromString(level) == FeedbackLevel::kTeam) {
          pairs = TeamLevelPairs(agent, count.value_or(pairs.size()), seed);
        }
        py::list out;
        for (const auto& pair : pairs) {
          py::dict d;
          d["level"] = ToString(pair.level);
          d["better_episode"] = pair.better_episode;
          d["worse_episode"] = pair.worse_episode;
          d["better_agent"] = pair.better_agent;
          d["worse_agent"] = pair.worse_agent;
          out.append(d);
        }
        return out;
      },
      py::arg("records"), py::arg("level") = "agent", py::arg("count") = py::none(), py::arg("seed") = 1, R"doc(
The preference pairs of agent-level label records (feedback.hpp): at level "agent" every (good,
poor) pair of pursuers of an episode; at level "team" `count` (default: as many as the agent-level
pairs) pairs of episodes with unequal shares of good pursuers, drawn from `seed`.)doc");
  m.def(
      "satisfaction",
      [](const py::list& records) {
        return JsonLoads(SummarizeSatisfaction(LabelRecordsFromPython(records, "satisfaction").agent).ToJson().dump());
      },
      py::arg("records"), "Preference satisfaction of agent-level label records, with its 95 % interval, as a dict.");
}

}  // namespace prefmarl::python

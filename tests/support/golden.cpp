#include "support/golden.hpp"

#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "usv_domain/events.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::testing {

std::string GoldenPath() { return std::string(PREFMARL_TEST_DATA_DIR) + "/golden/episodes_v1.json"; }

namespace {

YAML::Node JsonToYaml(const nlohmann::json& j) {
  if (j.is_object()) {
    YAML::Node node(YAML::NodeType::Map);
    for (const auto& [key, value] : j.items()) node[key] = JsonToYaml(value);
    return node;
  }
  if (j.is_array()) {
    YAML::Node node(YAML::NodeType::Sequence);
    for (const auto& value : j) node.push_back(JsonToYaml(value));
    return node;
  }
  if (j.is_boolean()) return YAML::Node(j.get<bool>());
  if (j.is_number_integer()) return YAML::Node(j.get<int64_t>());
  if (j.is_number()) return YAML::Node(j.get<double>());
  if (j.is_string()) return YAML::Node(j.get<std::string>());
  return YAML::Node();
}

GoldenEpisode Parse(const nlohmann::json& e, int64_t index) {
  GoldenEpisode g;
  g.label = e.at("label").get<std::string>();
  g.params = JsonToYaml(e.at("params"));
  for (const auto& [criterion, verdicts] : e.at("verdicts").items()) {
    g.verdicts[criterion] = verdicts.get<std::vector<std::string>>();
  }
  EpisodeRecord& r = g.record;
  r.id = index;
  r.seed = e.at("seed").get<uint64_t>();
  r.num_learning = e.at("params").at("num_pursuers").get<int>();
  r.num_agents = r.num_learning + e.at("params").at("num_evaders").get<int>();
  r.obs_size = 54;
  r.outcome = OutcomeFromString(e.at("outcome").get<std::string>());
  r.environment = "usv_pursuit";
  r.event_kinds = usv::EventKinds();
  r.state_fields = usv::StateFields();
  r.pair_flags = usv::PairFlags();
  r.Allocate(e.at("steps").get<int>(), /*with_observations=*/false);
  const int P = r.num_learning, A = r.num_agents, E = A - P;
  for (int t = 0; t <= r.length; ++t) {
    for (int a = 0; a < A; ++a) {
      const std::size_t k = r.StateIndex(t, a);
      r.x[k] = e["x"][t][a].get<float>();
      r.y[k] = e["y"][t][a].get<float>();
      r.field_values[usv::kTheta][k] = e["theta"][t][a].get<float>();
      r.field_values[usv::kSpeed][k] = e["v"][t][a].get<float>();
      r.field_values[usv::kLife][k] = e["h"][t][a].get<float>();
      r.alive[k] = static_cast<uint8_t>(e["alive"][t][a].get<int>());
    }
  }
  for (int t = 0; t < r.length; ++t) {
    for (int p = 0; p < P; ++p) {
      r.action[r.StepIndex(t, p)] = static_cast<int8_t>(e["actions"][t][p].get<int>());
      r.reward[r.StepIndex(t, p)] = e["rewards"][t][p].get<float>();
      for (int j = 0; j < E; ++j) {
        // The game's one pair flag: in range.
        r.flag_values[0][r.StepIndex(t, p) * E + j] = static_cast<uint8_t>(e["combat_pairs"][t][p][j].get<int>());
      }
    }
  }
  for (const auto& ev : e.at("events")) {
    Event event;
    const std::string kind = ev.at("type").get<std::string>();
    event.kind = r.EventKind(kind);
    if (event.kind < 0) throw std::runtime_error(GoldenPath() + ": unknown event type '" + kind + "'");
    event.step = ev.at("step").get<int32_t>();
    event.agent = ev.contains("evader") ? ev["evader"].get<int32_t>() : ev.at("pursuer").get<int32_t>();
    if (ev.contains("attackers")) event.others = ev["attackers"].get<std::vector<int32_t>>();
    if (ev.contains("damaged_by")) event.damaged_by = ev["damaged_by"].get<std::vector<int32_t>>();
    r.events.push_back(event);
  }
  r.Validate(GoldenPath());
  return g;
}

}  // namespace

const std::vector<GoldenEpisode>& GoldenEpisodes() {
  static const std::vector<GoldenEpisode> episodes = [] {
    std::ifstream in(GoldenPath());
    if (!in) throw std::runtime_error("cannot open " + GoldenPath());
    const nlohmann::json doc = nlohmann::json::parse(in);
    std::vector<GoldenEpisode> out;
    int64_t index = 0;
    for (const auto& e : doc.at("episodes")) out.push_back(Parse(e, index++));
    return out;
  }();
  return episodes;
}

std::vector<EpisodeRecord> GoldenRecords() {
  std::vector<EpisodeRecord> records;
  for (const GoldenEpisode& episode : GoldenEpisodes()) records.push_back(episode.record);
  return records;
}

}  // namespace prefmarl::testing

#include "prefmarl/core/label_io.hpp"

#include <limits>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"

namespace prefmarl {
namespace {

using nlohmann::json;

constexpr double kShareTolerance = 1e-9;

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ", ") + name;
  return out;
}

void CheckKeys(const json& object, const std::vector<std::string>& allowed, const std::string& where,
               const std::string& what) {
  for (const auto& item : object.items()) {
    bool known = false;
    for (const std::string& name : allowed) known = known || item.key() == name;
    if (!known) {
      const std::string nearest = NearestName(item.key(), allowed);
      throw FileError(where + ": unknown key '" + item.key() + "' in " + what +
                      (nearest.empty() ? "" : " (did you mean '" + nearest + "'?)") + "; valid keys are " + Join(allowed));
    }
  }
}

// A record of the other level is named as such, rather than by the first key it has that this
// level lacks; one with keys of both levels is neither, and its stray key is named as unknown.
void RefuseTeamLevelRecord(const json& object, const std::string& where) {
  if ((object.contains("better") || object.contains("worse")) && !object.contains("agents") && !object.contains("episode")) {
    throw FileError(where + ": a team-level record (keys 'better'/'worse') where agent-level records are expected; "
                    "team-level files are read by fit-reward and label-server with --level team");
  }
}
void RefuseAgentLevelRecord(const json& object, const std::string& where) {
  if ((object.contains("agents") || object.contains("episode")) && !object.contains("better") && !object.contains("worse")) {
    throw FileError(where + ": an agent-level record (keys 'episode'/'agents') where team-level records are expected; "
                    "agent-level files are read without --level team");
  }
}

const json& Require(const json& object, const char* key, const std::string& where, const std::string& what) {
  const auto it = object.find(key);
  if (it == object.end()) throw FileError(where + ": " + what + " has no '" + key + "'");
  return *it;
}

int64_t GetInteger(const json& value, const std::string& where, const std::string& key, int64_t min) {
  // An unsigned value beyond int64 would wrap to a negative number.
  if (!value.is_number_integer() || (value.is_number_unsigned() && value.get<uint64_t>() > INT64_MAX)) {
    throw FileError(where + ": '" + key + "' is " + value.dump() + "; expected an integer");
  }
  const int64_t result = value.get<int64_t>();
  if (result < min) {
    throw FileError(where + ": '" + key + "' is " + std::to_string(result) + "; expected at least " +
                    std::to_string(min));
  }
  return result;
}

std::string GetText(const json& value, const std::string& where, const std::string& key) {
  if (!value.is_string() || value.get<std::string>().empty()) {
    throw FileError(where + ": '" + key + "' is " + value.dump() + "; expected a non-empty string");
  }
  return value.get<std::string>();
}

// The record's "schema", which must be one this build reads.
int GetSchema(const json& object, const std::string& where) {
  const auto schema = GetInteger(Require(object, "schema", where, "the record"), where, "schema", 0);
  if (schema < kLabelSchemaVersion || schema > kLabelSchemaNewest) {
    throw FileError(where + ": label schema " + std::to_string(schema) + " is not supported; this build reads schemas " +
                    std::to_string(kLabelSchemaVersion) + " to " + std::to_string(kLabelSchemaNewest));
  }
  return static_cast<int>(schema);
}

// The schema a record is written with: the lowest that holds it (comments came with schema 2).
int WrittenSchema(int schema, const std::string& comment) {
  return comment.empty() ? schema : std::max(schema, kLabelSchemaNewest);
}

std::string GetComment(const json& object, const std::string& where) {
  return object.contains("comment") ? GetText(object.at("comment"), where, "comment") : std::string();
}

bool IsSkipObject(const json& object) { return object.contains("skip"); }

// A skip record is named as such where a record with a verdict is expected.
void RefuseSkipRecord(const json& object, const std::string& where, const char* expected) {
  if (IsSkipObject(object)) {
    throw FileError(where + ": a skip record (key 'skip', no verdict) where " + expected +
                    " is expected; label files are read with ReadLabelFile, which passes skips over");
  }
}

SkipRecord SkipRecordFromJson(const json& object, const std::string& where) {
  CheckKeys(object, {"schema", "episode", "episodes", "criterion", "source", "dataset", "skip", "comment"}, where,
            "a skip record");
  SkipRecord record;
  record.schema = GetSchema(object, where);
  if (record.schema < kLabelSchemaNewest) {
    throw FileError(where + ": a skip record has schema " + std::to_string(kLabelSchemaNewest) + " (skips came with it), "
                    "not " + std::to_string(record.schema));
  }
  if (object.contains("episode") == object.contains("episodes")) {
    throw FileError(where + ": a skip record names either 'episode' (agent level) or 'episodes' (team level, two ids)");
  }
  if (object.contains("episode")) {
    record.episodes = {GetInteger(object.at("episode"), where, "episode", 0)};
  } else {
    const json& pair = object.at("episodes");
    if (!pair.is_array() || pair.size() != 2) {
      throw FileError(where + ": 'episodes' is " + pair.dump() + "; expected the two episode ids of a pair");
    }
    record.episodes = {GetInteger(pair[0], where, "episodes[0]", 0), GetInteger(pair[1], where, "episodes[1]", 0)};
    if (record.episodes[0] == record.episodes[1]) {
      throw FileError(where + ": 'episodes' names episode " + std::to_string(record.episodes[0]) +
                      " twice; a team-level skip is of two episodes");
    }
  }
  record.criterion = GetText(Require(object, "criterion", where, "the record"), where, "criterion");
  record.source = GetText(Require(object, "source", where, "the record"), where, "source");
  if (object.contains("dataset")) record.dataset = GetText(object.at("dataset"), where, "dataset");
  const std::string reason = GetText(Require(object, "skip", where, "the record"), where, "skip");
  if (reason == "cant_tell") {
    record.reason = SkipReason::kCantTell;
  } else if (reason == "about_the_same" && record.TeamLevel()) {
    record.reason = SkipReason::kAboutTheSame;
  } else {
    throw FileError(where + ": 'skip' is \"" + reason + "\"; expected " +
                    (record.TeamLevel() ? "cant_tell or about_the_same" : "cant_tell (about_the_same compares two episodes)"));
  }
  record.comment = GetComment(object, where);
  return record;
}

json ParseJsonObject(const std::string& line, const std::string& where) {
  // nlohmann keeps the last of two equal keys silently; a repeated key is refused instead, as in
  // the YAML configs, since one of its two values would be lost.
  std::vector<std::set<std::string>> keys_of_open_objects;
  std::string repeated;
  const json::parser_callback_t note_keys = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys_of_open_objects.emplace_back();
    if (event == json::parse_event_t::object_end && !keys_of_open_objects.empty()) keys_of_open_objects.pop_back();
    if (event == json::parse_event_t::key && repeated.empty() && !keys_of_open_objects.empty() &&
        !keys_of_open_objects.back().insert(parsed.get<std::string>()).second) {
      repeated = parsed.get<std::string>();
    }
    return true;
  };
  json parsed;
  try {
    parsed = json::parse(line, note_keys);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number such as 1e400
    throw FileError(where + ": not valid JSON (" + e.what() + ")");
  }
  if (!repeated.empty()) throw FileError(where + ": key '" + repeated + "' appears twice in one object");
  if (!parsed.is_object()) throw FileError(where + ": expected a JSON object, found " + parsed.dump());
  return parsed;
}

Evidence ParseEvidence(const json& object, const std::string& where) {
  if (!object.is_object()) throw FileError(where + ": evidence entry " + object.dump() + " is not an object");
  CheckKeys(object, {"kind", "step", "other_step", "other", "x", "y", "value"}, where, "evidence");
  Evidence evidence;
  evidence.kind = GetText(Require(object, "kind", where, "evidence"), where, "kind");
  auto integer = [&](const char* key, int32_t* out) {
    if (object.contains(key)) *out = static_cast<int32_t>(GetInteger(object.at(key), where, key, -1));
  };
  integer("step", &evidence.step);
  integer("other_step", &evidence.other_step);
  integer("other", &evidence.other);
  auto number = [&](const char* key, double* out) {
    if (!object.contains(key)) return;
    if (!object.at(key).is_number()) {
      throw FileError(where + ": evidence '" + key + "' is " + object.at(key).dump() + "; expected a number");
    }
    *out = object.at(key).get<double>();
  };
  number("x", &evidence.x);
  number("y", &evidence.y);
  number("value", &evidence.value);
  return evidence;
}

std::vector<Evidence> ParseEvidenceList(const json& object, const std::string& where) {
  std::vector<Evidence> list;
  const auto it = object.find("evidence");
  if (it == object.end()) return list;
  if (!it->is_array()) throw FileError(where + ": 'evidence' is " + it->dump() + "; expected an array");
  for (const auto& entry : *it) list.push_back(ParseEvidence(entry, where));
  return list;
}

nlohmann::ordered_json EvidenceToJson(const Evidence& evidence) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  out["kind"] = evidence.kind;
  if (evidence.step >= 0) out["step"] = evidence.step;
  if (evidence.other_step >= 0) out["other_step"] = evidence.other_step;
  if (evidence.other >= 0) out["other"] = evidence.other;
  if (!std::isnan(evidence.x)) out["x"] = evidence.x;
  if (!std::isnan(evidence.y)) out["y"] = evidence.y;
  if (!std::isnan(evidence.value)) out["value"] = evidence.value;
  return out;
}

// Calls body(line_text, line_number) for every non-empty line of `path`.
template <typename Body>
void ForEachLine(const std::string& path, Body&& body) {
  std::ifstream in(path);
  if (!in) throw FileError("cannot open label file '" + path + "'");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    body(line, number);
  }
  if (in.bad()) throw FileError("error reading label file '" + path + "' after line " + std::to_string(number));
}

LabelRecord LabelRecordFromJson(const json& object, const std::string& where) {
  CheckKeys(object, {"schema", "episode", "criterion", "source", "dataset", "team_share", "agents", "comment"}, where,
            "a label record");
  LabelRecord record;
  record.schema = GetSchema(object, where);
  record.episode = GetInteger(Require(object, "episode", where, "the record"), where, "episode", 0);
  record.criterion = GetText(Require(object, "criterion", where, "the record"), where, "criterion");
  record.source = GetText(Require(object, "source", where, "the record"), where, "source");
  if (object.contains("dataset")) record.dataset = GetText(object.at("dataset"), where, "dataset");
  const json& agents = Require(object, "agents", where, "the record");
  if (!agents.is_array() || agents.empty()) {
    throw FileError(where + ": 'agents' is " + agents.dump() + "; expected a non-empty array, one entry per learning agent");
  }
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const json& agent = agents[i];
    const std::string at = where + ": agents[" + std::to_string(i) + "]";
    if (!agent.is_object()) throw FileError(at + " is not an object");
    CheckKeys(agent, {"agent", "verdict", "evidence"}, at, "an agent entry");
    const int64_t index = GetInteger(Require(agent, "agent", at, "the entry"), at, "agent", 0);
    if (index != static_cast<int64_t>(i)) {
      throw FileError(at + ": 'agent' is " + std::to_string(index) + "; entries must list agents 0, 1, ... in order");
    }
    const json& verdict = Require(agent, "verdict", at, "the entry");
    if (!verdict.is_string()) throw FileError(at + ": verdict " + verdict.dump() + " is not one of good, poor");
    AgentLabel label;
    label.verdict = VerdictFromString(verdict.get<std::string>(), at);
    label.evidence = ParseEvidenceList(agent, at);
    record.agents.push_back(std::move(label));
  }
  const json& share = Require(object, "team_share", where, "the record");
  if (!share.is_number() || std::abs(share.get<double>() - record.TeamShare()) > kShareTolerance) {
    throw FileError(where + ": 'team_share' is " + share.dump() + " but the verdicts give " +
                    std::to_string(record.TeamShare()));
  }
  record.comment = GetComment(object, where);
  return record;
}

TeamLabelRecord TeamLabelRecordFromJson(const json& object, const std::string& where) {
  CheckKeys(object, {"schema", "criterion", "source", "dataset", "better", "worse", "comment"}, where,
            "a team-level label record");
  TeamLabelRecord record;
  record.schema = GetSchema(object, where);
  record.criterion = GetText(Require(object, "criterion", where, "the record"), where, "criterion");
  record.source = GetText(Require(object, "source", where, "the record"), where, "source");
  if (object.contains("dataset")) record.dataset = GetText(object.at("dataset"), where, "dataset");
  record.better = GetInteger(Require(object, "better", where, "the record"), where, "better", 0);
  record.worse = GetInteger(Require(object, "worse", where, "the record"), where, "worse", 0);
  if (record.better == record.worse) {
    throw FileError(where + ": 'better' and 'worse' are both episode " + std::to_string(record.better) +
                    "; a team-level record compares two episodes");
  }
  record.comment = GetComment(object, where);
  return record;
}

// One record a line, written atomically.
template <typename Record>
void WriteLines(const std::string& path, std::span<const Record> records) {
  std::string text;
  for (const auto& record : records) {
    text += ToJsonLine(record);
    text += '\n';
  }
  WriteFileAtomically(path, text);
}

}  // namespace

Verdict VerdictFromString(const std::string& text, const std::string& where) {
  if (text == "good") return Verdict::kGood;
  if (text == "poor") return Verdict::kPoor;
  throw FileError(where + ": verdict '" + text + "' is not one of good, poor");
}

std::string ToJsonLine(const LabelRecord& record) {
  nlohmann::ordered_json out;
  out["schema"] = WrittenSchema(record.schema, record.comment);
  out["episode"] = record.episode;
  out["criterion"] = record.criterion;
  out["source"] = record.source;
  if (!record.dataset.empty()) out["dataset"] = record.dataset;
  out["team_share"] = record.TeamShare();
  out["agents"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < record.agents.size(); ++i) {
    nlohmann::ordered_json agent;
    agent["agent"] = i;
    agent["verdict"] = ToString(record.agents[i].verdict);
    agent["evidence"] = nlohmann::ordered_json::array();
    for (const auto& evidence : record.agents[i].evidence) agent["evidence"].push_back(EvidenceToJson(evidence));
    out["agents"].push_back(std::move(agent));
  }
  if (!record.comment.empty()) out["comment"] = record.comment;
  return out.dump();
}

LabelRecord ParseLabelLine(const std::string& line, const std::string& where) {
  const json object = ParseJsonObject(line, where);
  RefuseSkipRecord(object, where, "a label record");
  RefuseTeamLevelRecord(object, where);
  return LabelRecordFromJson(object, where);
}

void WriteLabelFile(const std::string& path, std::span<const LabelRecord> records) { WriteLines(path, records); }

void WriteTeamLabelFile(const std::string& path, std::span<const TeamLabelRecord> records) { WriteLines(path, records); }

std::vector<LabelRecord> ImportLabels(const std::string& path, const std::map<int64_t, int>& agents_by_episode,
                                      const std::string& criterion, const std::string& source,
                                      const std::string& agent_noun) {
  struct Slot {
    std::optional<Verdict> verdict;
    std::vector<Evidence> evidence;
    int line = 0;
  };
  struct Pending {
    std::vector<Slot> agents;
    int first_line = 0;
    std::string source;  // of the label record that gave the episode ("" = verdict lines only)
  };
  std::map<int64_t, Pending> episodes;
  int skipped = 0;  // skip records passed over
  // The one dataset the lines name (optional per line), with the first line that named it.
  std::string dataset;
  int dataset_line = 0;
  int unbound_record_line = 0;  // first label record without a dataset (an old label file)
  auto note_dataset = [&](const std::string& named, const std::string& where, int line) {
    if (named.empty()) return;
    if (dataset.empty()) {
      dataset = named;
      dataset_line = line;
    } else if (named != dataset) {
      throw FileError(where + ": the line names episode dataset " + named + ", line " + std::to_string(dataset_line) +
                      " names " + dataset + "; one import holds the labels of one dataset");
    }
  };

  auto add = [&](int64_t episode, int64_t agent, Verdict verdict, std::vector<Evidence> evidence,
                 const std::string& where, int line) {
    const auto known = agents_by_episode.find(episode);
    if (known == agents_by_episode.end()) {
      throw FileError(where + ": episode " + std::to_string(episode) + " is not in the dataset (" +
                      std::to_string(agents_by_episode.size()) + " episodes)");
    }
    if (agent < 0 || agent >= known->second) {
      throw FileError(where + ": agent " + std::to_string(agent) + " is out of range; episode " +
                      std::to_string(episode) + " has learning agents 0.." + std::to_string(known->second - 1));
    }
    Pending& pending = episodes[episode];
    if (pending.agents.empty()) {
      pending.agents.resize(known->second);
      pending.first_line = line;
    }
    Slot& slot = pending.agents[agent];
    if (slot.verdict && *slot.verdict != verdict) {
      throw FileError(where + ": episode " + std::to_string(episode) + " agent " + std::to_string(agent) + " is '" +
                      ToString(verdict) + "' here but '" + ToString(*slot.verdict) + "' on line " +
                      std::to_string(slot.line));
    }
    if (!slot.verdict) {
      slot.verdict = verdict;
      slot.evidence = std::move(evidence);
      slot.line = line;
    }
  };

  ForEachLine(path, [&](const std::string& line, int number) {
    const std::string where = path + ":" + std::to_string(number);
    const json object = ParseJsonObject(line, where);
    if (IsSkipObject(object)) {
      // A person's "cannot tell": no verdict to import, and none is made up for it.
      const SkipRecord skip = SkipRecordFromJson(object, where);
      if (skip.TeamLevel()) {
        throw FileError(where + ": a team-level skip record (key 'episodes') where agent-level records are expected; "
                        "team-level files are read by fit-reward and label-server with --level team");
      }
      note_dataset(skip.dataset, where, number);
      ++skipped;
      return;
    }
    if (object.contains("agents")) {
      LabelRecord record = ParseLabelLine(line, where);
      if (record.criterion != criterion) {
        throw FileError(where + ": the record is for criterion '" + record.criterion + "', the import is for '" +
                        criterion + "'");
      }
      const auto known = agents_by_episode.find(record.episode);
      if (known != agents_by_episode.end() && static_cast<int>(record.agents.size()) != known->second) {
        throw FileError(where + ": the record has " + std::to_string(record.agents.size()) + " agents; episode " +
                        std::to_string(record.episode) + " has " + std::to_string(known->second));
      }
      note_dataset(record.dataset, where, number);
      if (record.dataset.empty() && unbound_record_line == 0) unbound_record_line = number;
      for (std::size_t i = 0; i < record.agents.size(); ++i) {
        add(record.episode, static_cast<int64_t>(i), record.agents[i].verdict, record.agents[i].evidence, where, number);
      }
      std::string& episode_source = episodes[record.episode].source;
      if (episode_source.empty()) episode_source = record.source;
      return;
    }
    RefuseTeamLevelRecord(object, where);
    std::vector<std::string> keys = {"episode", "agent", "verdict", "criterion", "dataset", "evidence"};
    const bool has_noun = !agent_noun.empty() && agent_noun != "agent";
    if (has_noun) keys.push_back(agent_noun);
    CheckKeys(object, keys, where, "an agent verdict (or give a full label record with 'agents')");
    if (object.contains("dataset")) note_dataset(GetText(object.at("dataset"), where, "dataset"), where, number);
    if (object.contains("criterion") && GetText(object.at("criterion"), where, "criterion") != criterion) {
      throw FileError(where + ": the line is for criterion '" + object.at("criterion").get<std::string>() +
                      "', the import is for '" + criterion + "'");
    }
    const int64_t episode = GetInteger(Require(object, "episode", where, "the line"), where, "episode", 0);
    // Any integer: one out of the episode's range is reported with that range below.
    const bool by_noun = has_noun && object.contains(agent_noun);
    if (by_noun && object.contains("agent")) {
      throw FileError(where + ": the line gives both 'agent' and '" + agent_noun + "'; give the agent once, as 'agent'");
    }
    const std::string agent_key = by_noun ? agent_noun : "agent";
    const int64_t agent = GetInteger(Require(object, agent_key.c_str(), where, "the line"), where, agent_key.c_str(),
                                     std::numeric_limits<int64_t>::min());
    const json& verdict = Require(object, "verdict", where, "the line");
    if (!verdict.is_string()) throw FileError(where + ": verdict " + verdict.dump() + " is not one of good, poor");
    add(episode, agent, VerdictFromString(verdict.get<std::string>(), where),
        ParseEvidenceList(object, where), where, number);
  });

  if (skipped > 0) Log().info("{}: passed over {} skip records (no verdict)", path, skipped);
  std::vector<LabelRecord> records;
  for (auto& [episode, pending] : episodes) {
    std::string missing;
    for (std::size_t i = 0; i < pending.agents.size(); ++i) {
      if (!pending.agents[i].verdict) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
    }
    if (!missing.empty()) {
      throw FileError(path + ":" + std::to_string(pending.first_line) + ": episode " + std::to_string(episode) +
                      " is labelled only in part; agents " + missing + " have no verdict");
    }
    LabelRecord record;
    record.episode = episode;
    record.criterion = criterion;
    record.source = !source.empty() ? source : !pending.source.empty() ? pending.source : "import";
    record.dataset = dataset;
    for (auto& slot : pending.agents) record.agents.push_back({*slot.verdict, std::move(slot.evidence)});
    records.push_back(std::move(record));
  }
  if (records.empty()) throw FileError(path + ": holds no labels; nothing to import");
  if (dataset.empty() && unbound_record_line > 0) {
    Log().warn("{}:{}: label records that name no episode dataset (written before records carried one); nothing "
               "shows they belong to this dataset",
               path, unbound_record_line);
  }
  return records;
}

DatasetMatch MatchLabelsToDataset(std::span<const LabelRecord> labels, const std::string& labels_path,
                                  const std::string& dataset_fingerprint, const std::string& dataset_path) {
  DatasetMatch match;
  bool any_named = false;
  for (const auto& record : labels) {
    if (record.dataset.empty()) continue;
    any_named = true;
    if (record.dataset != dataset_fingerprint) {
      match.status = DatasetMatch::Status::kMismatch;
      match.message = labels_path + ": the labels judge episode dataset " + record.dataset + " (record of episode " +
                      std::to_string(record.episode) + "), but " + dataset_path + " is dataset " +
                      dataset_fingerprint + "; use the episode file they were made on, or label " + dataset_path;
      return match;
    }
  }
  if (!any_named && !labels.empty()) {
    match.status = DatasetMatch::Status::kUnknown;
    match.message = labels_path + ": the labels name no episode dataset (written before label records carried "
                    "one), so nothing shows they belong to " + dataset_path + "; check that they do";
  }
  return match;
}

void RequireLabelsMatchDataset(std::span<const LabelRecord> labels, const std::string& labels_path,
                               const std::string& dataset_fingerprint, const std::string& dataset_path) {
  const DatasetMatch match = MatchLabelsToDataset(labels, labels_path, dataset_fingerprint, dataset_path);
  if (match.status == DatasetMatch::Status::kMismatch) throw FileError(match.message);
  if (match.status == DatasetMatch::Status::kUnknown) Log().warn("{}", match.message);
}

std::string ToJsonLine(const TeamLabelRecord& record) {
  nlohmann::ordered_json out;
  out["schema"] = WrittenSchema(record.schema, record.comment);
  out["criterion"] = record.criterion;
  out["source"] = record.source;
  if (!record.dataset.empty()) out["dataset"] = record.dataset;
  out["better"] = record.better;
  out["worse"] = record.worse;
  if (!record.comment.empty()) out["comment"] = record.comment;
  return out.dump();
}

TeamLabelRecord ParseTeamLabelLine(const std::string& line, const std::string& where) {
  const json object = ParseJsonObject(line, where);
  RefuseSkipRecord(object, where, "a team-level record");
  RefuseAgentLevelRecord(object, where);
  return TeamLabelRecordFromJson(object, where);
}

std::string ToJsonLine(const SkipRecord& record) {
  nlohmann::ordered_json out;
  out["schema"] = std::max(record.schema, kLabelSchemaNewest);
  if (record.TeamLevel()) {
    out["episodes"] = record.episodes;
  } else {
    out["episode"] = record.episodes.at(0);
  }
  out["criterion"] = record.criterion;
  out["source"] = record.source;
  if (!record.dataset.empty()) out["dataset"] = record.dataset;
  out["skip"] = ToString(record.reason);
  if (!record.comment.empty()) out["comment"] = record.comment;
  return out.dump();
}

SkipRecord ParseSkipLine(const std::string& line, const std::string& where) {
  const json object = ParseJsonObject(line, where);
  if (!IsSkipObject(object)) throw FileError(where + ": the record has no 'skip'; it is not a skip record");
  return SkipRecordFromJson(object, where);
}

LabelFileRecords ReadLabelFile(const std::string& path, FeedbackLevel level) {
  const bool team = level == FeedbackLevel::kTeam;
  LabelFileRecords records;
  records.level = level;
  // One answer per episode (agent level) or pair (team level, ids in ascending order) and criterion.
  std::map<std::tuple<int64_t, int64_t, std::string>, int> first_line;
  auto note_answer = [&](int64_t a, int64_t b, const std::string& criterion, const std::string& where, int number) {
    const auto key = std::make_tuple(std::min(a, b), std::max(a, b), criterion);
    const auto [it, added] = first_line.emplace(key, number);
    if (added) return;
    const std::string episodes = team ? "episodes " + std::to_string(std::get<0>(key)) + " and " +
                                            std::to_string(std::get<1>(key))
                                      : "episode " + std::to_string(a);
    throw FileError(where + ": a second record for " + episodes + " and criterion '" + criterion +
                    "' (the first is on line " + std::to_string(it->second) + ")");
  };
  ForEachLine(path, [&](const std::string& line, int number) {
    const std::string where = path + ":" + std::to_string(number);
    const json object = ParseJsonObject(line, where);
    if (IsSkipObject(object)) {
      SkipRecord skip = SkipRecordFromJson(object, where);
      if (skip.TeamLevel() != team) {
        throw FileError(where + (team ? ": an agent-level skip record (key 'episode') where team-level records are "
                                        "expected; agent-level files are read without --level team"
                                      : ": a team-level skip record (key 'episodes') where agent-level records are "
                                        "expected; team-level files are read by fit-reward and label-server with "
                                        "--level team"));
      }
      skip.line = number;
      note_answer(skip.episodes.front(), skip.episodes.back(), skip.criterion, where, number);
      records.skipped.push_back(std::move(skip));
    } else if (team) {
      RefuseAgentLevelRecord(object, where);
      TeamLabelRecord record = TeamLabelRecordFromJson(object, where);
      record.line = number;
      note_answer(record.better, record.worse, record.criterion, where, number);
      records.team.push_back(std::move(record));
    } else {
      RefuseTeamLevelRecord(object, where);
      LabelRecord record = LabelRecordFromJson(object, where);
      record.line = number;
      note_answer(record.episode, record.episode, record.criterion, where, number);
      records.agent.push_back(std::move(record));
    }
  });
  return records;
}

std::vector<LabelRecord> ReadLabelFile(const std::string& path) {
  return std::move(ReadLabelFile(path, FeedbackLevel::kAgent).agent);
}

std::vector<TeamLabelRecord> ReadTeamLabelFile(const std::string& path) {
  return std::move(ReadLabelFile(path, FeedbackLevel::kTeam).team);
}

LabelFileRecords ReadAnyLabelFile(const std::string& path) {
  // A team-level line compares two episodes: "better"/"worse", or a skip's "episodes".
  const auto is_team = [](const json& object) {
    return object.contains("better") || object.contains("worse") || object.contains("episodes");
  };
  const auto kind = [](const json& object, bool team) -> std::string {
    if (IsSkipObject(object)) return team ? "a team-level skip record (episodes)" : "an agent-level skip record (episode)";
    return team ? "a team-level record (better, worse)" : "an agent-level label record";
  };
  int first_line = 0;
  bool team = false;
  std::string first_kind;
  ForEachLine(path, [&](const std::string& line, int number) {
    const std::string where = path + ":" + std::to_string(number);
    const json object = ParseJsonObject(line, where);
    const bool this_team = is_team(object);
    if (first_line == 0) {
      first_line = number;
      team = this_team;
      first_kind = kind(object, team);
    } else if (this_team != team) {
      throw FileError(where + ": " + kind(object, this_team) + ", but line " + std::to_string(first_line) + " is " +
                      first_kind + "; a label file holds records of one kind");
    }
  });
  return ReadLabelFile(path, team ? FeedbackLevel::kTeam : FeedbackLevel::kAgent);
}

}  // namespace prefmarl

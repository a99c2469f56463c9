#include "prefmarl/core/episode_io.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <unordered_map>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hdf5.hpp"

namespace prefmarl {
namespace {

// Rows per chunk: states and steps are small rows, so chunks of a few thousand compress well
// and a one-episode read touches one or two chunks.
constexpr uint64_t kStateChunk = 4096;
constexpr uint64_t kStepChunk = 1024;
constexpr uint64_t kObservationChunk = 256;
constexpr uint64_t kEventChunk = 1024;
constexpr uint64_t kIndexChunk = 1024;

const char* const kIndexNames[] = {"id", "seed", "length", "outcome", "state_offset", "step_offset",
                                   "event_offset", "event_count"};
const char* const kStateNames[] = {"x", "y", "alive"};
const char* const kEventNames[] = {"type", "step", "agent", "attackers_offset", "attackers_count",
                                   "damaged_by_offset", "damaged_by_count", "members"};

// Each parameter as an attribute of /params: numbers and booleans as numbers, lists and text as
// their YAML text.
void WriteParamAttributes(h5::Group& group, const std::string& params_yaml) {
  YAML::Node params;
  try {
    params = YAML::Load(params_yaml);
  } catch (const YAML::Exception&) {
    return;  // not a mapping: the root attribute `params` still holds the text
  }
  if (!params.IsMap()) return;
  for (const auto& item : params) {
    const std::string key = item.first.as<std::string>();
    const YAML::Node& value = item.second;
    if (!value.IsScalar()) {
      YAML::Emitter out;
      out << YAML::Flow << value;
      group.SetAttribute(key, std::string(out.c_str()));
      continue;
    }
    const std::string text = value.Scalar();
    if (text == "true" || text == "false") {
      group.SetAttribute(key, static_cast<int64_t>(text == "true"));
      continue;
    }
    try {
      std::size_t used = 0;
      const long long integer = std::stoll(text, &used);
      if (used == text.size()) {
        group.SetAttribute(key, static_cast<int64_t>(integer));
        continue;
      }
      const double number = std::stod(text, &used);
      if (used == text.size()) {
        group.SetAttribute(key, number);
        continue;
      }
    } catch (const std::exception&) {
    }
    group.SetAttribute(key, text);
  }
}

}  // namespace

EpisodeFileHeader EpisodeFileHeader::ForEnvironment(const Environment& env, bool with_observations) {
  EpisodeFileHeader header;
  header.environment = env.ComponentName();
  header.params_yaml = env.ResolvedParams().ToYamlString();
  header.num_learning = env.Spec().num_learning;
  header.num_agents = env.Spec().num_agents;
  header.obs_size = env.Spec().obs_size;
  header.num_actions = env.Spec().num_actions;
  header.with_observations = with_observations;
  header.state_fields = env.Spec().state_fields;
  header.pair_flags = env.Spec().pair_flags;
  header.event_kinds = env.Spec().event_kinds;
  return header;
}

EpisodeFileHeader EpisodeFileHeader::ForRecord(const EpisodeRecord& record) {
  EpisodeFileHeader header;
  header.environment = record.environment;
  header.params_yaml = record.params_yaml;
  header.num_learning = record.num_learning;
  header.num_agents = record.num_agents;
  header.obs_size = record.obs_size;
  header.num_actions = record.num_actions;
  header.with_observations = !record.observation.empty();
  header.state_fields = record.state_fields;
  header.pair_flags = record.pair_flags;
  header.event_kinds = record.event_kinds;
  return header;
}

namespace {

// The root attributes `event_kinds` and `pair_flags`: the names separated by single spaces.
std::string NamesAttribute(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : " ") + name;
  return text;
}

std::vector<std::string> NamesFromAttribute(const std::string& text) {
  std::vector<std::string> names;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find(' ', begin);
    if (end == std::string::npos) end = text.size();
    if (end > begin) names.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return names;
}

// The root attribute `state_fields`: name:type (float32 or int32) for each field, separated by
// single spaces.
const char* StoredType(FieldType type) { return type == FieldType::kCount ? "int32" : "float32"; }

std::string StateFieldsAttribute(const std::vector<StateFieldSpec>& fields) {
  std::vector<std::string> items;
  for (const StateFieldSpec& field : fields) items.push_back(field.name + ":" + StoredType(field.type));
  return NamesAttribute(items);
}

std::vector<StateFieldSpec> StateFieldsFromAttribute(const std::string& text, const std::string& where) {
  std::vector<StateFieldSpec> fields;
  for (const std::string& item : NamesFromAttribute(text)) {
    const std::size_t colon = item.find(':');
    const std::string type = colon == std::string::npos ? std::string() : item.substr(colon + 1);
    if (type != "float32" && type != "int32") {
      throw FileError(where + ": root attribute 'state_fields' has '" + item + "'; expected name:float32 or name:int32");
    }
    fields.push_back({item.substr(0, colon), type == "int32" ? FieldType::kCount : FieldType::kReal});
  }
  return fields;
}

// A count field's values as the int32 the file stores and the fingerprint hashes.
std::vector<int32_t> CountValues(const std::vector<float>& values) {
  return std::vector<int32_t>(values.begin(), values.end());
}

// The parameters' text without the lines of the batch (`num_envs: 16`, `num_threads: 2`): how many
// games were stepped together and on how many threads changes how fast episodes are played, never
// what they hold, so copies of one collection made with other batches share a fingerprint.
std::string ContentParamsText(const std::string& params_yaml) {
  const ParamSpecs batch = EnvironmentBatch::Specs();
  std::string kept;
  std::size_t begin = 0;
  while (begin <= params_yaml.size()) {
    std::size_t end = params_yaml.find('\n', begin);
    if (end == std::string::npos) end = params_yaml.size();
    const std::string_view line(params_yaml.data() + begin, end - begin);
    const bool batch_line = std::any_of(batch.begin(), batch.end(), [&](const ParamSpec& spec) {
      return line.substr(0, spec.name.size() + 1) == spec.name + ":";
    });
    if (!batch_line) kept.append(line).push_back('\n');
    begin = end + 1;
  }
  if (!kept.empty()) kept.pop_back();
  return kept;
}

}  // namespace

DatasetFingerprint::DatasetFingerprint(const EpisodeFileHeader& header) {
  hash_.Mix(header.environment.data(), header.environment.size() + 1);  // + 1: the terminating zero separates fields
  const std::string params = ContentParamsText(header.params_yaml);
  hash_.Mix(params.data(), params.size() + 1);
  const int32_t counts[] = {header.num_learning, header.num_agents};
  hash_.Mix(counts, sizeof(counts));
}

void DatasetFingerprint::Add(const EpisodeRecord& r) {
  const int64_t scalars[] = {r.id, static_cast<int64_t>(r.seed), r.length, static_cast<int64_t>(r.outcome),
                             static_cast<int64_t>(r.events.size())};
  hash_.Mix(scalars, sizeof(scalars));
  // Real columns, then count columns, then bytes: the order of the version 2 layout (fixed columns
  // that were one game's declaration), so that datasets written then keep their fingerprints.
  const auto mix_floats = [&](const std::vector<float>& column) { hash_.Mix(column.data(), column.size() * sizeof(float)); };
  mix_floats(r.x);
  mix_floats(r.y);
  for (std::size_t f = 0; f < r.state_fields.size(); ++f) {
    if (r.state_fields[f].type == FieldType::kReal) mix_floats(r.field_values[f]);
  }
  mix_floats(r.reward);
  for (std::size_t f = 0; f < r.state_fields.size(); ++f) {
    if (r.state_fields[f].type != FieldType::kCount) continue;
    const std::vector<int32_t> counts = CountValues(r.field_values[f]);
    hash_.Mix(counts.data(), counts.size() * sizeof(int32_t));
  }
  hash_.Mix(r.alive.data(), r.alive.size());
  hash_.Mix(r.action.data(), r.action.size());
  for (const auto& flags : r.flag_values) hash_.Mix(flags.data(), flags.size());
  for (const Event& ev : r.events) {
    const int32_t fields[] = {ev.kind, ev.step, ev.agent, static_cast<int32_t>(ev.others.size()),
                              static_cast<int32_t>(ev.damaged_by.size())};
    hash_.Mix(fields, sizeof(fields));
    hash_.Mix(ev.others.data(), ev.others.size() * sizeof(int32_t));
    hash_.Mix(ev.damaged_by.data(), ev.damaged_by.size() * sizeof(int32_t));
  }
}

std::string DatasetFingerprint::Hex() const { return hash_.Hex(); }

// Not an anonymous namespace: EpisodeWriter::State, which has external linkage, holds these.
namespace internal {

// Rows waiting for one extendible dataset, appended a whole chunk at a time: appending less than a
// chunk makes HDF5 decompress and recompress the partial chunk on every call.
class ColumnBase {
 public:
  virtual ~ColumnBase() = default;
  // Appends the whole chunks pending, or every pending row when `all`.
  virtual void Flush(bool all) = 0;
};

template <typename T>
class Column final : public ColumnBase {
 public:
  Column(h5::Group& group, std::string name, const std::vector<uint64_t>& inner, uint64_t chunk_rows)
      : group_(group), name_(std::move(name)), chunk_rows_(chunk_rows) {
    for (auto d : inner) row_size_ *= d;
    group.CreateExtendible(name_, h5::TypeOf<T>(), inner, chunk_rows);
    pending_.reserve(chunk_rows * row_size_);
  }
  void Add(const T* rows, uint64_t num_rows) {
    pending_.insert(pending_.end(), rows, rows + num_rows * row_size_);
    if (pending_.size() >= chunk_rows_ * row_size_) Flush(false);
  }
  void Flush(bool all) override {
    const uint64_t rows = pending_.size() / row_size_;
    const uint64_t write = all ? rows : rows / chunk_rows_ * chunk_rows_;
    if (write == 0) return;
    group_.Append(name_, pending_.data(), write);
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(write * row_size_));
  }

 private:
  h5::Group& group_;
  std::string name_;
  uint64_t chunk_rows_;
  uint64_t row_size_ = 1;
  std::vector<T> pending_;
};

}  // namespace internal

struct EpisodeWriter::State {
  template <typename T>
  using Column = internal::Column<T>;

  std::optional<h5::File> file;
  std::optional<h5::Group> index, states, steps, events;
  std::vector<std::unique_ptr<internal::ColumnBase>> columns;

  template <typename T>
  Column<T>* Make(h5::Group& group, const std::string& name, const std::vector<uint64_t>& inner, uint64_t chunk_rows) {
    auto column = std::make_unique<Column<T>>(group, name, inner, chunk_rows);
    Column<T>* raw = column.get();
    columns.push_back(std::move(column));
    return raw;
  }

  Column<int64_t>*id, *state_offset, *step_offset, *event_offset;
  Column<uint64_t>* seed;
  Column<int32_t>*length, *event_count;
  Column<int8_t>* outcome;
  Column<float>*x, *y;
  Column<uint8_t>* alive;
  // Per declared state field: its real column, or its count column (the other null).
  std::vector<Column<float>*> real_fields;
  std::vector<Column<int32_t>*> count_fields;
  Column<float>* observation = nullptr;
  Column<int8_t>* action;
  Column<float>* reward;
  std::vector<Column<uint8_t>*> pair_flags;
  Column<int8_t>* event_type;
  Column<int32_t>*event_step, *event_agent, *attackers_count, *damaged_count, *members;
  Column<int64_t>*attackers_offset, *damaged_offset;
};

EpisodeWriter::EpisodeWriter(const std::string& path, EpisodeFileHeader header)
    : state_(std::make_unique<State>()), header_(std::move(header)), path_(path), fingerprint_(header_) {
  if (header_.num_learning <= 0 || header_.num_agents < header_.num_learning || header_.obs_size <= 0) {
    throw ConfigError(path + ": episode file header has invalid agent counts");
  }
  EnvironmentSpec declaration;
  declaration.state_fields = header_.state_fields;
  declaration.pair_flags = header_.pair_flags;
  declaration.event_kinds = header_.event_kinds;
  ValidateDeclaration(declaration, path);
  State& s = *state_;
  s.file.emplace(h5::File::Create(path));
  h5::Group& root = s.file->Root();
  root.SetAttribute("format", std::string(kEpisodeFormatName));
  root.SetAttribute("version", static_cast<int64_t>(kEpisodeFormatVersion));
  root.SetAttribute("environment", header_.environment);
  root.SetAttribute("params", header_.params_yaml);
  root.SetAttribute("num_learning", static_cast<int64_t>(header_.num_learning));
  root.SetAttribute("num_agents", static_cast<int64_t>(header_.num_agents));
  root.SetAttribute("obs_size", static_cast<int64_t>(header_.obs_size));
  root.SetAttribute("num_actions", static_cast<int64_t>(header_.num_actions));
  root.SetAttribute("with_observations", static_cast<int64_t>(header_.with_observations));
  root.SetAttribute("state_fields", StateFieldsAttribute(header_.state_fields));
  root.SetAttribute("pair_flags", NamesAttribute(header_.pair_flags));
  root.SetAttribute("event_kinds", NamesAttribute(header_.event_kinds));
  root.SetAttribute("num_episodes", static_cast<int64_t>(0));
  h5::Group params = root.CreateGroup("params");
  WriteParamAttributes(params, header_.params_yaml);

  const uint64_t A = header_.num_agents, P = header_.num_learning, E = A - P;
  h5::Group& index = s.index.emplace(root.CreateGroup("index"));
  s.id = s.Make<int64_t>(index, "id", {}, kIndexChunk);
  s.seed = s.Make<uint64_t>(index, "seed", {}, kIndexChunk);
  s.length = s.Make<int32_t>(index, "length", {}, kIndexChunk);
  s.outcome = s.Make<int8_t>(index, "outcome", {}, kIndexChunk);
  s.state_offset = s.Make<int64_t>(index, "state_offset", {}, kIndexChunk);
  s.step_offset = s.Make<int64_t>(index, "step_offset", {}, kIndexChunk);
  s.event_offset = s.Make<int64_t>(index, "event_offset", {}, kIndexChunk);
  s.event_count = s.Make<int32_t>(index, "event_count", {}, kIndexChunk);

  h5::Group& states = s.states.emplace(root.CreateGroup("states"));
  s.x = s.Make<float>(states, "x", {A}, kStateChunk);
  s.y = s.Make<float>(states, "y", {A}, kStateChunk);
  s.alive = s.Make<uint8_t>(states, "alive", {A}, kStateChunk);
  for (const StateFieldSpec& field : header_.state_fields) {
    const bool count = field.type == FieldType::kCount;
    s.real_fields.push_back(count ? nullptr : s.Make<float>(states, field.name, {A}, kStateChunk));
    s.count_fields.push_back(count ? s.Make<int32_t>(states, field.name, {A}, kStateChunk) : nullptr);
  }

  h5::Group& steps = s.steps.emplace(root.CreateGroup("steps"));
  if (header_.with_observations) {
    s.observation = s.Make<float>(steps, "observation", {P, static_cast<uint64_t>(header_.obs_size)}, kObservationChunk);
  }
  s.action = s.Make<int8_t>(steps, "action", {P}, kStepChunk);
  s.reward = s.Make<float>(steps, "reward", {P}, kStepChunk);
  for (const std::string& flag : header_.pair_flags) s.pair_flags.push_back(s.Make<uint8_t>(steps, flag, {P, E}, kStepChunk));

  h5::Group& events = s.events.emplace(root.CreateGroup("events"));
  s.event_type = s.Make<int8_t>(events, "type", {}, kEventChunk);
  s.event_step = s.Make<int32_t>(events, "step", {}, kEventChunk);
  s.event_agent = s.Make<int32_t>(events, "agent", {}, kEventChunk);
  s.attackers_offset = s.Make<int64_t>(events, "attackers_offset", {}, kEventChunk);
  s.attackers_count = s.Make<int32_t>(events, "attackers_count", {}, kEventChunk);
  s.damaged_offset = s.Make<int64_t>(events, "damaged_by_offset", {}, kEventChunk);
  s.damaged_count = s.Make<int32_t>(events, "damaged_by_count", {}, kEventChunk);
  s.members = s.Make<int32_t>(events, "members", {}, kEventChunk);
}

EpisodeWriter::~EpisodeWriter() = default;

void EpisodeWriter::Append(const EpisodeRecord& r) {
  State& s = *state_;
  if (!s.file) throw Error(path_ + ": episode file already closed");
  r.Validate(path_);
  auto mismatch = [&](const std::string& what) {
    throw FileError(path_ + ": episode " + std::to_string(r.id) + " does not fit the file: " + what);
  };
  if (r.num_learning != header_.num_learning || r.num_agents != header_.num_agents) {
    mismatch(std::to_string(r.num_learning) + "+" + std::to_string(r.NumOthers()) + " agents, the file holds " +
             std::to_string(header_.num_learning) + "+" + std::to_string(header_.num_agents - header_.num_learning));
  }
  if (header_.with_observations && (r.obs_size != header_.obs_size || (r.length > 0 && r.observation.empty()))) {
    mismatch("observations missing or of another size (file: " + std::to_string(header_.obs_size) + " floats)");
  }
  if (r.state_fields != header_.state_fields) {
    mismatch("its state fields (" + StateFieldsAttribute(r.state_fields) + ") are not the file's (" +
             StateFieldsAttribute(header_.state_fields) + ")");
  }
  if (r.pair_flags != header_.pair_flags) {
    mismatch("its pair flags (" + NamesAttribute(r.pair_flags) + ") are not the file's (" + NamesAttribute(header_.pair_flags) + ")");
  }
  if (r.event_kinds != header_.event_kinds) {
    mismatch("its event kinds (" + NamesAttribute(r.event_kinds) + ") are not the file's (" +
             NamesAttribute(header_.event_kinds) + ")");
  }
  if (header_.num_actions > 0) {
    for (std::size_t i = 0; i < r.action.size(); ++i) {
      if (r.action[i] >= header_.num_actions) {
        mismatch("step " + std::to_string(i / r.num_learning + 1) + ", agent " + std::to_string(i % r.num_learning) +
                 ": action " + std::to_string(r.action[i]) + " is outside the action set 0.." +
                 std::to_string(header_.num_actions - 1));
      }
    }
  }
  fingerprint_.Add(r);
  const uint64_t num_states = static_cast<uint64_t>(r.length) + 1;
  s.x->Add(r.x.data(), num_states);
  s.y->Add(r.y.data(), num_states);
  s.alive->Add(r.alive.data(), num_states);
  for (std::size_t f = 0; f < r.field_values.size(); ++f) {
    if (s.real_fields[f] != nullptr) {
      s.real_fields[f]->Add(r.field_values[f].data(), num_states);
    } else {
      const std::vector<int32_t> counts = CountValues(r.field_values[f]);
      s.count_fields[f]->Add(counts.data(), num_states);
    }
  }
  const uint64_t num_steps = static_cast<uint64_t>(r.length);
  if (s.observation) s.observation->Add(r.observation.data(), num_steps);
  s.action->Add(r.action.data(), num_steps);
  s.reward->Add(r.reward.data(), num_steps);
  for (std::size_t k = 0; k < r.flag_values.size(); ++k) s.pair_flags[k]->Add(r.flag_values[k].data(), num_steps);

  int64_t members = 0;
  for (const Event& ev : r.events) {
    const int8_t type = static_cast<int8_t>(ev.kind);
    const int64_t attackers_offset = num_members_ + members;
    const int32_t attackers_count = static_cast<int32_t>(ev.others.size());
    const int64_t damaged_offset = attackers_offset + attackers_count;
    const int32_t damaged_count = static_cast<int32_t>(ev.damaged_by.size());
    s.event_type->Add(&type, 1);
    s.event_step->Add(&ev.step, 1);
    s.event_agent->Add(&ev.agent, 1);
    s.attackers_offset->Add(&attackers_offset, 1);
    s.attackers_count->Add(&attackers_count, 1);
    s.damaged_offset->Add(&damaged_offset, 1);
    s.damaged_count->Add(&damaged_count, 1);
    s.members->Add(ev.others.data(), ev.others.size());
    s.members->Add(ev.damaged_by.data(), ev.damaged_by.size());
    members += attackers_count + damaged_count;
  }

  const int32_t length = r.length, event_count = static_cast<int32_t>(r.events.size());
  const int8_t outcome = static_cast<int8_t>(r.outcome);
  s.id->Add(&r.id, 1);
  s.seed->Add(&r.seed, 1);
  s.length->Add(&length, 1);
  s.outcome->Add(&outcome, 1);
  s.state_offset->Add(&num_states_, 1);
  s.step_offset->Add(&num_steps_, 1);
  s.event_offset->Add(&num_events_, 1);
  s.event_count->Add(&event_count, 1);
  num_states_ += static_cast<int64_t>(num_states);
  num_steps_ += static_cast<int64_t>(num_steps);
  num_events_ += event_count;
  num_members_ += members;
  ++num_episodes_;
}

void EpisodeWriter::Close() {
  State& s = *state_;
  if (!s.file) return;
  for (auto& column : s.columns) column->Flush(true);
  s.columns.clear();
  s.file->Root().SetAttribute("num_episodes", num_episodes_);
  s.file->Root().SetAttribute("fingerprint", fingerprint_.Hex());
  s.index.reset();
  s.states.reset();
  s.steps.reset();
  s.events.reset();
  s.file->Commit();
  s.file.reset();
}

struct EpisodeReader::State {
  std::optional<h5::File> file;
  // Opened once, so that their datasets stay open and consecutive reads hit the chunk cache.
  std::optional<h5::Group> states, steps, events;
};

EpisodeReader::EpisodeReader(const std::string& path) : state_(std::make_unique<State>()), path_(path) {
  state_->file.emplace(h5::File::OpenReadOnly(path));
  const h5::Group& root = state_->file->Root();
  if (!root.HasAttribute("format") || root.GetStringAttribute("format") != kEpisodeFormatName) {
    throw FileError(path + ": not a prefmarl episode dataset (root attribute 'format' is not '" +
                    std::string(kEpisodeFormatName) + "')");
  }
  const int64_t version = root.GetIntAttribute("version");
  if (version == 1 || version == 2) {
    throw FileError(path + ": episode format version " + std::to_string(version) +
                    (version == 1 ? ", whose events are numbered without the names of their kinds"
                                  : ", whose state fields and pair flags are not named in the file") +
                    "; upgrade it to version " + std::to_string(kEpisodeFormatVersion) +
                    " with the one-line converter of docs/formats.md (\"Files of earlier versions\")");
  }
  if (version != kEpisodeFormatVersion) {
    throw FileError(path + ": episode format version " + std::to_string(version) + ", this build reads version " +
                    std::to_string(kEpisodeFormatVersion));
  }
  header_.state_fields = StateFieldsFromAttribute(root.GetStringAttribute("state_fields"), path);
  header_.pair_flags = NamesFromAttribute(root.GetStringAttribute("pair_flags"));
  header_.event_kinds = NamesFromAttribute(root.GetStringAttribute("event_kinds"));
  {
    EnvironmentSpec declaration;
    declaration.state_fields = header_.state_fields;
    declaration.pair_flags = header_.pair_flags;
    declaration.event_kinds = header_.event_kinds;
    try {
      ValidateDeclaration(declaration, path);
    } catch (const ConfigError& e) {
      throw FileError(e.what());
    }
  }
  header_.environment = root.GetStringAttribute("environment");
  header_.params_yaml = root.GetStringAttribute("params");
  header_.num_learning = static_cast<int>(root.GetIntAttribute("num_learning"));
  header_.num_agents = static_cast<int>(root.GetIntAttribute("num_agents"));
  header_.obs_size = static_cast<int>(root.GetIntAttribute("obs_size"));
  header_.num_actions = root.HasAttribute("num_actions") ? static_cast<int>(root.GetIntAttribute("num_actions")) : 0;
  if (root.HasAttribute("fingerprint")) fingerprint_ = root.GetStringAttribute("fingerprint");
  header_.with_observations = root.GetIntAttribute("with_observations") != 0;
  for (const char* group : {"index", "states", "steps", "events"}) {
    if (!root.Has(group)) throw FileError(path + ": missing group '/" + std::string(group) + "'");
  }
  const h5::Group index = root.OpenGroup("index");
  for (const char* name : kIndexNames) {
    if (!index.Has(name)) throw FileError(index.Where(name) + ": missing dataset");
  }
  id_ = index.Read<int64_t>("id");
  seed_ = index.Read<uint64_t>("seed");
  length_ = index.Read<int32_t>("length");
  outcome_ = index.Read<int8_t>("outcome");
  state_offset_ = index.Read<int64_t>("state_offset");
  step_offset_ = index.Read<int64_t>("step_offset");
  event_offset_ = index.Read<int64_t>("event_offset");
  event_count_ = index.Read<int32_t>("event_count");
  const std::size_t n = id_.size();
  for (std::size_t size : {seed_.size(), length_.size(), outcome_.size(), state_offset_.size(),
                           step_offset_.size(), event_offset_.size(), event_count_.size()}) {
    if (size != n) throw FileError(path + ": the /index datasets have different lengths (truncated file?)");
  }
  // The index must describe consecutive episodes (the writer lays them out one after another), so
  // a corrupt entry is caught here rather than as a huge allocation later.
  int64_t states_so_far = 0, steps_so_far = 0, events_so_far = 0;
  std::unordered_map<int64_t, std::size_t> entry_of_id;  // labels name episodes by id: ids must be unique
  for (std::size_t k = 0; k < n; ++k) {
    const auto bad = [&](const std::string& what) {
      return FileError(path + ": /index entry " + std::to_string(k) + " (episode id " + std::to_string(id_[k]) +
                       "): " + what);
    };
    if (length_[k] < 0) throw bad("negative length " + std::to_string(length_[k]));
    const auto [first, added] = entry_of_id.emplace(id_[k], k);
    if (!added) {
      throw bad("the id is also that of entry " + std::to_string(first->second) +
                "; episode ids must be unique (labels name episodes by id)");
    }
    if (state_offset_[k] != states_so_far || step_offset_[k] != steps_so_far || event_offset_[k] != events_so_far ||
        event_count_[k] < 0) {
      throw bad("offsets do not follow the previous episode's rows");
    }
    states_so_far += length_[k] + 1;
    steps_so_far += length_[k];
    events_so_far += event_count_[k];
  }
  if (root.HasAttribute("num_episodes") && root.GetIntAttribute("num_episodes") != static_cast<int64_t>(n)) {
    throw FileError(path + ": attribute num_episodes is " + std::to_string(root.GetIntAttribute("num_episodes")) +
                    " but /index has " + std::to_string(n) + " episodes");
  }
  // Every dataset must hold the rows the index promises.
  const h5::Group states = root.OpenGroup("states");
  const h5::Group steps = root.OpenGroup("steps");
  const h5::Group events = root.OpenGroup("events");
  auto require_rows = [&](const h5::Group& group, const std::string& name, int64_t rows) {
    if (!group.Has(name)) throw FileError(group.Where(name) + ": missing dataset");
    const auto shape = group.Shape(name);
    if (shape.empty() || static_cast<int64_t>(shape[0]) < rows) {
      throw FileError(group.Where(name) + ": has " + std::to_string(shape.empty() ? 0 : shape[0]) +
                      " rows, the index needs " + std::to_string(rows) + " (truncated file?)");
    }
  };
  const int64_t need_states = n ? state_offset_.back() + length_.back() + 1 : 0;
  const int64_t need_steps = n ? step_offset_.back() + length_.back() : 0;
  const int64_t need_events = n ? event_offset_.back() + event_count_.back() : 0;
  for (const char* name : kStateNames) require_rows(states, name, need_states);
  for (const StateFieldSpec& field : header_.state_fields) require_rows(states, field.name, need_states);
  for (const char* name : {"action", "reward"}) require_rows(steps, name, need_steps);
  for (const std::string& flag : header_.pair_flags) require_rows(steps, flag, need_steps);
  if (header_.with_observations) require_rows(steps, "observation", need_steps);
  for (const char* name : kEventNames) require_rows(events, name, std::string(name) == "members" ? 0 : need_events);
}

EpisodeReader::~EpisodeReader() = default;
EpisodeReader::EpisodeReader(EpisodeReader&&) noexcept = default;

EpisodeRecord EpisodeReader::Read(int64_t k) const {
  if (k < 0 || k >= NumEpisodes()) {
    throw ConfigError(path_ + ": episode index " + std::to_string(k) + " is out of range; the file has " +
                      std::to_string(NumEpisodes()) + " episodes (0.." + std::to_string(NumEpisodes() - 1) + ")");
  }
  if (!state_->states) {
    const h5::Group& root = state_->file->Root();
    state_->states.emplace(root.OpenGroup("states"));
    state_->steps.emplace(root.OpenGroup("steps"));
    state_->events.emplace(root.OpenGroup("events"));
  }
  const h5::Group& states = *state_->states;
  const h5::Group& steps = *state_->steps;
  const h5::Group& events = *state_->events;
  EpisodeRecord r;
  r.id = id_[k];
  r.seed = seed_[k];
  r.num_learning = header_.num_learning;
  r.num_agents = header_.num_agents;
  r.obs_size = header_.obs_size;
  r.num_actions = header_.num_actions;
  r.length = length_[k];
  if (outcome_[k] < 0 || outcome_[k] > static_cast<int8_t>(Outcome::kTimeout)) {
    throw FileError(path_ + ": episode " + std::to_string(k) + " has unknown outcome code " +
                    std::to_string(outcome_[k]));
  }
  r.outcome = static_cast<Outcome>(outcome_[k]);
  r.environment = header_.environment;
  r.params_yaml = header_.params_yaml;
  r.state_fields = header_.state_fields;
  r.pair_flags = header_.pair_flags;
  r.event_kinds = header_.event_kinds;
  const uint64_t s0 = static_cast<uint64_t>(state_offset_[k]), ns = static_cast<uint64_t>(r.length) + 1;
  r.x = states.ReadRows<float>("x", s0, ns);
  r.y = states.ReadRows<float>("y", s0, ns);
  r.alive = states.ReadRows<uint8_t>("alive", s0, ns);
  for (const StateFieldSpec& field : header_.state_fields) {
    if (field.type == FieldType::kReal) {
      r.field_values.push_back(states.ReadRows<float>(field.name, s0, ns));
    } else {
      const std::vector<int32_t> counts = states.ReadRows<int32_t>(field.name, s0, ns);
      r.field_values.emplace_back(counts.begin(), counts.end());
    }
  }
  const uint64_t t0 = static_cast<uint64_t>(step_offset_[k]), nt = static_cast<uint64_t>(r.length);
  if (header_.with_observations) r.observation = steps.ReadRows<float>("observation", t0, nt);
  r.action = steps.ReadRows<int8_t>("action", t0, nt);
  r.reward = steps.ReadRows<float>("reward", t0, nt);
  for (const std::string& flag : header_.pair_flags) r.flag_values.push_back(steps.ReadRows<uint8_t>(flag, t0, nt));
  const uint64_t e0 = static_cast<uint64_t>(event_offset_[k]), ne = static_cast<uint64_t>(event_count_[k]);
  const auto type = events.ReadRows<int8_t>("type", e0, ne);
  const auto step = events.ReadRows<int32_t>("step", e0, ne);
  const auto agent = events.ReadRows<int32_t>("agent", e0, ne);
  const auto attackers_offset = events.ReadRows<int64_t>("attackers_offset", e0, ne);
  const auto attackers_count = events.ReadRows<int32_t>("attackers_count", e0, ne);
  const auto damaged_offset = events.ReadRows<int64_t>("damaged_by_offset", e0, ne);
  const auto damaged_count = events.ReadRows<int32_t>("damaged_by_count", e0, ne);
  for (uint64_t i = 0; i < ne; ++i) {
    if (type[i] < 0 || static_cast<std::size_t>(type[i]) >= header_.event_kinds.size()) {
      throw FileError(path_ + ": episode " + std::to_string(k) + " has event type code " + std::to_string(type[i]) +
                      "; the file declares " + std::to_string(header_.event_kinds.size()) + " event kinds");
    }
    Event ev;
    ev.kind = type[i];
    ev.step = step[i];
    ev.agent = agent[i];
    if (attackers_count[i] > 0) {
      ev.others = events.ReadRows<int32_t>("members", static_cast<uint64_t>(attackers_offset[i]),
                                           static_cast<uint64_t>(attackers_count[i]));
    }
    if (damaged_count[i] > 0) {
      ev.damaged_by = events.ReadRows<int32_t>("members", static_cast<uint64_t>(damaged_offset[i]),
                                               static_cast<uint64_t>(damaged_count[i]));
    }
    r.events.push_back(std::move(ev));
  }
  r.Validate(path_);
  return r;
}

const std::string& EpisodeReader::Fingerprint() const {
  if (fingerprint_.empty()) {
    DatasetFingerprint fingerprint(header_);
    for (int64_t k = 0; k < NumEpisodes(); ++k) fingerprint.Add(Read(k));
    fingerprint_ = fingerprint.Hex();
  }
  return fingerprint_;
}

}  // namespace prefmarl

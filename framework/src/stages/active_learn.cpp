// The active-learning stage: rounds of select -> label -> refit -> score, committed after each
// round so that a resumed run continues to the curve of a run never stopped.
#include "prefmarl/stages/active_learn.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/hash.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/plot.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/query_selector.hpp"
#include "prefmarl/core/random.hpp"
#include "prefmarl/core/run.hpp"
#include "prefmarl/core/stopwatch.hpp"
#include "prefmarl/core/teacher.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"
#include "prefmarl/stages/stages.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;

// Streams of (seed, round): each round's choices depend on nothing but the run's seed and the round.
constexpr uint64_t kSelectStream = 0x5e1ec7000, kTeachStream = 0x7eac4, kFitStream = 0xf17000,
                   kRoundCarveStream = 0xca7e5000, kInitStream = 0x1417000;
// The held-out team pairs are drawn once, the same for every run of a held-out file.
constexpr uint64_t kHeldoutTeamSeed = 0x4e1d7ea3;

// What active-learn writes besides RunDirectory's files; report.md last, so it marks a finished run.
const std::vector<std::string> kActiveLearnFiles = {"rounds.csv", "state.json", "labels", "curve.svg", "reward_model.h5",
                                            "summary.json", "report.md"};

const std::vector<std::string> kRoundColumns = {"round",          "queries", "verdicts",    "skipped", "equal",
                                                "pairs",          "accuracy", "nll",         "agent_accuracy",
                                                "epochs",         "select_seconds", "label_seconds", "fit_seconds",
                                                "score_seconds",  "round_seconds"};

uint64_t RoundSeed(uint64_t seed, uint64_t stream, int round) { return DeriveSeed(seed, stream + static_cast<uint64_t>(round)); }

// An episode's identity by content: the hash of its initial state (every agent's position and
// real state fields). Two rollouts with the same seed start, and so play, the same episodes.
uint64_t InitialStateHash(const EpisodeRecord& r) {
  Fnv1a64 hash;
  const auto n = static_cast<std::size_t>(r.num_agents);
  hash.Mix(r.x.data(), n * sizeof(float));
  hash.Mix(r.y.data(), n * sizeof(float));
  for (std::size_t f = 0; f < r.state_fields.size(); ++f) {
    if (r.state_fields[f].type == FieldType::kReal) hash.Mix(r.field_values[f].data(), n * sizeof(float));
  }
  return hash.Value();
}


// The pool of unlabelled episodes: encoded once, read again from its file when the teacher judges one.
struct EncodedPool {
  RewardData data;
  std::unique_ptr<EpisodeReader> reader;
  std::unordered_map<int64_t, int64_t> file_index;  // episode id -> index in the file
  EpisodeRecord Read(int64_t id) const { return reader->Read(file_index.at(id)); }
};

// The held-out set: encoded once, labelled by the clean evaluator, every pair of it scored.
struct EncodedHeldout {
  RewardData data;
  std::vector<PreferencePair> agent_pairs, team_pairs;
};

// Everything a round adds to, and what state.json and the label file restore.
struct LoopState {
  std::vector<Query> asked;                // every query so far, in the order asked
  std::vector<LabelRecord> agent_labels;   // agent level: the answered episodes' records
  std::vector<TeamLabelRecord> team_labels;  // team level: the preferences
  int64_t verdicts = 0, skipped = 0, equal = 0;
  std::vector<ActiveLearnRound> rounds;
};

// Round r's number of queries: the initial set, then the batch (or the geometric step), the last
// one what is left of the budget.
int64_t RoundQueries(const ActiveLearnOptions& o, int round, int64_t asked) {
  if (round == 0) return std::min(o.initial, o.budget);
  int64_t n = o.batch;
  if (o.growth > 1.0) n = std::max<int64_t>(n, static_cast<int64_t>(std::ceil((o.growth - 1.0) * static_cast<double>(asked))));
  return std::min(n, o.budget - asked);
}

// What a selector sees: the pool's episodes, those asked, and each member's rewards of every pool
// episode; `member_rewards` empty gives zeros (round 0, before any model, and the uniform selector,
// which reads none).
SelectionInput SelectionOf(const EncodedPool& pool, const LoopState& state, FeedbackLevel level,
                           const std::vector<std::vector<std::vector<float>>>& member_rewards) {
  SelectionInput input = SelectionOver(pool.data, level, member_rewards);
  if (level == FeedbackLevel::kTeam) {
    input.asked = state.asked;
    return input;
  }
  std::unordered_set<int64_t> asked;
  for (const Query& q : state.asked) asked.insert(q.episode);
  for (std::size_t e = 0; e < input.episodes.size(); ++e) input.labelled[e] = asked.count(input.episodes[e]) ? 1 : 0;
  return input;
}

// The teacher's answers, the records given the pool's fingerprint; skipped and "about the same"
// answers count as queries and give no label.
void AnswerQueries(const EncodedPool& pool, const Teacher& teacher, FeedbackLevel level, std::span<const Query> queries,
                   uint64_t seed, LoopState& state) {
  for (const Query& q : queries) {
    state.asked.push_back(q);
    if (level == FeedbackLevel::kAgent) {
      AgentAnswer answer = teacher.LabelEpisode(pool.Read(q.episode), seed);
      if (!answer.answered) {
        ++state.skipped;
        continue;
      }
      answer.record.dataset = pool.data.dataset;
      state.verdicts += static_cast<int64_t>(answer.record.agents.size());
      state.agent_labels.push_back(std::move(answer.record));
      continue;
    }
    TeamAnswer answer = teacher.CompareTeams(pool.Read(q.episode), pool.Read(q.other), seed);
    if (answer.kind == TeamAnswer::Kind::kSkip) {
      ++state.skipped;
    } else if (answer.kind == TeamAnswer::Kind::kEqual) {
      ++state.equal;
    } else {
      answer.record.dataset = pool.data.dataset;
      ++state.verdicts;
      state.team_labels.push_back(std::move(answer.record));
    }
  }
}

// The pairs of one round's fit: a validation part carved by (seed, round) from the labelled
// episodes that give pairs (agent level) or from the groups of episodes the pairs join (team level).
struct RoundPairs {
  std::vector<PreferencePair> train, validation;
  std::vector<int64_t> train_episodes, validation_episodes;
};

RoundPairs PairsOfRound(const LoopState& state, FeedbackLevel level, double validation_fraction, uint64_t seed) {
  RoundPairs out;
  const double fit_fraction = 1.0 - validation_fraction;
  if (level == FeedbackLevel::kAgent) {
    std::vector<int64_t> with_pairs;
    for (const LabelRecord& r : state.agent_labels) {
      if (!AgentLevelPairs(std::span(&r, 1)).empty()) with_pairs.push_back(r.episode);
    }
    const EpisodeSplit carve = SplitByEpisode(with_pairs, fit_fraction, seed);
    std::vector<LabelRecord> fit, validation;
    for (const LabelRecord& r : state.agent_labels) {
      const bool validates = std::binary_search(carve.eval.begin(), carve.eval.end(), r.episode);
      (validates ? validation : fit).push_back(r);
      (validates ? out.validation_episodes : out.train_episodes).push_back(r.episode);
    }
    out.train = AgentLevelPairs(fit);
    out.validation = AgentLevelPairs(validation);
    return out;
  }
  std::vector<PreferencePair> pairs;
  std::vector<int64_t> ids;
  for (const TeamLabelRecord& r : state.team_labels) {
    pairs.push_back(PreferencePair::Teams(r.better, r.worse));
    ids.push_back(r.better);
    ids.push_back(r.worse);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  const EpisodeSplit carve = SplitByEpisodeGroup(pairs, ids, fit_fraction, seed);
  for (const PreferencePair& p : pairs) (carve.IsTrain(p.better_episode) ? out.train : out.validation).push_back(p);
  out.train_episodes = carve.train;
  out.validation_episodes = carve.eval;
  return out;
}

// state.json: the finished rounds and every query asked, written last in a round (the commit).
nlohmann::ordered_json StateJson(const LoopState& state) {
  nlohmann::ordered_json j;
  j["rounds"] = nlohmann::ordered_json::array();
  for (const ActiveLearnRound& r : state.rounds) j["rounds"].push_back(r.ToJson());
  j["asked"] = nlohmann::ordered_json::array();
  for (const Query& q : state.asked) j["asked"].push_back({q.episode, q.other});
  j["verdicts"] = state.verdicts;
  j["skipped"] = state.skipped;
  j["equal"] = state.equal;
  return j;
}

std::string LabelsPath(const RunDirectory& run, int round) { return run.File(fmt::format("labels/round_{:03d}.jsonl", round)); }

void WriteLabels(const std::string& path, const LoopState& state, FeedbackLevel level) {
  if (level == FeedbackLevel::kAgent) return WriteLabelFile(path, state.agent_labels);
  std::string text;
  for (const TeamLabelRecord& r : state.team_labels) text += ToJsonLine(r) + "\n";
  WriteFileAtomically(path, text);
}

// The state of the last finished round of a resumed run.
LoopState ReadState(const RunDirectory& run, FeedbackLevel level) {
  LoopState state;
  const nlohmann::ordered_json j = ReadJsonFile(run.File("state.json"));
  for (const auto& r : j.at("rounds")) state.rounds.push_back(ActiveLearnRound::FromJson(r));
  for (const auto& q : j.at("asked")) state.asked.push_back({q.at(0).get<int64_t>(), q.at(1).get<int64_t>()});
  state.verdicts = j.at("verdicts");
  state.skipped = j.at("skipped");
  state.equal = j.at("equal");
  if (state.rounds.empty()) return state;
  const std::string labels = LabelsPath(run, state.rounds.back().round);
  if (level == FeedbackLevel::kAgent) {
    state.agent_labels = ReadLabelFile(labels);
  } else {
    state.team_labels = ReadTeamLabelFile(labels);
  }
  return state;
}

std::string RoundsCsv(const std::vector<ActiveLearnRound>& rounds) {
  std::string text;
  for (std::size_t k = 0; k < kRoundColumns.size(); ++k) text += (k ? "," : "") + kRoundColumns[k];
  text += "\n";
  for (const ActiveLearnRound& r : rounds) {
    text += fmt::format("{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f}\n", r.round, r.queries,
                        r.verdicts, r.skipped, r.equal, r.pairs, r.accuracy, r.nll, r.agent_accuracy, r.epochs,
                        r.select_seconds, r.label_seconds, r.fit_seconds, r.score_seconds, r.round_seconds);
  }
  return text;
}

std::string CurveSvg(const std::vector<ActiveLearnRound>& rounds, const std::string& title) {
  Series series;
  series.label = "held-out accuracy";
  for (const ActiveLearnRound& r : rounds) {
    series.x.push_back(static_cast<double>(r.queries));
    series.y.push_back(100.0 * r.accuracy);
  }
  ChartOptions chart;
  chart.title = title;
  chart.x_label = "queries";
  chart.y_label = "held-out accuracy (%)";
  return LinePlotSvg(std::span(&series, 1), chart);
}

}  // namespace

nlohmann::ordered_json ActiveLearnRound::ToJson() const {
  nlohmann::ordered_json j;
  j["round"] = round;
  j["queries"] = queries;
  j["verdicts"] = verdicts;
  j["skipped"] = skipped;
  j["equal"] = equal;
  j["pairs"] = pairs;
  j["accuracy"] = accuracy;
  j["nll"] = nll;
  j["agent_accuracy"] = agent_accuracy;
  j["epochs"] = epochs;
  j["select_seconds"] = select_seconds;
  j["label_seconds"] = label_seconds;
  j["fit_seconds"] = fit_seconds;
  j["score_seconds"] = score_seconds;
  j["round_seconds"] = round_seconds;
  return j;
}

ActiveLearnRound ActiveLearnRound::FromJson(const nlohmann::ordered_json& j) {
  ActiveLearnRound r;
  r.round = j.at("round");
  r.queries = j.at("queries");
  r.verdicts = j.at("verdicts");
  r.skipped = j.at("skipped");
  r.equal = j.at("equal");
  r.pairs = j.at("pairs");
  r.accuracy = j.at("accuracy");
  r.nll = j.at("nll");
  r.agent_accuracy = j.at("agent_accuracy");
  r.epochs = j.at("epochs");
  r.select_seconds = j.at("select_seconds");
  r.label_seconds = j.at("label_seconds");
  r.fit_seconds = j.at("fit_seconds");
  r.score_seconds = j.at("score_seconds");
  r.round_seconds = j.at("round_seconds");
  return r;
}

bool ActiveLearnOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& text) {
    if (error) *error = text;
    return false;
  };
  if (pool_path.empty()) return fail("no pool of episodes (pool)");
  if (heldout_path.empty()) return fail("no held-out episodes (heldout)");
  if (evaluator.empty()) return fail("no evaluator (the criterion the teacher judges by)");
  if (model.empty()) return fail("no reward model (model)");
  if (initial < 1) return fail(fmt::format("initial {} must be >= 1", initial));
  if (batch < 1) return fail(fmt::format("batch {} must be >= 1", batch));
  if (!(growth == 0.0 || (growth > 1.0 && std::isfinite(growth)))) {
    return fail(fmt::format("growth {} must be 0 (a fixed batch) or > 1", growth));
  }
  if (budget < initial) {
    return fail(fmt::format("budget {} is below the initial set of {} queries; give a budget of at least {}", budget,
                            initial, initial));
  }
  if (ensemble < 1) return fail(fmt::format("ensemble {} must be >= 1", ensemble));
  if (stop_after_rounds < 0) return fail(fmt::format("stop_after_rounds {} must be >= 0", stop_after_rounds));
  std::string training_error;
  if (!training.IsValid(&training_error)) return fail(training_error);
  if (out_dir.empty()) return fail("no output folder (out)");
  return true;
}

std::string ActiveLearnSummary::BriefReport() const {
  if (rounds.empty()) return "no round finished";
  const ActiveLearnRound& last = rounds.back();
  return fmt::format("'{}': {} rounds, {} queries ({} verdicts): held-out accuracy {:.2f} % over {} pairs (NLL {:.4f}){}",
                     criterion, rounds.size(), last.queries, last.verdicts, 100.0 * last.accuracy, heldout_pairs, last.nll,
                     finished ? "" : "; stopped before the budget was spent (--resume continues)");
}

ActiveLearnSummary ActiveLearnStage(const ActiveLearnOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw ConfigError("active-learn: " + error);
  CheckOutputFolder(options.out_dir, {{"--pool", options.pool_path}, {"--heldout", options.heldout_path}},
                    RunFolderNames(kActiveLearnFiles));
  std::error_code ec;
  if (fs::exists(options.out_dir + "/report.md", ec)) {
    throw ConfigError("active-learn: " + options.out_dir + " already holds a finished run (report.md); choose another --out");
  }
  Registry& registry = GivenOrLoaded(options.registry);
  const YAML::Node model_params = options.model_params ? options.model_params : YAML::Node(YAML::NodeType::Map);
  auto model = registry.Create<RewardModel>(options.model, model_params);
  const FeedbackLevel level = options.level.empty() ? model->DefaultLevel() : FeedbackLevelFromString(options.level);
  const auto evaluator = registry.Create<Evaluator>(options.evaluator);
  const auto teacher = registry.Create<Teacher>(options.teacher, options.teacher_params);
  teacher->Attach(evaluator);
  const auto selector = registry.Create<QuerySelector>(options.selector, options.selector_params);
  // Round 0 has no model to choose by.
  const auto first_selector = registry.Create<QuerySelector>("uniform");
  if (selector->MinimumMembers() > options.ensemble) {
    throw ConfigError(fmt::format("active-learn: selector '{}' needs an ensemble of at least {} members (the spread of "
                                  "their predictions is what it selects by); --ensemble {} given",
                                  options.selector, selector->MinimumMembers(), options.ensemble));
  }
  {
    const std::string pool_print = EpisodeReader(options.pool_path).Fingerprint();
    if (pool_print == EpisodeReader(options.heldout_path).Fingerprint()) {
      throw ConfigError("active-learn: --heldout " + options.heldout_path + " holds the same episodes as --pool " +
                        options.pool_path + " (dataset " + pool_print +
                        "); score on episodes the pool does not hold (another rollout seed)");
    }
  }

  // Everything is loaded and checked before the run folder exists.
  const auto load_start = Clock::now();
  EncodedPool pool;
  std::unordered_map<uint64_t, int64_t> pool_by_state;
  pool.data = LoadEpisodes(options.pool_path, *model, RoundSeed(options.seed, kInitStream, 0), [&](const EpisodeRecord& r) {
    pool.file_index.emplace(r.id, static_cast<int64_t>(pool.file_index.size()));
    pool_by_state.emplace(InitialStateHash(r), r.id);
  });
  pool.reader = std::make_unique<EpisodeReader>(options.pool_path);
  EncodedHeldout heldout;
  std::vector<LabelRecord> heldout_labels;
  heldout.data = LoadEpisodes(options.heldout_path, *model, 1, [&](const EpisodeRecord& r) {
    const auto same = pool_by_state.find(InitialStateHash(r));
    if (same != pool_by_state.end()) {
      throw ConfigError(fmt::format("active-learn: episode {} of --heldout {} starts as episode {} of --pool {} (the same "
                                    "initial state: rollouts with one seed play the same episodes); score on episodes "
                                    "the pool does not hold (another rollout seed)",
                                    r.id, options.heldout_path, same->second, options.pool_path));
    }
    heldout_labels.push_back(evaluator->Evaluate(r));
  });
  heldout.agent_pairs = AgentLevelPairs(heldout_labels);
  if (heldout.agent_pairs.empty()) {
    throw ConfigError("active-learn: the " + std::to_string(heldout_labels.size()) + " episodes of --heldout " +
                      options.heldout_path + " give no agent-level pairs under '" + options.evaluator +
                      "' (every agent good, or every one poor): nothing to score on");
  }
  if (level == FeedbackLevel::kTeam) {
    heldout.team_pairs = TeamLevelPairs(heldout_labels, heldout.agent_pairs.size(), kHeldoutTeamSeed);
  }
  const std::vector<PreferencePair>& scored_pairs = level == FeedbackLevel::kAgent ? heldout.agent_pairs : heldout.team_pairs;
  const double load_seconds = Seconds(load_start);

  YAML::Node config(YAML::NodeType::Map);
  config["pool"] = options.pool_path;
  config["pool_dataset"] = pool.data.dataset;
  config["heldout"] = options.heldout_path;
  config["heldout_dataset"] = heldout.data.dataset;
  config["evaluator"] = options.evaluator;
  config["teacher"] = YAML::Node(YAML::NodeType::Map);
  config["teacher"]["name"] = options.teacher;
  config["teacher"]["params"] = YAML::Clone(teacher->ResolvedParams().Yaml());
  config["selector"] = YAML::Node(YAML::NodeType::Map);
  config["selector"]["name"] = options.selector;
  config["selector"]["params"] = YAML::Clone(selector->ResolvedParams().Yaml());
  config["ensemble"] = options.ensemble;
  config["model"] = YAML::Node(YAML::NodeType::Map);
  config["model"]["name"] = options.model;
  config["model"]["params"] = YAML::Clone(model->ResolvedParams().Yaml());
  config["feedback_level"] = ToString(level);
  config["initial"] = options.initial;
  config["batch"] = options.batch;
  config["growth"] = options.growth;
  config["budget"] = options.budget;
  config["warm_start"] = options.warm_start;
  config["seed"] = options.seed;
  config["training"] = RewardTrainingOptionsYaml(options.training);
  const RunDirectory run = RunDirectory::Open(options.out_dir, config, options.resume,
                                              {{"pool", options.pool_path}, {"heldout", options.heldout_path}});
  CreateOutputFolder(run.File("labels"));
  LoopState state = options.resume && fs::exists(run.File("state.json"), ec) ? ReadState(run, level) : LoopState{};
  Log().info("active-learn: {} {}-level queries of '{}' from {} ({} episodes), scored on {} held-out pairs of {}; "
             "model {}, loaded in {:.1f} s{}",
             options.budget, ToString(level), options.evaluator, options.pool_path, pool.data.episodes.size(),
             scored_pairs.size(), options.heldout_path, options.model, load_seconds,
             state.rounds.empty() ? "" : fmt::format("; resuming after round {}", state.rounds.back().round));

  std::shared_ptr<RewardModel> fitted;
  if (!state.rounds.empty()) fitted = RewardModel::Load(run.CheckpointPath(state.rounds.back().queries), registry);
  ActiveLearnSummary summary;
  summary.criterion = options.evaluator;
  summary.heldout_pairs = static_cast<int64_t>(scored_pairs.size());
  int finished_here = 0;
  while (static_cast<int64_t>(state.asked.size()) < options.budget) {
    const int round = static_cast<int>(state.rounds.size());
    const auto round_start = Clock::now();
    const int64_t count = RoundQueries(options, round, static_cast<int64_t>(state.asked.size()));
    // The uniform selector reads no rewards: the pool's forward pass is spared for it.
    const bool by_model = fitted && round > 0 && selector->ComponentName() != "uniform";
    const SelectionInput selection = SelectionOf(pool, state, level, by_model ? MemberRewards(*fitted, pool.data)
                                                                               : std::vector<std::vector<std::vector<float>>>{});
    const std::vector<Query> queries = (round == 0 ? *first_selector : *selector)
                                           .Select(selection, static_cast<int>(count), RoundSeed(options.seed, kSelectStream, round));
    const double select_seconds = Seconds(round_start);
    if (queries.empty()) {
      Log().warn("active-learn: the pool has no query left to ask after {} queries", state.asked.size());
      break;
    }
    const auto label_start = Clock::now();
    AnswerQueries(pool, *teacher, level, queries, DeriveSeed(options.seed, kTeachStream), state);
    const double label_seconds = Seconds(label_start);

    const auto fit_start = Clock::now();
    RewardTrainingOptions training = options.training;
    training.level = level;
    training.seed = RoundSeed(options.seed, kFitStream, round);
    // Each member carves its own validation part (seed + k), as fit-reward --ensemble's members do,
    // so that between them the members learn from every label; member 0's carve is a single model's.
    const int members = options.ensemble;
    std::vector<RoundPairs> member_pairs;
    for (int k = 0; k < members; ++k) {
      const uint64_t carve_seed = RoundSeed(options.seed, kRoundCarveStream, round) + static_cast<uint64_t>(k);
      member_pairs.push_back(PairsOfRound(state, level, training.validation_fraction, carve_seed));
      if (member_pairs.back().train.empty() || member_pairs.back().validation.empty()) {
        throw ConfigError(fmt::format("active-learn: after {} queries the labels give {} training and {} validation pairs "
                                      "under '{}'; both need pairs (a larger --initial)",
                                      state.asked.size(), member_pairs.back().train.size(),
                                      member_pairs.back().validation.size(), options.evaluator));
      }
    }
    const RoundPairs& pairs = member_pairs.front();
    if (!options.warm_start || !fitted) {
      if (members > 1) {
        fitted = std::make_shared<RewardEnsemble>(registry, options.model, model_params, members);
      } else {
        fitted = registry.Create<RewardModel>(options.model, model_params);
      }
      fitted->Configure(pool.data.inputs, RoundSeed(options.seed, kInitStream, round));  // member k: seed + k
    }
    // Members differ in their initialisation, batch order (seed + k) and validation part.
    PairTrainingResult fit;
    auto* ensemble = dynamic_cast<RewardEnsemble*>(fitted.get());
    for (int k = 0; k < members; ++k) {
      PairTrainingInput input;
      input.train_pairs = member_pairs[k].train;
      input.validation_pairs = member_pairs[k].validation;
      input.train_episodes = member_pairs[k].train_episodes;
      input.validation_episodes = member_pairs[k].validation_episodes;
      RewardTrainingOptions member = training;
      member.seed = training.seed + static_cast<uint64_t>(k);
      const PairTrainingResult member_fit = TrainOnPairs(ensemble ? ensemble->Member(k) : *fitted, pool.data, input, member);
      if (k == 0) fit = member_fit;
    }
    std::vector<std::size_t> labelled;
    for (const int64_t id : pairs.train_episodes) labelled.push_back(pool.data.index.at(id));
    fitted->SetScale(RewardScaleOver(pool.data, PredictRewards(*fitted, pool.data, 64, labelled), pairs.train_episodes));
    const double fit_seconds = Seconds(fit_start);

    const auto score_start = Clock::now();
    const auto rewards = PredictRewards(*fitted, heldout.data);
    const PairScores scores = ScorePairs(heldout.data, rewards, scored_pairs);
    ActiveLearnRound row;
    row.round = round;
    row.queries = static_cast<int64_t>(state.asked.size());
    row.verdicts = state.verdicts;
    row.skipped = state.skipped;
    row.equal = state.equal;
    row.pairs = static_cast<int64_t>(pairs.train.size() + pairs.validation.size());
    row.accuracy = scores.accuracy;
    row.nll = scores.nll;
    row.agent_accuracy =
        level == FeedbackLevel::kAgent ? scores.accuracy : ScorePairs(heldout.data, rewards, heldout.agent_pairs).accuracy;
    row.epochs = fit.epochs;
    row.select_seconds = select_seconds;
    row.label_seconds = label_seconds;
    row.fit_seconds = fit_seconds;
    row.score_seconds = Seconds(score_start);
    row.round_seconds = Seconds(round_start);
    state.rounds.push_back(row);

    // The round's files, then state.json: a kill before it leaves the previous round committed.
    WriteLabels(LabelsPath(run, round), state, level);
    fitted->Save(run.CheckpointPath(row.queries), {{"pool", options.pool_path},
                                                  {"dataset", pool.data.dataset},
                                                  {"criterion", options.evaluator},
                                                  {"feedback_level", ToString(level)}});
    WriteFileAtomically(run.File("rounds.csv"), RoundsCsv(state.rounds));
    WriteFileAtomically(run.File("curve.svg"),
                        CurveSvg(state.rounds, fmt::format("Held-out accuracy, '{}', {}-level, {} selection", options.evaluator,
                                                           ToString(level), options.selector)));
    WriteFileAtomically(run.File("state.json"), StateJson(state).dump(1) + "\n");
    Log().info("round {:>3} | {:>6} queries, {} verdicts | {} pairs | held-out accuracy {:.2f} % (NLL {:.4f}) | fit {:.1f} s "
               "({} epochs), select {:.2f} s, label {:.2f} s, score {:.1f} s",
               round, row.queries, row.verdicts, row.pairs, 100.0 * row.accuracy, row.nll, fit_seconds, fit.epochs,
               select_seconds, label_seconds, row.score_seconds);
    if (options.stop_after_rounds > 0 && ++finished_here >= options.stop_after_rounds &&
        static_cast<int64_t>(state.asked.size()) < options.budget) {
      summary.rounds = state.rounds;
      summary.model_path = run.CheckpointPath(row.queries);
      Log().info("active-learn: stopped after {} rounds of this invocation (--resume continues)", finished_here);
      return summary;
    }
  }
  summary.rounds = state.rounds;
  summary.finished = true;
  if (state.rounds.empty()) throw ConfigError("active-learn: the pool " + options.pool_path + " has no query to ask");
  summary.model_path = run.File("reward_model.h5");
  fs::copy_file(run.CheckpointPath(state.rounds.back().queries), summary.model_path + ".tmp",
                fs::copy_options::overwrite_existing);
  fs::rename(summary.model_path + ".tmp", summary.model_path);

  nlohmann::ordered_json json;
  json["criterion"] = options.evaluator;
  json["feedback_level"] = ToString(level);
  json["selector"] = options.selector;
  json["teacher"] = options.teacher;
  json["model"] = options.model;
  json["heldout_pairs"] = scored_pairs.size();
  json["load_seconds"] = load_seconds;
  json["final"] = state.rounds.back().ToJson();
  json["rounds"] = nlohmann::ordered_json::array();
  for (const ActiveLearnRound& r : state.rounds) json["rounds"].push_back(r.ToJson());
  WriteFileAtomically(run.File("summary.json"), json.dump(2) + "\n");

  std::string table = "| round | queries | verdicts | skipped | equal | pairs | accuracy | NLL | fit s | round s |\n"
                      "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ActiveLearnRound& r : state.rounds) {
    table += fmt::format("| {} | {} | {} | {} | {} | {} | {:.2f} % | {:.4f} | {:.1f} | {:.2f} |\n", r.round, r.queries,
                         r.verdicts, r.skipped, r.equal, r.pairs, 100.0 * r.accuracy, r.nll, r.fit_seconds, r.round_seconds);
  }
  const ActiveLearnRound& last = state.rounds.back();
  const std::string report = fmt::format(
      "# Active learning: `{}` on `{}`, {}-level\n\n"
      "- Pool {} ({} episodes), held-out set {} ({} {}-level pairs, labelled by `{}`).\n"
      "- Teacher `{}`, selector `{}`; {} initial queries, then {} per round{}; budget {}; refit {}; seed {}.\n"
      "- **Final held-out accuracy {:.2f} %** (NLL {:.4f}) after {} queries holding {} verdicts ({} skipped, {} equal).\n\n"
      "{}\n"
      "Files: `rounds.csv`, `curve.svg`, `labels/round_NNN.jsonl` (the labels after each round), "
      "`checkpoints/step_<queries>.h5` (the model after each round), `reward_model.h5` (the last), `summary.json`, "
      "`config.yaml`.\n",
      options.model, options.evaluator, ToString(level), options.pool_path, pool.data.episodes.size(), options.heldout_path,
      scored_pairs.size(), ToString(level), options.evaluator, options.teacher, options.selector, options.initial,
      options.batch, options.growth > 1.0 ? fmt::format(" (at least; x{:g} growth)", options.growth) : "", options.budget,
      options.warm_start ? "from the previous round's weights" : "from scratch", options.seed, 100.0 * last.accuracy,
      last.nll, last.queries, last.verdicts, last.skipped, last.equal, table);
  WriteFileAtomically(run.File("report.md"), report);
  Log().info("active-learn: {}", summary.BriefReport());
  return summary;
}

}  // namespace prefmarl

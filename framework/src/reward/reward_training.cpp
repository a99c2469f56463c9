#include "prefmarl/reward/reward_training.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <unordered_set>

#include <fmt/format.h>

#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/random.hpp"
#include "prefmarl/core/stopwatch.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/optim.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"

namespace prefmarl {
namespace {

// Streams of the run's seed, so that noise, carve-out, order and initialisation are independent.
constexpr uint64_t kNoiseStream = 0x401, kCarveStream = 0xca7e, kOrderStream = 0x0de7, kTeamStream = 0x7ea3,
                   kAugmentStream = 0xa097, kBootstrapStream = 0xb007;

double Softplus(double x) { return x > 0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x)); }

// Rewards of both sides of a pair: one agent, or the sum over the team.
double Side(const RewardData& data, const std::vector<std::vector<float>>& rewards, int64_t episode, int32_t agent) {
  const std::vector<float>& r = rewards[data.index.at(episode)];
  if (agent >= 0) return r[agent];
  return std::accumulate(r.begin(), r.end(), 0.0);
}

// The given pairs of the held-out part (its episodes are never in a training pair).
std::vector<PreferencePair> HeldOutGivenPairs(const RewardData& data, const EpisodeSplit& split) {
  std::vector<PreferencePair> pairs;
  for (const PreferencePair& pair : data.given_pairs) {
    if (!split.IsTrain(pair.better_episode)) pairs.push_back(pair);
  }
  return pairs;
}

// Per episode of data, in its order: 1 if it is in the split's held-out part.
std::vector<uint8_t> HeldOutFlags(const RewardData& data, const EpisodeSplit& split) {
  std::vector<uint8_t> flags(data.episodes.size());
  for (std::size_t k = 0; k < flags.size(); ++k) flags[k] = split.IsTrain(data.episodes[k].id) ? 0 : 1;
  return flags;
}

std::vector<LabelRecord> RecordsOf(const RewardData& data, std::span<const int64_t> ids) {
  std::vector<LabelRecord> out;
  out.reserve(ids.size());
  for (const int64_t id : ids) out.push_back(data.labels[data.index.at(id)]);
  return out;
}

// The training part of an epoch: batches of episode positions in data, each batch with its pairs
// as rows of the batch's scores (agent level) or of its team scores (team level).
struct Batch {
  std::vector<const EncodedEpisode*> episodes;
  std::vector<int32_t> better, worse;  // rows of the scores (agent) or of the team scores (team)
  std::vector<int32_t> team_of_row;    // team level: score row -> batch episode
  // Agent level with cross_episode_weight: every (good, poor) pair of agents of two episodes.
  std::vector<int32_t> cross_better, cross_worse;
};

class BatchMaker {
 public:
  BatchMaker(const RewardData& data, std::span<const PreferencePair> pairs, FeedbackLevel level, int batch_episodes)
      : data_(data), pairs_(pairs.begin(), pairs.end()), level_(level), batch_episodes_(batch_episodes) {
    if (level == FeedbackLevel::kAgent) {
      for (std::size_t k = 0; k < pairs_.size(); ++k) by_episode_[pairs_[k].better_episode].push_back(k);
      for (const auto& [id, list] : by_episode_) episodes_.push_back(id);
      std::sort(episodes_.begin(), episodes_.end());
    } else {
      std::unordered_set<int64_t> episodes;
      for (const auto& p : pairs_) {
        episodes.insert(p.better_episode);
        episodes.insert(p.worse_episode);
      }
      episodes_in_pairs_ = episodes.size();
    }
  }

  // Agent level, every episode of `ids` whether it has pairs or not (distillation's batches).
  BatchMaker(const RewardData& data, std::span<const int64_t> ids, int batch_episodes)
      : data_(data), level_(FeedbackLevel::kAgent), batch_episodes_(batch_episodes), episodes_(ids.begin(), ids.end()) {
    for (const int64_t id : ids) by_episode_[id];
    std::sort(episodes_.begin(), episodes_.end());
  }

  // Agent level: also give each batch the pairs across its episodes (CrossEpisodePairs).
  void SetCrossEpisodePairs(bool on) { cross_episode_ = on; }

  std::vector<Batch> Epoch(Rng& rng) {
    std::vector<Batch> batches;
    const int P = data_.inputs.num_learning;
    if (level_ == FeedbackLevel::kAgent) {
      std::vector<int64_t> order = episodes_;
      Shuffle(order, rng);
      // Episodes of similar length share a batch (less padding), within windows of 16 batches so
      // that the order stays random.
      const std::size_t window = static_cast<std::size_t>(batch_episodes_) * 16;
      for (std::size_t begin = 0; begin < order.size(); begin += window) {
        const auto first = order.begin() + static_cast<std::ptrdiff_t>(begin);
        const auto last = order.begin() + static_cast<std::ptrdiff_t>(std::min(order.size(), begin + window));
        std::stable_sort(first, last, [&](int64_t a, int64_t b) { return data_.Episode(a).length < data_.Episode(b).length; });
      }
      for (std::size_t begin = 0; begin < order.size(); begin += batch_episodes_) {
        Batch batch;
        const std::size_t end = std::min(order.size(), begin + batch_episodes_);
        std::vector<PreferencePair> within;
        std::unordered_map<int64_t, int32_t> position;
        for (std::size_t j = begin; j < end; ++j) {
          const int32_t b = static_cast<int32_t>(j - begin);
          batch.episodes.push_back(&data_.Episode(order[j]));
          if (cross_episode_) position[order[j]] = b;
          for (const std::size_t k : by_episode_.at(order[j])) {
            batch.better.push_back(b * P + pairs_[k].better_agent);
            batch.worse.push_back(b * P + pairs_[k].worse_agent);
            if (cross_episode_) within.push_back(pairs_[k]);
          }
        }
        for (const PreferencePair& p : CrossEpisodePairs(within)) {
          batch.cross_better.push_back(position.at(p.better_episode) * P + p.better_agent);
          batch.cross_worse.push_back(position.at(p.worse_episode) * P + p.worse_agent);
        }
        batches.push_back(std::move(batch));
      }
    } else {
      // An epoch takes as many pairs as there are training episodes (twice the episodes an
      // agent-level epoch scores: each pair needs two), continuing through one shuffled order of
      // all pairs: a pass over every team pair would score each episode ~2 x pairs/episodes times.
      const std::size_t per_batch = std::max(1, batch_episodes_ / 2);
      const std::size_t per_epoch = std::min(pairs_.size(), std::max<std::size_t>(per_batch, episodes_in_pairs_));
      std::vector<std::size_t> chosen;
      while (chosen.size() < per_epoch) {
        if (next_pair_ == team_order_.size()) {
          team_order_.resize(pairs_.size());
          std::iota(team_order_.begin(), team_order_.end(), std::size_t{0});
          Shuffle(team_order_, rng);
          next_pair_ = 0;
        }
        chosen.push_back(team_order_[next_pair_++]);
      }
      for (std::size_t begin = 0; begin < chosen.size(); begin += per_batch) {
        Batch batch;
        std::unordered_map<int64_t, int32_t> slot;
        auto slot_of = [&](int64_t id) {
          const auto [it, added] = slot.emplace(id, static_cast<int32_t>(batch.episodes.size()));
          if (added) batch.episodes.push_back(&data_.Episode(id));
          return it->second;
        };
        for (std::size_t j = begin; j < std::min(chosen.size(), begin + per_batch); ++j) {
          const PreferencePair& pair = pairs_[chosen[j]];
          batch.better.push_back(slot_of(pair.better_episode));
          batch.worse.push_back(slot_of(pair.worse_episode));
        }
        for (std::size_t b = 0; b < batch.episodes.size(); ++b) {
          for (int i = 0; i < P; ++i) batch.team_of_row.push_back(static_cast<int32_t>(b));
        }
        batches.push_back(std::move(batch));
      }
    }
    Shuffle(batches, rng);
    return batches;
  }

 private:
  template <typename T>
  static void Shuffle(std::vector<T>& v, Rng& rng) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.Below(static_cast<uint32_t>(i))]);
  }

  const RewardData& data_;
  std::vector<PreferencePair> pairs_;
  FeedbackLevel level_;
  int batch_episodes_;
  std::vector<int64_t> episodes_;
  std::unordered_map<int64_t, std::vector<std::size_t>> by_episode_;
  // Team level: the shuffled order of all pairs, and how far the epochs have taken it.
  std::size_t episodes_in_pairs_ = 0, next_pair_ = 0;
  std::vector<std::size_t> team_order_;
  bool cross_episode_ = false;
};

std::vector<nn::Matrix> CopyValues(std::span<nn::Parameter* const> params) {
  std::vector<nn::Matrix> out;
  for (const nn::Parameter* p : params) out.push_back(p->value);
  return out;
}

// The pairs of a bootstrap resample of the episodes `fit` (as many draws with replacement as
// there are episodes): each pair as often as the product of its episodes' draws (one factor for
// a pair within one episode), in the order of `pairs`.
std::vector<PreferencePair> BootstrapPairs(std::span<const PreferencePair> pairs, std::span<const int64_t> fit,
                                           uint64_t seed) {
  Rng rng(seed);
  std::unordered_map<int64_t, std::size_t> draws;
  for (std::size_t k = 0; k < fit.size(); ++k) ++draws[fit[rng.Below(static_cast<uint32_t>(fit.size()))]];
  auto drawn = [&](int64_t id) {
    const auto it = draws.find(id);
    return it == draws.end() ? std::size_t{0} : it->second;
  };
  std::vector<PreferencePair> out;
  for (const PreferencePair& pair : pairs) {
    const std::size_t copies = pair.level == FeedbackLevel::kAgent
                                   ? drawn(pair.better_episode)
                                   : drawn(pair.better_episode) * drawn(pair.worse_episode);
    out.insert(out.end(), copies, pair);
  }
  return out;
}

// The fixed 80/20 split of the data's episodes (by episode group for given pairs).
EpisodeSplit FixedSplit(const RewardData& data) {
  std::vector<int64_t> ids;
  for (const auto& e : data.episodes) ids.push_back(e.id);
  return data.given_pairs.empty() ? SplitByEpisode(ids) : SplitByEpisodeGroup(data.given_pairs, ids);
}

}  // namespace

int64_t RewardData::FeatureBytes() const {
  int64_t bytes = 0;
  for (const auto& e : episodes) bytes += static_cast<int64_t>(e.features.size() * sizeof(float) + e.action.size());
  return bytes;
}

namespace {

// Opens the dataset, configures `model` for its environment (or checks that it fits) and encodes
// the episodes whose id is in `wanted` (null: every episode), in file order, calling `check` on each
// record first.
RewardData ReadLabelledEpisodes(const std::string& episodes_path, const std::unordered_map<int64_t, std::size_t>* wanted,
                                RewardModel& model, uint64_t init_seed,
                                const std::function<void(const EpisodeRecord&)>& check) {
  const EpisodeReader reader(episodes_path);
  const EpisodeFileHeader& header = reader.Header();
  RewardData data;
  data.episodes_path = episodes_path;
  data.dataset = reader.Fingerprint();
  // The file records the number of actions; one written before it did is asked of its environment.
  const int num_actions =
      header.num_actions > 0
          ? header.num_actions
          : LoadedRegistry().Create<Environment>(header.environment, YAML::Load(header.params_yaml))->Spec().num_actions;
  const RewardModelInputs inputs{header.environment, header.num_learning, header.num_agents, header.obs_size,
                                 num_actions};
  if (!model.Configured()) {
    model.Configure(inputs, init_seed);
  } else if (!(model.Inputs() == inputs)) {
    throw ConfigError("reward model '" + model.ComponentName() + "' was made for another environment than " +
                      episodes_path + " (" + header.environment + ", " + std::to_string(header.num_learning) +
                      " learning agents of " + std::to_string(header.num_agents) + ")");
  }
  data.inputs = inputs;
  for (int64_t i = 0; i < reader.NumEpisodes(); ++i) {
    const EpisodeRecord record = reader.Read(i);
    if (wanted && !wanted->count(record.id)) continue;
    if (check) check(record);
    if (data.index.count(record.id)) {
      throw FileError(episodes_path + ": episode id " + std::to_string(record.id) + " appears twice");
    }
    data.index.emplace(record.id, data.episodes.size());
    data.episodes.push_back(model.Encode(record));
  }
  return data;
}

// "L.jsonl:7" for a record read from line 7 of the label file, else the file.
std::string RecordWhere(const std::string& labels_path, int line) {
  return line > 0 ? labels_path + ":" + std::to_string(line) : labels_path;
}

// The refusal of a record that names episode `id`, which the dataset does not hold. Only a record
// that names no dataset may be of another one: one that names this dataset is wrong itself.
void RefuseUnheldEpisode(const RewardData& data, const std::string& labels_path, int line, int64_t id,
                         bool names_dataset) {
  throw ConfigError(RecordWhere(labels_path, line) + ": episode " + std::to_string(id) + " is not in " +
                    data.episodes_path + " (" + std::to_string(EpisodeReader(data.episodes_path).NumEpisodes()) + " episodes)" +
                    (names_dataset ? "" : "; the labels name no episode dataset, so they may be another dataset's"));
}

}  // namespace

RewardData LoadEpisodes(const std::string& episodes_path, RewardModel& model, uint64_t init_seed,
                        const std::function<void(const EpisodeRecord&)>& visit) {
  return ReadLabelledEpisodes(episodes_path, nullptr, model, init_seed, visit);
}

RewardData LoadRewardData(const std::string& episodes_path, const std::string& labels_path,
                          std::vector<LabelRecord> labels, RewardModel& model, uint64_t init_seed) {
  if (labels.empty()) throw ConfigError(labels_path + ": no label records");
  const std::string criterion = labels.front().criterion;
  std::unordered_map<int64_t, std::size_t> label_of;
  for (std::size_t k = 0; k < labels.size(); ++k) {
    if (labels[k].criterion != criterion) {
      throw ConfigError(labels_path + ": labels mix criteria '" + criterion + "' and '" + labels[k].criterion +
                        "' (record " + std::to_string(k + 1) + "); train on one criterion at a time");
    }
    if (!label_of.emplace(labels[k].episode, k).second) {
      throw ConfigError(labels_path + ": episode " + std::to_string(labels[k].episode) + " is labelled twice (criterion '" +
                        criterion + "')");
    }
  }
  // The fingerprint check comes before any episode is encoded.
  RequireLabelsMatchDataset(labels, labels_path, EpisodeReader(episodes_path).Fingerprint(), episodes_path);
  std::vector<LabelRecord> ordered;
  RewardData data = ReadLabelledEpisodes(episodes_path, &label_of, model, init_seed, [&](const EpisodeRecord& record) {
    const LabelRecord& label = labels[label_of.at(record.id)];
    if (static_cast<int>(label.agents.size()) != record.num_learning) {
      throw ConfigError(RecordWhere(labels_path, label.line) + ": the record of episode " + std::to_string(record.id) +
                        " gives verdicts of " + std::to_string(label.agents.size()) + " agents; the episode in " +
                        episodes_path + " has " + std::to_string(record.num_learning) +
                        (label.dataset.empty() ? "; the labels name no episode dataset, so they may be another dataset's"
                                               : ""));
    }
    ordered.push_back(label);
  });
  for (const LabelRecord& label : labels) {
    if (!data.index.count(label.episode)) {
      RefuseUnheldEpisode(data, labels_path, label.line, label.episode, !label.dataset.empty());
    }
  }
  data.criterion = criterion;
  data.labels = std::move(ordered);
  return data;
}

RewardData LoadRewardData(const std::string& episodes_path, const std::string& labels_path,
                          std::vector<TeamLabelRecord> records, RewardModel& model, uint64_t init_seed) {
  if (records.empty()) throw ConfigError(labels_path + ": no team-level records");
  const std::string criterion = records.front().criterion;
  const std::string fingerprint = EpisodeReader(episodes_path).Fingerprint();
  std::unordered_map<int64_t, std::size_t> named;
  for (std::size_t k = 0; k < records.size(); ++k) {
    const TeamLabelRecord& r = records[k];
    if (r.criterion != criterion) {
      throw ConfigError(labels_path + ": records mix criteria '" + criterion + "' and '" + r.criterion + "' (record " +
                        std::to_string(k + 1) + "); train on one criterion at a time");
    }
    if (!r.dataset.empty() && r.dataset != fingerprint) {
      throw FileError(labels_path + ": the records judge episode dataset " + r.dataset + " (record " +
                      std::to_string(k + 1) + ", episodes " + std::to_string(r.better) + " and " +
                      std::to_string(r.worse) + "), but " + episodes_path + " is dataset " + fingerprint +
                      "; use the episode file they were made on");
    }
    named.emplace(r.better, named.size());
    named.emplace(r.worse, named.size());
  }
  RewardData data = ReadLabelledEpisodes(episodes_path, &named, model, init_seed, [](const EpisodeRecord&) {});
  for (const TeamLabelRecord& r : records) {
    for (const int64_t id : {r.better, r.worse}) {
      if (!data.index.count(id)) RefuseUnheldEpisode(data, labels_path, r.line, id, !r.dataset.empty());
    }
  }
  data.criterion = criterion;
  for (const TeamLabelRecord& r : records) data.given_pairs.push_back(PreferencePair::Teams(r.better, r.worse));
  return data;
}

bool RewardTrainingOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& text) {
    if (error) *error = text;
    return false;
  };
  if (!(noise >= 0.0 && noise <= 1.0)) return fail(fmt::format("noise {} must lie in [0, 1]", noise));
  if (max_epochs < 1) return fail(fmt::format("max_epochs {} must be >= 1", max_epochs));
  if (patience < 1) return fail(fmt::format("patience {} must be >= 1", patience));
  if (min_steps < 0) return fail(fmt::format("min_steps {} must be >= 0", min_steps));
  if (batch_episodes < 2) return fail(fmt::format("batch_episodes {} must be >= 2", batch_episodes));
  if (!(learning_rate > 0.0 && std::isfinite(learning_rate))) return fail(fmt::format("learning_rate {} must be > 0", learning_rate));
  if (!(final_lr_fraction > 0.0 && final_lr_fraction <= 1.0)) {
    return fail(fmt::format("final_lr_fraction {} must lie in (0, 1]", final_lr_fraction));
  }
  if (!(scale_warmup_epochs >= 0.0 && std::isfinite(scale_warmup_epochs))) {
    return fail(fmt::format("scale_warmup_epochs {} must be >= 0", scale_warmup_epochs));
  }
  if (!(max_grad_norm >= 0.0)) return fail(fmt::format("max_grad_norm {} must be >= 0", max_grad_norm));
  if (!(cross_episode_weight >= 0.0 && cross_episode_weight <= 100.0)) {
    return fail(fmt::format("cross_episode_weight {} must lie in [0, 100]", cross_episode_weight));
  }
  if (cross_episode_weight > 0.0 && level != FeedbackLevel::kAgent) {
    return fail(fmt::format("cross_episode_weight {} needs agent-level training (a team-level pair has no verdict per agent)",
                            cross_episode_weight));
  }
  if (!(label_smoothing >= 0.0 && label_smoothing <= 0.49)) {
    return fail(fmt::format("label_smoothing {} must lie in [0, 0.49]", label_smoothing));
  }
  if (!(weight_average >= 0.0 && weight_average <= kMaxWeightAverage)) {
    return fail(fmt::format("weight_average {} must lie in [0, {}]", weight_average, kMaxWeightAverage));
  }
  if (!(validation_fraction > 0.0 && validation_fraction <= 0.5)) {
    return fail(fmt::format("validation_fraction {} must lie in (0, 0.5]", validation_fraction));
  }
  if (threads < 0) return fail(fmt::format("threads {} must be >= 0", threads));
  if (ensemble < 1) return fail(fmt::format("ensemble {} must be >= 1", ensemble));
  return true;
}

std::vector<std::vector<float>> PredictRewards(RewardModel& model, const RewardData& data, int batch_episodes,
                                               std::span<const std::size_t> subset) {
  const int P = data.inputs.num_learning;
  std::vector<std::size_t> order(subset.begin(), subset.end());
  if (subset.empty()) {
    order.resize(data.episodes.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
  }
  // Similar lengths together: less padding; each row's result does not depend on its batch.
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return data.episodes[a].length < data.episodes[b].length; });
  std::vector<std::vector<float>> out(data.episodes.size());
  nn::Tape tape(nn::Tape::Mode::kInference);
  std::vector<const EncodedEpisode*> batch;
  for (std::size_t begin = 0; begin < order.size(); begin += batch_episodes) {
    batch.clear();
    const std::size_t end = std::min(order.size(), begin + batch_episodes);
    for (std::size_t j = begin; j < end; ++j) batch.push_back(&data.episodes[order[j]]);
    tape.Reset();
    const auto scores = tape.Value(model.Score(tape, batch));
    for (std::size_t j = begin; j < end; ++j) {
      std::vector<float>& r = out[order[j]];
      r.resize(P);
      for (int i = 0; i < P; ++i) r[i] = scores(static_cast<int>(j - begin) * P + i, 0);
    }
  }
  return out;
}

PairScores ScorePairs(const RewardData& data, const std::vector<std::vector<float>>& rewards,
                      std::span<const PreferencePair> pairs) {
  PairScores s;
  s.pairs = pairs.size();
  if (pairs.empty()) return s;
  std::size_t correct = 0;
  double nll = 0.0;
  for (const PreferencePair& p : pairs) {
    const double margin = Side(data, rewards, p.better_episode, p.better_agent) -
                          Side(data, rewards, p.worse_episode, p.worse_agent);
    correct += margin > 0.0;
    nll += Softplus(-margin);
  }
  s.accuracy = static_cast<double>(correct) / static_cast<double>(pairs.size());
  s.nll = nll / static_cast<double>(pairs.size());
  return s;
}

namespace {

// Valid options and a model configured for the data, or ConfigError.
void RequireTrainable(const RewardModel& model, const RewardData& data, const RewardTrainingOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw ConfigError("reward training: " + error);
  if (!model.Configured() || !(model.Inputs() == data.inputs)) {
    throw ConfigError("reward training: the model is not configured for the data of " + data.episodes_path);
  }
}

// Mean squared error of `rewards` to `targets` over every agent of `episodes` (both [data position][agent]).
double SquaredError(const RewardData& data, const std::vector<std::vector<float>>& rewards,
                    const std::vector<std::vector<float>>& targets, std::span<const int64_t> episodes) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const int64_t id : episodes) {
    const std::size_t k = data.index.at(id);
    for (std::size_t i = 0; i < rewards[k].size(); ++i) {
      const double d = static_cast<double>(rewards[k][i]) - targets[k][i];
      sum += d * d;
      ++n;
    }
  }
  return n == 0 ? 0.0 : sum / static_cast<double>(n);
}

}  // namespace

RewardScale RewardScaleOver(const RewardData& data, const std::vector<std::vector<float>>& rewards,
                            std::span<const int64_t> episodes) {
  double sum = 0.0, sum_sq = 0.0;
  std::size_t n = 0;
  for (const int64_t id : episodes) {
    for (const float r : rewards[data.index.at(id)]) {
      sum += r;
      sum_sq += static_cast<double>(r) * r;
      ++n;
    }
  }
  RewardScale scale;
  scale.mean = sum / static_cast<double>(n);
  scale.std = std::sqrt(std::max(1e-12, sum_sq / static_cast<double>(n) - scale.mean * scale.mean));
  return scale;
}

EpochPlan PlanEpochs(const RewardTrainingOptions& options, std::size_t steps_per_epoch) {
  EpochPlan plan{options.max_epochs, options.patience};
  const auto steps = static_cast<std::size_t>(options.max_epochs) * std::max<std::size_t>(1, steps_per_epoch);
  if (options.min_steps <= 0 || steps >= static_cast<std::size_t>(options.min_steps)) return plan;
  const std::size_t per_epoch = std::max<std::size_t>(1, steps_per_epoch);
  plan.epochs = static_cast<int>((static_cast<std::size_t>(options.min_steps) + per_epoch - 1) / per_epoch);
  plan.patience = static_cast<int>(
      (static_cast<int64_t>(options.patience) * plan.epochs + options.max_epochs - 1) / options.max_epochs);
  return plan;
}

PairTrainingResult TrainOnPairs(RewardModel& model, const RewardData& data, const PairTrainingInput& input,
                                const RewardTrainingOptions& options) {
  RequireTrainable(model, data, options);
  const bool distilled = input.targets != nullptr;
  if (distilled && (options.level != FeedbackLevel::kAgent || input.targets->size() != data.episodes.size())) {
    throw ConfigError(fmt::format("reward training on {}: distillation fits each agent's reward, at the agent level, "
                                  "to targets of every episode ({} given for {})",
                                  data.episodes_path, input.targets->size(), data.episodes.size()));
  }
  if (input.train_pairs.empty() || input.validation_pairs.empty()) {
    throw ConfigError(fmt::format("reward training on {}: {} training and {} validation pairs; both parts need pairs",
                                  data.episodes_path, input.train_pairs.size(), input.validation_pairs.size()));
  }
  nn::SetNumThreads(options.threads);
  const auto start = Clock::now();
  PairTrainingResult result;
  // What each epoch scores: the validation part (and, for the diagnostic curve, the held-out pairs' episodes).
  std::vector<std::size_t> watched;
  for (const int64_t id : input.validation_episodes) watched.push_back(data.index.at(id));
  if (options.heldout_curve) {
    for (const int64_t id : input.heldout_episodes) watched.push_back(data.index.at(id));
  }
  std::vector<const EncodedEpisode*> fit_episodes;
  for (const int64_t id : input.train_episodes) fit_episodes.push_back(&data.Episode(id));
  model.FitInputStatistics(fit_episodes);

  auto params = model.Network().Parameters();
  // One Adam group per learning-rate scale the model gives its parameters, in order of appearance.
  std::vector<double> group_scales;
  std::vector<std::vector<nn::Parameter*>> groups;
  for (nn::Parameter* p : params) {
    const double scale = model.LearningRateScale(*p, options.level);
    const auto g = static_cast<std::size_t>(std::find(group_scales.begin(), group_scales.end(), scale) - group_scales.begin());
    if (g == group_scales.size()) {
      group_scales.push_back(scale);
      groups.emplace_back();
    }
    groups[g].push_back(p);
  }
  nn::Adam adam;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    adam.AddGroup(groups[g], static_cast<float>(options.learning_rate * group_scales[g]));
  }
  double learning_rate = options.learning_rate;
  BatchMaker batches = distilled ? BatchMaker(data, input.train_episodes, options.batch_episodes)
                                 : BatchMaker(data, input.train_pairs, options.level, options.batch_episodes);
  batches.SetCrossEpisodePairs(!distilled && options.cross_episode_weight > 0.0);
  std::vector<float> batch_targets;
  Rng order_rng(DeriveSeed(options.seed, kOrderStream)), augment_rng(DeriveSeed(options.seed, kAugmentStream));
  std::vector<EncodedEpisode> augmented;  // grow-only: copies reuse their buffers
  std::vector<const EncodedEpisode*> scored;
  nn::Tape tape;
  std::vector<nn::Matrix> best = CopyValues(params), average;
  if (options.weight_average > 0.0) average = best;
  double best_loss = std::numeric_limits<double>::infinity();
  int since_best = 0;
  int64_t episodes_seen = 0;
  double train_seconds = 0.0;
  std::size_t total_steps = 0;
  const std::vector<Batch> first = batches.Epoch(order_rng);
  const std::size_t steps_per_epoch = first.size();
  const EpochPlan plan = PlanEpochs(options, steps_per_epoch);
  std::vector<Batch> epoch_batches = first;
  for (int epoch = 1; epoch <= plan.epochs; ++epoch) {
    if (epoch > 1) epoch_batches = batches.Epoch(order_rng);
    const auto epoch_start = Clock::now();
    double loss_sum = 0.0;
    std::size_t loss_pairs = 0;
    for (const Batch& batch : epoch_batches) {
      const double progress = static_cast<double>(total_steps) / static_cast<double>(steps_per_epoch * plan.epochs);
      learning_rate = options.learning_rate * (1.0 - (1.0 - options.final_lr_fraction) * progress);
      const double warmed = options.scale_warmup_epochs > 0.0
                                ? std::min(1.0, progress * plan.epochs / options.scale_warmup_epochs)
                                : 1.0;
      for (std::size_t g = 0; g < groups.size(); ++g) {
        const double scale = 1.0 + (group_scales[g] - 1.0) * warmed;
        adam.SetLearningRate(static_cast<int>(g), static_cast<float>(learning_rate * scale));
      }
      tape.Reset();
      scored.assign(batch.episodes.begin(), batch.episodes.end());
      if (options.augment) {
        if (augmented.size() < scored.size()) augmented.resize(scored.size());
        for (std::size_t j = 0; j < scored.size(); ++j) {
          if (model.Augment(*scored[j], augmented[j], augment_rng)) scored[j] = &augmented[j];
        }
      }
      nn::Var scores = model.Score(tape, scored);
      if (options.level == FeedbackLevel::kTeam) {
        scores = nn::ScatterAddRows(scores, batch.team_of_row, static_cast<int>(batch.episodes.size()));
      }
      nn::Var loss;
      std::size_t loss_weight = batch.better.size();
      if (distilled) {
        batch_targets.clear();
        for (const EncodedEpisode* episode : batch.episodes) {
          const std::vector<float>& t = (*input.targets)[data.index.at(episode->id)];
          batch_targets.insert(batch_targets.end(), t.begin(), t.end());
        }
        loss = nn::MeanSquaredError(scores, tape.Constant(batch_targets.data(), scores.rows(), 1));
        loss_weight = batch_targets.size();
      } else {
        loss = nn::BradleyTerryLoss(scores, batch.better, batch.worse, static_cast<float>(options.label_smoothing));
      }
      // The reported training NLL stays that of the within-episode pairs.
      const nn::Var reported = loss;
      if (!batch.cross_better.empty()) {  // only with cross_episode_weight, and a batch of two episodes or more
        const nn::Var cross =
            nn::BradleyTerryLoss(scores, batch.cross_better, batch.cross_worse, static_cast<float>(options.label_smoothing));
        loss = nn::Add(loss, nn::Scale(cross, static_cast<float>(options.cross_episode_weight)));
      }
      adam.ZeroGrad();
      tape.Backward(loss);
      if (options.max_grad_norm > 0.0) adam.ClipGradNorm(static_cast<float>(options.max_grad_norm));
      adam.Step();
      if (!average.empty()) {
        // The decay ramps up over the first steps, so the average soon forgets the initial weights.
        const float decay = static_cast<float>(
            std::min(options.weight_average, (1.0 + static_cast<double>(total_steps)) / (10.0 + static_cast<double>(total_steps))));
        for (std::size_t k = 0; k < params.size(); ++k) average[k] = decay * average[k] + (1.0f - decay) * params[k]->value;
      }
      loss_sum += tape.Value(reported)(0, 0) * static_cast<double>(loss_weight);
      loss_pairs += loss_weight;
      episodes_seen += static_cast<int64_t>(batch.episodes.size());
      ++total_steps;
    }
    train_seconds += Seconds(epoch_start);
    // Validation scores the average: swapped in here, swapped back out below for the next epoch.
    for (std::size_t k = 0; k < average.size(); ++k) params[k]->value.swap(average[k]);
    const auto rewards = PredictRewards(model, data, options.batch_episodes * 4, watched);
    const PairScores validation = ScorePairs(data, rewards, input.validation_pairs);
    nlohmann::ordered_json row;
    row["epoch"] = epoch;
    row["max_epochs"] = plan.epochs;
    const double train_loss = loss_sum / static_cast<double>(std::max<std::size_t>(1, loss_pairs));
    // What early stopping watches: the validation pairs' NLL, or a distilled fit's squared error.
    double validation_loss = validation.nll;
    if (distilled) {
      validation_loss = SquaredError(data, rewards, *input.targets, input.validation_episodes);
      row["train_mse"] = train_loss;
      row["validation_mse"] = validation_loss;
    } else {
      row["train_nll"] = train_loss;
    }
    row["validation_nll"] = validation.nll;
    row["validation_accuracy"] = validation.accuracy;
    if (options.heldout_curve) row["heldout_accuracy"] = ScorePairs(data, rewards, input.heldout_pairs).accuracy;
    row["learning_rate"] = static_cast<float>(learning_rate);
    row["seconds"] = Seconds(start);
    result.history.push_back(row);
    if (options.on_epoch) options.on_epoch(row);
    result.epochs = epoch;
    if (validation_loss < best_loss) {
      best_loss = validation_loss;
      best = CopyValues(params);
      result.best_epoch = epoch;
      result.train_nll = distilled ? std::numeric_limits<double>::quiet_NaN() : train_loss;
      result.validation_nll = validation.nll;
      if (distilled) {
        result.train_mse = train_loss;
        result.validation_mse = validation_loss;
      }
      since_best = 0;
    } else if (++since_best >= plan.patience) {
      break;
    }
    for (std::size_t k = 0; k < average.size(); ++k) params[k]->value.swap(average[k]);
  }
  for (std::size_t k = 0; k < params.size(); ++k) params[k]->value = best[k];
  result.seconds = Seconds(start);
  result.episodes_per_second = static_cast<double>(episodes_seen) / std::max(train_seconds, 1e-9);
  return result;
}

RewardTrainingSummary TrainRewardModel(RewardModel& model, const RewardData& data, const RewardTrainingOptions& options,
                                       const std::vector<std::vector<float>>* targets) {
  RequireTrainable(model, data, options);
  const auto start = Clock::now();
  RewardTrainingSummary summary;
  summary.level = options.level;
  summary.noise = options.noise;

  // The fixed 80/20 split, then the validation part carved from the 80 % by the run's seed. Given
  // pairs keep the episodes they join on one side of both.
  const bool given = !data.given_pairs.empty();
  if (given && options.level != FeedbackLevel::kTeam) {
    throw ConfigError("reward training: the labels of " + data.episodes_path +
                      " are team-level records (which of two episodes did better); they train at the team level only");
  }
  std::vector<int64_t> ids;
  for (const auto& e : data.episodes) ids.push_back(e.id);
  const EpisodeSplit split = given ? SplitByEpisodeGroup(data.given_pairs, ids) : SplitByEpisode(ids);
  const double carve_fraction = 1.0 - options.validation_fraction;
  const uint64_t carve_seed = DeriveSeed(options.seed, kCarveStream);
  const EpisodeSplit carve = given ? SplitByEpisodeGroup(data.given_pairs, split.train, carve_fraction, carve_seed)
                                   : SplitByEpisode(split.train, carve_fraction, carve_seed);
  summary.train_episodes = carve.train.size();
  summary.validation_episodes = carve.eval.size();
  summary.heldout_episodes = split.eval.size();

  std::vector<PreferencePair> train_pairs, validation_pairs;
  const uint64_t noise_seed = options.noise_seed.value_or(options.seed);
  if (options.level == FeedbackLevel::kAgent) {
    std::vector<LabelRecord> training = RecordsOf(data, split.train);
    summary.flipped = FlipAgentLabels(training, split, options.noise, DeriveSeed(noise_seed, kNoiseStream));
    std::vector<LabelRecord> fit, validation;
    for (auto& r : training) (carve.IsTrain(r.episode) ? fit : validation).push_back(std::move(r));
    train_pairs = AgentLevelPairs(fit);
    validation_pairs = AgentLevelPairs(validation);
  } else if (given) {
    for (const PreferencePair& pair : data.given_pairs) {
      if (split.IsTrain(pair.better_episode)) (carve.IsTrain(pair.better_episode) ? train_pairs : validation_pairs).push_back(pair);
    }
    summary.flipped = FlipTeamPairs(train_pairs, options.noise, DeriveSeed(noise_seed, kNoiseStream));
    summary.flipped += FlipTeamPairs(validation_pairs, options.noise, DeriveSeed(noise_seed, kNoiseStream + 1));
  } else {
    const std::vector<LabelRecord> fit = RecordsOf(data, carve.train), validation = RecordsOf(data, carve.eval);
    train_pairs = TeamLevelPairs(fit, AgentLevelPairs(fit).size(), DeriveSeed(options.seed, kTeamStream));
    validation_pairs = TeamLevelPairs(validation, AgentLevelPairs(validation).size(), DeriveSeed(options.seed, kTeamStream + 1));
    summary.flipped = FlipTeamPairs(train_pairs, options.noise, DeriveSeed(noise_seed, kNoiseStream));
    summary.flipped += FlipTeamPairs(validation_pairs, options.noise, DeriveSeed(noise_seed, kNoiseStream + 1));
  }
  if (options.bootstrap) train_pairs = BootstrapPairs(train_pairs, carve.train, DeriveSeed(options.seed, kBootstrapStream));
  const std::vector<PreferencePair> heldout_pairs = given ? HeldOutGivenPairs(data, split) : AgentLevelPairs(RecordsOf(data, split.eval));
  summary.train_pairs = train_pairs.size();
  summary.validation_pairs = validation_pairs.size();
  if (train_pairs.empty() || validation_pairs.empty() || heldout_pairs.empty()) {
    throw ConfigError(fmt::format("criterion '{}' gives {} training, {} validation and {} held-out pairs over {} "
                                  "episodes of {}: every part needs pairs (label more episodes, or pick a "
                                  "criterion that some agents fail)",
                                  data.criterion, train_pairs.size(), validation_pairs.size(), heldout_pairs.size(),
                                  data.episodes.size(), data.episodes_path));
  }

  PairTrainingInput input;
  input.train_pairs = train_pairs;
  input.validation_pairs = validation_pairs;
  input.train_episodes = carve.train;
  input.validation_episodes = carve.eval;
  input.heldout_pairs = heldout_pairs;
  input.heldout_episodes = split.eval;
  input.targets = targets;
  PairTrainingResult fit = TrainOnPairs(model, data, input, options);
  summary.epochs = fit.epochs;
  summary.best_epoch = fit.best_epoch;
  summary.train_nll = fit.train_nll;
  summary.validation_nll = fit.validation_nll;
  summary.train_mse = fit.train_mse;
  summary.validation_mse = fit.validation_mse;
  summary.history = std::move(fit.history);

  summary.rewards = PredictRewards(model, data);
  const auto& rewards = summary.rewards;
  // A distilled fit never scored its training pairs: their NLL, for the report, from the final model.
  if (targets) summary.train_nll = ScorePairs(data, rewards, train_pairs).nll;
  summary.heldout = ScorePairs(data, rewards, heldout_pairs);
  summary.scale = RewardScaleOver(data, rewards, split.train);
  model.SetScale(summary.scale);
  summary.training_pairs = std::move(train_pairs);
  summary.seconds = Seconds(start);
  summary.episodes_per_second = fit.episodes_per_second;
  return summary;
}

std::vector<std::vector<float>> DistillationTargets(RewardModel& teacher, const RewardData& data) {
  if (data.labels.empty()) {
    throw ConfigError("distillation: " + data.episodes_path + " comes with team-level records; a teacher is distilled "
                      "on agent-level label records");
  }
  const RewardData own = LoadRewardData(data.episodes_path, "the labels", data.labels, teacher);
  const std::vector<std::vector<float>> rewards = PredictRewards(teacher, own);
  const RewardScale scale = teacher.Scale();
  std::vector<std::vector<float>> targets(data.episodes.size());
  for (std::size_t k = 0; k < own.episodes.size(); ++k) {
    std::vector<float>& t = targets[data.index.at(own.episodes[k].id)];
    for (const float r : rewards[k]) t.push_back(static_cast<float>((r - scale.mean) / scale.std));
  }
  return targets;
}

RewardEnsembleSummary TrainRewardEnsemble(RewardEnsemble& ensemble, const RewardData& data,
                                          const RewardTrainingOptions& options) {
  if (!ensemble.Configured() || !(ensemble.Inputs() == data.inputs)) {
    throw ConfigError("reward training: the ensemble is not configured for the data of " + data.episodes_path);
  }
  const auto start = Clock::now();
  RewardEnsembleSummary summary;
  std::vector<std::vector<std::vector<float>>> member_rewards;
  for (int k = 0; k < ensemble.Size(); ++k) {
    RewardTrainingOptions member = options;
    member.seed = options.seed + static_cast<uint64_t>(k);
    member.noise_seed = options.noise_seed.value_or(options.seed);
    if (options.on_epoch) {
      member.on_epoch = [&options, k](const nlohmann::ordered_json& epoch) {
        nlohmann::ordered_json row;
        row["member"] = k;
        row.update(epoch);
        options.on_epoch(row);
      };
    }
    summary.members.push_back(TrainRewardModel(ensemble.Member(k), data, member));
    member_rewards.push_back(summary.members.back().rewards);
  }
  summary.ensemble = summary.members.front();
  summary.ensemble.rewards = MeanOfMembers(member_rewards);
  const RewardScores scores = ScoreRewards(data, summary.ensemble.rewards);
  summary.ensemble.heldout = scores.heldout;
  summary.ensemble.scale = RewardScaleOver(data, summary.ensemble.rewards, FixedSplit(data).train);
  ensemble.SetScale(summary.ensemble.scale);
  summary.ensemble.seconds = Seconds(start);
  return summary;
}

std::string RewardTrainingSummary::BriefReport() const {
  return fmt::format("{}-level, noise {:g} %: held-out accuracy {:.2f} % over {} pairs (NLL {:.4f}); best epoch {} of {}, "
                     "validation NLL {:.4f}; {:.1f} s, {:.0f} episodes/s",
                     ToString(level), 100.0 * noise, 100.0 * heldout.accuracy, heldout.pairs, heldout.nll, best_epoch,
                     epochs, validation_nll, seconds, episodes_per_second);
}

nlohmann::ordered_json RewardTrainingSummary::ToJson() const {
  nlohmann::ordered_json j;
  j["feedback_level"] = ToString(level);
  j["noise"] = noise;
  j["episodes"] = {{"train", train_episodes}, {"validation", validation_episodes}, {"heldout", heldout_episodes}};
  j["pairs"] = {{"train", train_pairs}, {"validation", validation_pairs}, {"heldout", heldout.pairs}, {"flipped", flipped}};
  j["epochs"] = epochs;
  j["best_epoch"] = best_epoch;
  j["train_nll"] = train_nll;
  j["validation_nll"] = validation_nll;
  if (std::isfinite(train_mse)) {
    j["train_mse"] = train_mse;
    j["validation_mse"] = validation_mse;
  }
  j["heldout_accuracy"] = heldout.accuracy;
  j["heldout_nll"] = heldout.nll;
  j["reward_mean"] = scale.mean;
  j["reward_std"] = scale.std;
  j["seconds"] = seconds;
  j["episodes_per_second"] = episodes_per_second;
  return j;
}

RewardScores ScoreRewardModel(RewardModel& model, const RewardData& data) {
  if (!model.Configured() || !(model.Inputs() == data.inputs)) {
    throw ConfigError("score-reward: the model is not made for the environment of " + data.episodes_path);
  }
  return ScoreRewards(data, PredictRewards(model, data));
}

RewardScores ScoreRewards(const RewardData& data, std::vector<std::vector<float>> rewards) {
  RewardScores s;
  s.rewards = std::move(rewards);
  const EpisodeSplit split = FixedSplit(data);
  if (!data.given_pairs.empty()) {
    s.heldout_episode = HeldOutFlags(data, split);
    s.heldout = ScorePairs(data, s.rewards, HeldOutGivenPairs(data, split));
    s.all = ScorePairs(data, s.rewards, data.given_pairs);
    return s;
  }
  s.heldout_episode = HeldOutFlags(data, split);
  const std::vector<LabelRecord> heldout = RecordsOf(data, split.eval);
  s.heldout = ScorePairs(data, s.rewards, AgentLevelPairs(heldout));
  s.all = ScorePairs(data, s.rewards, AgentLevelPairs(data.labels));
  for (const LabelRecord& r : heldout) {
    const std::vector<float>& rewards = s.rewards[data.index.at(r.episode)];
    for (std::size_t i = 0; i < r.agents.size(); ++i) {
      (r.agents[i].verdict == Verdict::kGood ? s.heldout_good_rewards : s.heldout_poor_rewards).push_back(rewards[i]);
    }
  }
  return s;
}

nlohmann::ordered_json RewardScores::ToJson(const RewardData& data, bool with_rewards) const {
  nlohmann::ordered_json j;
  j["criterion"] = data.criterion;
  j["episodes"] = data.episodes.size();
  j["heldout"] = {{"pairs", heldout.pairs}, {"accuracy", heldout.accuracy}, {"nll", heldout.nll}};
  j["all"] = {{"pairs", all.pairs}, {"accuracy", all.accuracy}, {"nll", all.nll}};
  auto mean = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  j["heldout_reward_mean"] = {{"good", mean(heldout_good_rewards)}, {"poor", mean(heldout_poor_rewards)}};
  if (with_rewards) {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (std::size_t k = 0; k < data.episodes.size(); ++k) {
      rows.push_back({{"episode", data.episodes[k].id}, {"heldout", heldout_episode[k] != 0}, {"rewards", rewards[k]}});
    }
    j["rewards"] = rows;
  }
  return j;
}

LearnedRewardHook::LearnedRewardHook(RewardModel& model, float lambda, RewardDelivery delivery, float discount)
    : model_(model), lambda_(lambda), delivery_(delivery), discount_(discount) {
  if (!(lambda >= 0.0f && std::isfinite(lambda))) {
    throw ConfigError("lambda " + std::to_string(lambda) + " must be a finite number >= 0");
  }
  if (!(discount > 0.0f && discount <= 1.0f)) {
    throw ConfigError("discount " + std::to_string(discount) + " of the potential-based delivery must be in (0, 1]");
  }
  if (delivery == RewardDelivery::kPotential && !model.GivesRunningRewards()) {
    throw ConfigError("reward model '" + model.ComponentName() +
                      "' gives no running rewards (R of a trajectory so far), which the potential-based delivery "
                      "needs; use the terminal delivery");
  }
}

// At lambda 0 the learned reward adds nothing, so the model is not run: a lambda-0 control (a
// sweep's first point) costs what plain training costs, with the same result.
void LearnedRewardHook::OnReset(const Environment& env) {
  if (lambda_ == 0.0f) return;
  const bool potential = delivery_ == RewardDelivery::kPotential;
  model_.Begin(env, potential);
  if (potential) {
    potential_.assign(env.Alive().size(), 0.0f);
    acting_.assign(env.Alive().begin(), env.Alive().end());
  }
}

void LearnedRewardHook::AddRewards(const Environment& env, std::span<const int32_t> actions, std::span<float> rewards) {
  if (lambda_ == 0.0f) return;
  model_.Observe(env, actions);
  const auto terminal = model_.TerminalRewards();
  const auto done = env.AgentDone();
  const double mean = model_.Scale().mean, inv_std = 1.0 / model_.Scale().std;
  if (delivery_ == RewardDelivery::kTerminal) {
    for (std::size_t k = 0; k < rewards.size(); ++k) {
      if (done[k]) rewards[k] += lambda_ * static_cast<float>((terminal[k] - mean) * inv_std);
    }
    return;
  }
  const auto running = model_.RunningRewards();
  for (std::size_t k = 0; k < rewards.size(); ++k) {
    if (done[k]) {
      rewards[k] += lambda_ * (static_cast<float>((terminal[k] - mean) * inv_std) - potential_[k]);
      potential_[k] = 0.0f;
    } else if (acting_[k]) {
      const float now = static_cast<float>((running[k] - mean) * inv_std);
      rewards[k] += lambda_ * (discount_ * now - potential_[k]);
      potential_[k] = now;
    }
  }
  // After an auto-reset, the new episodes' agents.
  std::copy(env.Alive().begin(), env.Alive().end(), acting_.begin());
}

}  // namespace prefmarl

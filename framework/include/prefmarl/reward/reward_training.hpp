// Training and scoring reward models with a Bradley-Terry loss, once for every model
// (docs/reward_models.md: the split, label noise, validation and held-out accuracy).
//
//   RewardData data = LoadRewardData(episodes_h5, labels_jsonl, ReadLabelFile(labels_jsonl), model);
//   RewardTrainingSummary s = TrainRewardModel(model, data, options);   // fit-reward
//   RewardScores scores = ScoreRewardModel(model, data);                // score-reward
//
// Splits: the labelled episodes are split 80/20 by episode with the fixed seed of feedback.hpp.
// The 20 % only scores the final model. Early stopping watches the NLL of a validation part
// carved (by the run's seed) from the 80 %, so the reported accuracy is not biased upward.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/labels.hpp"
#include "prefmarl/core/params.hpp"
#include "prefmarl/reward/reward_model.hpp"

namespace prefmarl {

// The labelled episodes of one dataset, encoded for one model.
struct RewardData {
  std::string episodes_path;
  std::string dataset;  // the episode file's fingerprint (episode_io.hpp)
  std::string criterion;
  RewardModelInputs inputs;
  std::vector<EncodedEpisode> episodes;  // in dataset order, labelled ones only
  std::vector<LabelRecord> labels;       // same order: labels[k] is for episodes[k]; empty with given pairs
  // Team-level pairs as a person gave them (TeamLabelRecord: label-server --level team), used as
  // they are instead of pairs formed from labels; the data then trains at the team level only,
  // split so that no pair spans two parts (SplitByEpisodeGroup), and its held-out figures are
  // those of the given pairs of the held-out part.
  std::vector<PreferencePair> given_pairs;
  std::unordered_map<int64_t, std::size_t> index;  // episode id -> position
  const EncodedEpisode& Episode(int64_t id) const { return episodes[index.at(id)]; }
  int64_t FeatureBytes() const;
};

// Reads `episodes_path` one episode at a time (never the whole file) and encodes every episode
// that has a label record. Refuses, with the files named: labels made on another dataset (by the
// fingerprint the records carry; records without one are taken with a warning), labels of more
// than one criterion, a record whose episode id is not in the file or appears twice, a record with
// another number of agents than the episode (these two naming the record's line, and suggesting
// another dataset only for records that name none). Configures `model` for the dataset's environment
// when it is not configured yet, else checks the dataset fits it. `labels_path` names the labels
// in messages.
RewardData LoadRewardData(const std::string& episodes_path, const std::string& labels_path,
                          std::vector<LabelRecord> labels, RewardModel& model, uint64_t init_seed = 1);
// The same from team-level records: encodes every episode a record names and keeps the records'
// (better, worse) pairs in file order as `given_pairs`. Refuses, with the files named: records
// of another dataset (by the fingerprint they carry), of more than one criterion, and an episode
// id the file does not hold.
RewardData LoadRewardData(const std::string& episodes_path, const std::string& labels_path,
                          std::vector<TeamLabelRecord> records, RewardModel& model, uint64_t init_seed = 1);

// Every episode of `episodes_path`, encoded the same way but without labels (an unlabelled pool, a
// test set labelled by the caller); `visit` (may be empty) sees each record before it is encoded.
RewardData LoadEpisodes(const std::string& episodes_path, RewardModel& model, uint64_t init_seed = 1,
                        const std::function<void(const EpisodeRecord&)>& visit = {});

// The largest weight_average: closer to 1 the average would hardly move within a run.
inline constexpr double kMaxWeightAverage = 0.9999;

struct RewardTrainingOptions {
  // Agent-level pairs (good over poor within an episode) or team-level pairs (episodes by share of
  // good agents, as many as the agent-level pairs of the same episodes).
  FeedbackLevel level = FeedbackLevel::kAgent;
  // Label noise p in [0, 1]: agent level flips round(p N) of the N training labels before pairs
  // are formed; team level swaps round(p N) of the N training pairs. Never the held-out split.
  double noise = 0.0;
  // Seeds the noise, the validation carve-out, the batch order and the network's initialisation.
  uint64_t seed = 1;
  // Seeds the label noise instead of `seed` when set: the members of an ensemble, trained with
  // seeds of their own, then flip the same agent labels, as one noisy dataset would have them.
  std::optional<uint64_t> noise_seed;
  // Members of the reward-model ensemble FitRewardStage trains (reward_ensemble.hpp); 1 is a
  // single model, as without the option (the same model file).
  int ensemble = 1;
  // Train on a bootstrap resample of the training episodes (drawn with replacement from the
  // training part, validation excluded, with the run's seed): agent level, an episode's pairs
  // count as often as it was drawn; team level, a pair counts m(better) x m(worse) times. Pairs
  // of an episode not drawn are left out. The validation part and held-out split stay as they are.
  bool bootstrap = false;
  // Upper bound on passes over the training pairs.
  int max_epochs = 12;
  // Stop after this many epochs without a lower validation NLL; the best epoch's weights are kept.
  // The default lets the 12 epochs of the learning-rate decay run out: the validation NLL of a
  // Crossing fit can rise for six epochs and then fall below its early best
  // (docs/results/reward_models/README.md, "The GRU's memory").
  int patience = 12;
  // At least this many gradient steps (0 = no floor). When max_epochs passes over a small training
  // set make fewer steps, the fit takes as many epochs as reach min_steps, and patience grows in the
  // same proportion: the default schedule, chosen on 10,000 episodes, leaves a fit on a few hundred
  // under-trained (docs/feedback_efficiency.md, "Small label sets"). See PlanEpochs.
  int min_steps = 0;
  // Episodes per gradient step (agent level); team level takes batch_episodes / 2 pairs per step.
  int batch_episodes = 16;
  // Adam's step size, and its decay: the learning rate falls linearly to final_lr_fraction times
  // itself over max_epochs.
  double learning_rate = 2e-3;
  double final_lr_fraction = 0.1;
  // Over this many epochs from the start, the learning-rate scales a model gives its parameters
  // (RewardModel::LearningRateScale) grow linearly from 1 to their full value (0 = full from the
  // first step): a larger rate that sharpens a trained model can stall or collapse an untrained one.
  double scale_warmup_epochs = 3.0;
  // Global-norm clipping of the gradient (0 = none).
  double max_grad_norm = 1.0;
  // Label smoothing of the Bradley-Terry loss (nn::BradleyTerryLoss), in [0, 0.49]: each training
  // pair counts as 1 - label_smoothing sure, so the loss stops pulling a pair apart once its
  // margin reaches log((1 - eps) / eps) instead of pressing every good agent's reward to one
  // extreme. Validation, early stopping and every reported NLL use the plain loss.
  double label_smoothing = 0.0;
  // Agent level: weight of a second Bradley-Terry term over every (good, poor) pair of agents of two
  // different episodes of a minibatch (0 = only the pairs within an episode, the paper's loss). An
  // agent's verdict is absolute, so pairs across episodes are true preferences too; they teach a
  // reward whose scale is shared between episodes, from the same labels. In [0, 100].
  double cross_episode_weight = 0.0;
  // Per-step decay of an exponential moving average of the weights (0 = none): with it, the
  // average is what validation scores, early stopping keeps and the model saves, smoothing the
  // noise of single minibatch steps. In [0, kMaxWeightAverage].
  double weight_average = 0.998;
  // Share of the training split's episodes held back for early stopping, in (0, 0.5].
  double validation_fraction = 0.1;
  // Threads of the NN core (0 = all cores).
  int threads = 0;
  // Score every training episode through a random symmetry of the game (RewardModel::Augment),
  // drawn afresh each time it is seen, for models that declare one; validation and held-out
  // episodes are always scored as recorded.
  bool augment = true;
  // Also score the held-out split after every epoch (heldout_accuracy in each epoch's entry): a
  // diagnostic, never what chooses the epoch, that costs a forward pass over the 20 % each epoch
  // (about a tenth of a gnn_gru run). Off by default: the held-out split scores the final model.
  bool heldout_curve = false;
  // Called after every epoch (for a progress line and metrics.csv); may be empty.
  std::function<void(const nlohmann::ordered_json& epoch)> on_epoch;

  // False with a message naming the field, its value and the constraint.
  bool IsValid(std::string* error) const;
};

// Accuracy and NLL of a model on pairs.
struct PairScores {
  std::size_t pairs = 0;
  double accuracy = 0.0;  // share with R(better) > R(worse); ties count as wrong
  double nll = 0.0;       // mean -log sigmoid(R(better) - R(worse))
};

struct RewardTrainingSummary {
  FeedbackLevel level = FeedbackLevel::kAgent;
  double noise = 0.0;
  std::size_t train_episodes = 0, validation_episodes = 0, heldout_episodes = 0;
  std::size_t train_pairs = 0, validation_pairs = 0, flipped = 0;
  int epochs = 0, best_epoch = 0;
  double train_nll = 0.0;       // at the best epoch, on the (noisy) training pairs
  double validation_nll = 0.0;  // at the best epoch
  // A distilled fit (TrainRewardModel's `targets`): the mean squared error to the teacher's
  // standardised rewards at the best epoch, over the training and validation episodes' agents; NaN otherwise.
  double train_mse = std::numeric_limits<double>::quiet_NaN(), validation_mse = std::numeric_limits<double>::quiet_NaN();
  PairScores heldout;           // agent-level pairs of the held-out 20 %, clean labels
  RewardScale scale;            // of the predicted rewards over the training split's agents
  double seconds = 0.0;
  double episodes_per_second = 0.0;  // training episodes processed per second of training
  std::vector<nlohmann::ordered_json> history;  // one entry per epoch
  // Every (better, worse) pair the model was trained on, for the Bradley-Terry optimum check.
  std::vector<PreferencePair> training_pairs;
  // The final model's rewards of every episode of the data ([episode][agent], data order).
  std::vector<std::vector<float>> rewards;

  std::string BriefReport() const;
  nlohmann::ordered_json ToJson() const;
};

// What one fit trains on: pairs already formed (by TrainRewardModel's split, or by a caller that
// holds out its own test set, as active-learn does), keyed by the episode ids of `data`.
struct PairTrainingInput {
  std::span<const PreferencePair> train_pairs;
  std::span<const PreferencePair> validation_pairs;  // early stopping watches their NLL
  std::span<const int64_t> train_episodes;           // the model's input statistics are fitted on these
  std::span<const int64_t> validation_episodes;      // scored after every epoch
  // Only with options.heldout_curve: scored after every epoch (heldout_accuracy), never for choosing.
  std::span<const PreferencePair> heldout_pairs;
  std::span<const int64_t> heldout_episodes;
  // Distillation (fit-reward --distill-from): a teacher's standardised rewards, [data position][agent].
  // When given, every training episode (with pairs or not) is fitted to them by least squares
  // instead of the Bradley-Terry loss of the pairs, and early stopping watches the validation
  // episodes' squared error; the pairs are still scored every epoch.
  const std::vector<std::vector<float>>* targets = nullptr;
};

// The epochs a fit runs, at most, and its patience, for a training set of `steps_per_epoch`
// gradient steps a pass: max_epochs and patience, or with min_steps above max_epochs x
// steps_per_epoch, ceil(min_steps / steps_per_epoch) epochs and patience scaled by the same factor
// (rounded up). The learning-rate decay and the scale warm-up run over these epochs.
struct EpochPlan {
  int epochs = 0, patience = 0;
};
EpochPlan PlanEpochs(const RewardTrainingOptions& options, std::size_t steps_per_epoch);

struct PairTrainingResult {
  int epochs = 0, best_epoch = 0;
  double train_nll = 0.0, validation_nll = 0.0;  // at the best epoch (a distilled fit: no train_nll, NaN)
  // With targets: the squared errors at the best epoch; NaN otherwise.
  double train_mse = std::numeric_limits<double>::quiet_NaN(), validation_mse = std::numeric_limits<double>::quiet_NaN();
  std::vector<nlohmann::ordered_json> history;    // one entry per epoch
  double seconds = 0.0;
  double episodes_per_second = 0.0;
};

// The training every fit shares: fits the input statistics, then Adam on the Bradley-Terry loss of
// the training pairs with the options' schedule, weight average, augmentation and early stopping,
// and leaves `model` with the best epoch's weights. It starts from the model's current weights
// (a fresh Configure, or a previous fit's to continue it). Throws ConfigError for invalid options,
// a model not configured for `data`, or a part without pairs.
PairTrainingResult TrainOnPairs(RewardModel& model, const RewardData& data, const PairTrainingInput& input,
                                const RewardTrainingOptions& options);

// The mean and standard deviation of `rewards` (as PredictRewards) over every agent of `episodes`:
// the scale fine-tuning standardises a model's rewards with.
RewardScale RewardScaleOver(const RewardData& data, const std::vector<std::vector<float>>& rewards,
                            std::span<const int64_t> episodes);

// Trains `model` (configured, e.g. by LoadRewardData) on `data`. Throws ConfigError for invalid
// options or when a split has no pairs (naming the criterion and the counts). With `targets` (a
// teacher's standardised rewards, [data position][agent]: DistillationTargets) the model is
// distilled from the teacher instead (PairTrainingInput::targets) on the same split, and scored
// on the same pairs.
RewardTrainingSummary TrainRewardModel(RewardModel& model, const RewardData& data, const RewardTrainingOptions& options,
                                       const std::vector<std::vector<float>>* targets = nullptr);

// What a student distils from `teacher` (fit-reward --distill-from): the teacher's rewards of every
// episode of `data`'s episode file and labels, standardised with the teacher's scale, in `data`'s
// order. The teacher reads the episodes through its own encoding; ConfigError when it was made
// for another environment.
std::vector<std::vector<float>> DistillationTargets(RewardModel& teacher, const RewardData& data);

// Per-agent rewards of the episodes of `data` in batches: [episode][agent] in data order, for the
// episodes at the positions in `subset` (empty: every episode; the others are left empty).
std::vector<std::vector<float>> PredictRewards(RewardModel& model, const RewardData& data, int batch_episodes = 64,
                                               std::span<const std::size_t> subset = {});

// Accuracy and NLL of `rewards` (as PredictRewards) on `pairs` of `data`.
PairScores ScorePairs(const RewardData& data, const std::vector<std::vector<float>>& rewards,
                      std::span<const PreferencePair> pairs);

// What `score-reward` reports: held-out figures (agent-level pairs of the fixed 20 %), the same
// on every labelled episode, and the rewards of good and poor agents of held-out episodes.
struct RewardScores {
  PairScores heldout, all;
  std::vector<double> heldout_good_rewards, heldout_poor_rewards;
  std::vector<std::vector<float>> rewards;  // [episode][agent], data order
  std::vector<uint8_t> heldout_episode;      // [episode], data order: 1 if in the held-out split
  nlohmann::ordered_json ToJson(const RewardData& data, bool with_rewards) const;
};
RewardScores ScoreRewardModel(RewardModel& model, const RewardData& data);
// The same from rewards already predicted (as PredictRewards).
RewardScores ScoreRewards(const RewardData& data, std::vector<std::vector<float>> rewards);

// Where in a trajectory fine-tuning puts the learned reward. With Phi = (R - mean) / std (the
// model's scale) of an agent's trajectory:
//  kTerminal: the paper's eq. 6, lambda * Phi(whole trajectory) on the step where it ends.
//  kPotential: the same discounted return, spread over the trajectory as potential-based shaping
//    on the model's running prediction Phi_t (of the trajectory's first t steps; Phi_0 = 0):
//    lambda * (gamma Phi_{t+1} - Phi_t) on step t and lambda * (Phi_T - Phi_{T-1}) on the last.
//    Summed with discount gamma^t this is lambda gamma^{T-1} Phi_T, what kTerminal gives, so the
//    objective is unchanged; what changes is that the step which moved the prediction is paid at
//    once, where a terminal reward reaches early decisions only through the critic. Needs a model
//    that gives running rewards (RewardModel::GivesRunningRewards) and gamma = the algorithm's
//    discount (with another gamma the return differs by a per-step factor).
enum class RewardDelivery { kTerminal, kPotential };

// The adapter from a reward model to an algorithm's reward hook (fine-tuning, paper eq. 6): adds
// lambda times the standardised learned reward, delivered as `delivery` says.
class LearnedRewardHook final : public RewardHook {
 public:
  LearnedRewardHook(RewardModel& model, float lambda, RewardDelivery delivery = RewardDelivery::kTerminal,
                    float discount = 0.99f);
  void CheckEnvironment(const Environment& env) const override { model_.CheckEnvironment(env); }
  void OnReset(const Environment& env) override;
  void AddRewards(const Environment& env, std::span<const int32_t> actions, std::span<float> rewards) override;

 private:
  RewardModel& model_;
  float lambda_;
  RewardDelivery delivery_;
  float discount_;
  // kPotential: per (game, agent) Phi of the trajectory so far (0 before its first step), and
  // whether the agent was alive before the step (it acted on it).
  std::vector<float> potential_;
  std::vector<uint8_t> acting_;
};

}  // namespace prefmarl

namespace prefmarl {

// The lowest Bradley-Terry NLL any model could reach on `pairs`: one free score per item (an
// (episode, agent) at agent level, an episode's team at team level). Where the preferences
// contain no cycle between two items the scores can drift apart without bound, so the infimum,
// not a minimum, is what exists: the strongly connected groups of the winner -> loser graph are
// fitted with Ceres (FitBradleyTerry) and the pairs between groups contribute 0.
struct PairOptimum {
  double mean_nll = 0.0;           // infimum of the mean NLL per pair
  std::size_t pairs = 0;
  std::size_t pairs_in_cycles = 0;  // pairs inside a strongly connected group (the only ones > 0)
  std::size_t groups = 0;          // strongly connected groups of more than one item
  double seconds = 0.0;
};
PairOptimum BradleyTerryOptimum(std::span<const PreferencePair> pairs);

// ---- The fit-reward stage (`prefmarl fit-reward`, reproduce, benchmarks) ----

struct FitRewardOptions {
  std::string episodes_path;  // episode dataset (HDF5)
  std::string labels_path;    // label records of one criterion (JSON Lines)
  std::string model;          // reward-model component name, e.g. "gnn_gru"
  YAML::Node model_params;    // its parameters (a mapping; may be empty)
  // "" = the model's own feedback_level parameter; else "agent" or "team".
  std::string level;
  RewardTrainingOptions training;
  // A teacher's model file (fit-reward --distill-from): the model is fitted to the teacher's
  // standardised rewards of the labelled episodes (TrainRewardModel's targets) instead of to the
  // labels, which still choose the split and score it: a smaller, cheaper model for fine-tuning's
  // online pass (docs/reward_models.md, "Distillation"). Agent level, one model. "" = none.
  std::string distill_from;
  // Run folder: config.yaml, log.txt, metrics.csv, reward_model.h5, summary.json, report.md,
  // learning_curve.svg, reward_histogram.svg. Must not hold a finished run (one with report.md,
  // the file written last) nor the episodes or labels.
  std::string out_dir;
  // Fit the unfinished run of out_dir (stopped or failed before report.md) again, from the start:
  // its config.yaml must equal this run's (fit-reward keeps no checkpoints, and with the same
  // settings the model equals that of a run never stopped).
  bool resume = false;
  // Where the components come from (not owned; null = LoadedRegistry(), the built-in components
  // and every plugin found).
  Registry* registry = nullptr;
};

struct FitRewardSummary {
  // One model's training, or an ensemble's (RewardEnsembleSummary::ensemble: the mean's figures).
  RewardTrainingSummary training;
  // An ensemble's members (member k trained with seed + k); empty for one model.
  std::vector<RewardTrainingSummary> members;
  RewardScores scores;  // of the final model on the data (held-out figures, histogram samples)
  PairOptimum optimum;  // the Bradley-Terry optimum on the training pairs
  std::string model_path;
  std::string criterion;
  int64_t parameters = 0;
  int64_t feature_bytes = 0;
  double load_seconds = 0.0;
  std::string BriefReport() const;
  // [{member, seed, best_epoch, epochs, train_pairs, heldout_accuracy, heldout_nll}, ...] of the
  // members (an empty array for one model).
  nlohmann::ordered_json MembersJson() const;
};

// Validates everything (files, model name and parameters, options, that out_dir holds neither a
// finished run nor an input, CheckOutputFolder) before it creates out_dir, then loads, trains,
// scores and writes the run folder.
FitRewardSummary FitRewardStage(const FitRewardOptions& options);

// The training options as declared parameters (the keys `fit-reward --set` accepts besides the
// model's own), and back, and as the mapping a run's config.yaml records.
ParamSpecs RewardTrainingSpecs();
RewardTrainingOptions RewardTrainingOptionsFrom(const Params& params);
YAML::Node RewardTrainingOptionsYaml(const RewardTrainingOptions& options);

}  // namespace prefmarl

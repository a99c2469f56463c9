#include "ippo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/gae.hpp"
#include "prefmarl/core/hash.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/nn/io.hpp"
#include "ppo_objective.hpp"
#include "prefmarl/core/run.hpp"
#include "prefmarl/core/stopwatch.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl::ippo {
namespace {

nn::AdamOptions AdamOptionsFrom(const Params& p) {
  nn::AdamOptions options;
  options.epsilon = static_cast<float>(p.GetDouble("adam_eps"));
  return options;
}

// Sub-stream of the run seed for minibatch shuffling.
constexpr uint64_t kShuffleStream = 0x5b0ff1eULL;

const std::vector<std::string> kMetricColumns = {
    "env_steps", "iteration", "steps_per_s", "episodes", "mean_return", "success_rate", "episode_length",
    "policy_loss", "value_loss", "entropy", "approx_kl", "clip_fraction", "actor_lr", "critic_lr",
    "samples", "step_s", "inference_s", "reward_hook_s", "update_s"};

}  // namespace

struct Ippo::IterationStats {
  int64_t episodes = 0, successes = 0, length_sum = 0, samples = 0;
  double return_sum = 0.0;
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  int64_t minibatches = 0;
  double step_s = 0, inference_s = 0, reward_hook_s = 0, update_s = 0, allreduce_s = 0;
};

ParamSpecs Ippo::Specs() {
  ParamSpecs specs = {
      ParamSpec::Double("actor_lr", 5e-4, "Adam learning rate of the actor (Table I)").Positive(),
      ParamSpec::Double("critic_lr", 1e-3, "Adam learning rate of the critic (Table I)").Positive(),
      ParamSpec::Double("adam_eps", 1e-5, "Adam epsilon (Table I)").Positive(),
      ParamSpec::Int("batch_size", 250000,
                     "agent samples per update (Table I 250K); rollout steps = batch_size / (games x agents)")
          .Positive(),
      ParamSpec::Int("minibatch_size", 6250, "agent samples per gradient step (Table I 6.25K)").Positive(),
      ParamSpec::Int("epochs", 4, "passes over each batch").Positive(),
      ParamSpec::Double("clip", 0.2, "PPO ratio clip (Table I)").Positive(),
      ParamSpec::Double("entropy_coef", 0.01, "entropy bonus coefficient (Table I)").NonNegative(),
      ParamSpec::Double("value_coef", 0.5, "value-loss coefficient (Table I); the loss is coef * 0.5 * MSE")
          .NonNegative(),
      ParamSpec::Double("gae_lambda", 0.98, "GAE lambda (Table I)").Range(0.0, 1.0),
      ParamSpec::Double("gamma", 0.99, "discount factor (Table I)").Range(0.0, 1.0),
      ParamSpec::Double("max_grad_norm", 0.5, "global-norm gradient clip, per network (0 = none)").NonNegative(),
      ParamSpec::Bool("normalize_advantages", true, "normalise advantages per minibatch to mean 0, std 1"),
      ParamSpec::String("lr_schedule", "constant", "learning rates constant, or linearly annealed to 0")
          .Choices({"constant", "linear"}),
      ParamSpec::Int("freeze_actor_steps", 0,
                     "env steps at the start of training during which only the critic learns (critic warm-up)")
          .NonNegative(),
      ParamSpec::String("init_from", "", "policy checkpoint (.h5) to start from, e.g. for fine-tuning; empty = fresh"),
      ParamSpec::Int("init_seed", 0, "seed of the weight initialisation (fresh networks)").NonNegative(),
      ParamSpec::Int("threads", 0, "threads of the network kernels (0 = the process's share of its cores)").NonNegative(),
  };
  for (auto& spec : NetworkParamSpecs()) specs.push_back(spec);
  return specs;
}

Ippo::Ippo(const Params& p) : shape_(NetworkShapeFrom(p)), adam_options_(AdamOptionsFrom(p)) {
  settings_.actor_lr = static_cast<float>(p.GetDouble("actor_lr"));
  settings_.critic_lr = static_cast<float>(p.GetDouble("critic_lr"));
  settings_.clip = static_cast<float>(p.GetDouble("clip"));
  settings_.entropy_coef = static_cast<float>(p.GetDouble("entropy_coef"));
  settings_.value_coef = static_cast<float>(p.GetDouble("value_coef"));
  settings_.gae_lambda = static_cast<float>(p.GetDouble("gae_lambda"));
  settings_.gamma = static_cast<float>(p.GetDouble("gamma"));
  settings_.max_grad_norm = static_cast<float>(p.GetDouble("max_grad_norm"));
  settings_.batch_size = p.GetInt("batch_size");
  settings_.minibatch_size = p.GetInt("minibatch_size");
  settings_.epochs = static_cast<int>(p.GetInt("epochs"));
  settings_.normalize_advantages = p.GetBool("normalize_advantages");
  settings_.linear_lr = p.GetString("lr_schedule") == "linear";
  settings_.freeze_actor_steps = p.GetInt("freeze_actor_steps");
  settings_.init_from = p.GetString("init_from");
  settings_.init_seed = static_cast<uint64_t>(p.GetInt("init_seed"));
  if (settings_.minibatch_size > settings_.batch_size) {
    throw ConfigError("algorithm 'ippo': minibatch_size " + std::to_string(settings_.minibatch_size) +
                      " exceeds batch_size " + std::to_string(settings_.batch_size));
  }
  if (p.GetInt("threads") > 0) nn::SetNumThreads(static_cast<int>(p.GetInt("threads")));
  // Checked here, before a command creates anything, although the weights load with the networks.
  if (!settings_.init_from.empty()) {
    try {
      const h5::File file = h5::File::OpenReadOnly(settings_.init_from);
      file.Root().OpenGroup("policy");
    } catch (const FileError& e) {
      throw ConfigError("algorithm 'ippo': parameter 'init_from': " + std::string(e.what()));
    }
  }

  if (shape_.obs_size > 0 && shape_.num_actions > 0) EnsureNetworks(shape_.obs_size, shape_.num_actions);
}

void Ippo::EnsureNetworks(int obs_size, int num_actions) {
  if (networks_) return;
  shape_.obs_size = obs_size;
  shape_.num_actions = num_actions;
  networks_ = std::make_shared<ActorCritic>(shape_);
  Rng rng(DeriveSeed(settings_.init_seed, 0x1770ULL));
  // PPO's usual orthogonal init: sqrt(2) hidden, 0.01 policy head, 1 value head.
  networks_->actor.Init(rng, std::sqrt(2.0f), 0.01f);
  networks_->critic.Init(rng, std::sqrt(2.0f), 1.0f);
  // The policy component shares the networks; its identity lets a checkpoint recreate it.
  policy_ = std::make_shared<IppoPolicy>(networks_);
  if (!settings_.init_from.empty()) LoadPolicyWeights(settings_.init_from);
  actor_adam_ = std::make_unique<nn::Adam>(adam_options_);
  critic_adam_ = std::make_unique<nn::Adam>(adam_options_);
  auto actor_params = networks_->actor.Parameters();
  auto critic_params = networks_->critic.Parameters();
  actor_adam_->AddGroup(actor_params, settings_.actor_lr);
  critic_adam_->AddGroup(critic_params, settings_.critic_lr);
}

void Ippo::LoadPolicyWeights(const std::string& path) {
  const h5::File file = h5::File::OpenReadOnly(path);
  policy_->LoadState(file.Root().OpenGroup("policy"));
}

std::shared_ptr<Policy> Ippo::CurrentPolicy() {
  if (!policy_) throw ConfigError("algorithm 'ippo': no policy yet (its sizes come from the first Train())");
  return policy_;
}

void Ippo::EnsureBuffers(const EnvironmentSpec& spec, int steps) {
  const int slots = spec.num_envs * spec.num_learning;
  if (steps == steps_ && slots == slots_ && spec.obs_size == obs_size_) return;
  steps_ = steps;
  slots_ = slots;
  obs_size_ = spec.obs_size;
  const std::size_t n = static_cast<std::size_t>(steps) * slots;
  obs_.assign(n * spec.obs_size, 0.0f);
  log_probs_.assign(n, 0.0f);
  values_.assign(n, 0.0f);
  rewards_.assign(n, 0.0f);
  truncated_values_.assign(n, 0.0f);
  advantages_.assign(n, 0.0f);
  returns_.assign(n, 0.0f);
  actions_.assign(n, -1);
  valid_.assign(n, 0);
  terminal_.assign(n, 0);
  truncated_.assign(n, 0);
  bootstrap_.assign(static_cast<std::size_t>(slots), 0.0f);
  sample_order_.reserve(n);
  const std::size_t mb = static_cast<std::size_t>(settings_.minibatch_size);
  mb_obs_.assign(mb * spec.obs_size, 0.0f);
  mb_actions_.assign(mb, 0);
  mb_old_log_probs_.assign(mb, 0.0f);
  mb_advantages_.assign(mb, 0.0f);
  mb_returns_.assign(mb, 0.0f);
  mb_ratios_.assign(mb, 0.0);
  mb_kl_.assign(mb, 0.0);
  step_rewards_.assign(static_cast<std::size_t>(slots), 0.0f);
  step_actions_.assign(static_cast<std::size_t>(slots), -1);
  inference_tapes_.clear();
  for (int t = 0; t < nn::NumThreads(); ++t) inference_tapes_.push_back(std::make_unique<nn::Tape>(nn::Tape::Mode::kInference));
}

void Ippo::Rollout(Environment& env, int steps, IterationStats& stats, const TrainOptions& options) {
  const auto& spec = env.Spec();
  const int K = slots_;
  const int agents = spec.num_learning;
  for (int t = 0; t < steps; ++t) {
    const std::size_t base = static_cast<std::size_t>(t) * K;
    auto start = Clock::now();
    const auto alive = env.Alive();
    const int chunks = static_cast<int>(inference_tapes_.size());
    nn::ParallelChunks(chunks, [&](int c) {
      // Whole games per chunk; each row's result is computed alone, so the split changes nothing.
      const int first = spec.num_envs * c / chunks * agents, rows = spec.num_envs * (c + 1) / chunks * agents - first;
      if (rows == 0) return;
      const std::size_t at = base + static_cast<std::size_t>(first);
      std::copy_n(env.Observations().begin() + static_cast<std::ptrdiff_t>(first) * obs_size_,
                  static_cast<std::size_t>(rows) * obs_size_, obs_.begin() + at * obs_size_);
      nn::Tape& tape = *inference_tapes_[c];
      tape.Reset();
      const nn::Var x = tape.Constant(obs_.data() + at * obs_size_, rows, obs_size_);
      ChooseActions(tape.Value(networks_->actor.Forward(tape, x)), alive.subspan(first, rows), false, agents,
                    [&](int row) -> Rng& { return env.ActionRng((first + row) / agents); },
                    std::span<int32_t>(actions_.data() + at, rows), std::span<float>(log_probs_.data() + at, rows));
      const auto values = tape.Value(networks_->critic.Forward(tape, x));
      std::copy_n(values.data(), rows, values_.begin() + at);
    });
    std::copy(alive.begin(), alive.end(), valid_.begin() + base);
    std::copy(actions_.begin() + base, actions_.begin() + base + K, step_actions_.begin());
    stats.inference_s += Seconds(start);

    start = Clock::now();
    env.Step(step_actions_);
    stats.step_s += Seconds(start);

    std::copy(env.Rewards().begin(), env.Rewards().end(), step_rewards_.begin());
    if (options.reward_hook) {
      start = Clock::now();
      options.reward_hook->AddRewards(env, step_actions_, step_rewards_);
      stats.reward_hook_s += Seconds(start);
    }
    std::copy(step_rewards_.begin(), step_rewards_.end(), rewards_.begin() + base);
    const auto done = env.AgentDone();
    const auto episode_done = env.EpisodeDone();
    const auto truncated = env.Truncated();
    bool any_truncated = false;
    for (int k = 0; k < K; ++k) {
      const int e = k / agents;
      const bool cut = done[k] && episode_done[e] && truncated[e];
      terminal_[base + k] = done[k] && !cut;
      truncated_[base + k] = cut;
      any_truncated = any_truncated || cut;
    }
    if (any_truncated) {
      start = Clock::now();
      nn::Tape& tape = *inference_tapes_[0];
      tape.Reset();
      const nn::Var final_obs = tape.Constant(env.FinalObservations().data(), K, obs_size_);
      const auto final_values = tape.Value(networks_->critic.Forward(tape, final_obs));
      for (int k = 0; k < K; ++k) truncated_values_[base + k] = truncated_[base + k] ? final_values(k, 0) : 0.0f;
      stats.inference_s += Seconds(start);
    }
    for (int e = 0; e < spec.num_envs; ++e) {
      if (!episode_done[e]) continue;
      const EpisodeSummary& s = env.LastEpisode(e);
      ++stats.episodes;
      stats.successes += IsSuccess(s.outcome);
      stats.length_sum += s.length;
      stats.return_sum += s.mean_return;
    }
  }
  // Values of the observations after the last step, for trajectories still running.
  nn::Tape& tape = *inference_tapes_[0];
  tape.Reset();
  const nn::Var x = tape.Constant(env.Observations().data(), K, obs_size_);
  const auto last_values = tape.Value(networks_->critic.Forward(tape, x));
  const auto alive = env.Alive();
  for (int k = 0; k < K; ++k) bootstrap_[k] = alive[k] ? last_values(k, 0) : 0.0f;
}

void Ippo::Update(IterationStats& stats, uint64_t shuffle_seed, bool train_actor) {
  sample_order_.clear();
  const std::size_t n = static_cast<std::size_t>(steps_) * slots_;
  for (std::size_t i = 0; i < n; ++i) {
    if (valid_[i]) sample_order_.push_back(static_cast<int32_t>(i));
  }
  stats.samples = static_cast<int64_t>(sample_order_.size());
  Communicator& comm = *comm_;
  const int64_t mb = settings_.minibatch_size;
  // This rank's rows of every minibatch (all of them alone), drawn from its own samples; as many
  // minibatches as the rank with the fewest samples fills.
  const int64_t rows = ShareOf(mb, comm.Rank(), comm.Size()).count;
  const int64_t num_minibatches = comm.AllreduceMin(static_cast<int64_t>(sample_order_.size()) / rows);
  Rng rng(RankSeed(shuffle_seed, comm.Rank()));
  auto actor_params = networks_->actor.Parameters();
  auto critic_params = networks_->critic.Parameters();
  for (int epoch = 0; epoch < settings_.epochs; ++epoch) {
    // Fisher-Yates with our own stream, so the order is reproducible everywhere.
    for (std::size_t i = sample_order_.size(); i > 1; --i) {
      std::swap(sample_order_[i - 1], sample_order_[rng.Below(static_cast<uint32_t>(i))]);
    }
    for (int64_t b = 0; b < num_minibatches; ++b) {
      // Rows sit anywhere in the rollout buffers: the copy waits on memory, so both cores share it.
      nn::ParallelFor(rows, 4.0 * obs_size_, [&](int64_t begin, int64_t end) {
        for (int64_t j = begin; j < end; ++j) {
          const int32_t i = sample_order_[static_cast<std::size_t>(b * rows + j)];
          std::copy_n(obs_.begin() + static_cast<std::size_t>(i) * obs_size_, obs_size_,
                      mb_obs_.begin() + static_cast<std::size_t>(j) * obs_size_);
          mb_actions_[j] = actions_[i];
          mb_old_log_probs_[j] = log_probs_[i];
          mb_advantages_[j] = advantages_[i];
          mb_returns_[j] = returns_[i];
        }
      });
      if (settings_.normalize_advantages) {
        // Sum and sum of squares over the whole minibatch: every rank normalises alike.
        double moments[2] = {0.0, 0.0};
        for (int64_t j = 0; j < rows; ++j) {
          moments[0] += mb_advantages_[j];
          moments[1] += static_cast<double>(mb_advantages_[j]) * mb_advantages_[j];
        }
        if (comm.Size() > 1) {
          const auto start = Clock::now();
          comm.AllreduceSum(moments);
          stats.allreduce_s += Seconds(start);
        }
        const double adv_mean = moments[0] / static_cast<double>(mb);
        const double std = std::sqrt(std::max(0.0, moments[1] / static_cast<double>(mb) - adv_mean * adv_mean));
        for (int64_t j = 0; j < rows; ++j) {
          mb_advantages_[j] = static_cast<float>((mb_advantages_[j] - adv_mean) / (std + 1e-8));
        }
      }
      nn::Tape& tape = train_tape_;
      tape.Reset();
      PpoBatch batch;
      batch.observations = mb_obs_.data();
      batch.rows = static_cast<int>(rows);
      batch.obs_size = obs_size_;
      batch.actions = std::span<const int32_t>(mb_actions_.data(), static_cast<std::size_t>(rows));
      batch.old_log_probs = mb_old_log_probs_.data();
      batch.advantages = mb_advantages_.data();
      batch.returns = mb_returns_.data();
      const PpoTerms terms = PpoObjective(tape, networks_->actor, networks_->critic, batch,
                                          {settings_.clip, settings_.entropy_coef, settings_.value_coef});
      actor_adam_->ZeroGrad();
      critic_adam_->ZeroGrad();
      tape.Backward(terms.loss);
      if (comm.Size() > 1) SumGradients(static_cast<float>(rows) / static_cast<float>(mb), stats);
      if (settings_.max_grad_norm > 0.0f) {
        nn::ClipGradNorm(actor_params, settings_.max_grad_norm);
        nn::ClipGradNorm(critic_params, settings_.max_grad_norm);
      }
      if (train_actor) actor_adam_->Step();
      critic_adam_->Step();

      // Diagnostics from the values the forward pass already computed.
      const auto new_log_prob = tape.Value(terms.log_prob);
      nn::ParallelFor(rows, 40.0, [&](int64_t begin, int64_t end) {
        for (int64_t j = begin; j < end; ++j) {
          const double log_ratio = static_cast<double>(new_log_prob(j, 0)) - mb_old_log_probs_[j];
          mb_ratios_[j] = std::exp(log_ratio);
          mb_kl_[j] = (mb_ratios_[j] - 1.0) - log_ratio;
        }
      });
      double kl = 0.0;
      int64_t clipped = 0;
      for (int64_t j = 0; j < rows; ++j) {
        kl += mb_kl_[j];
        clipped += std::abs(mb_ratios_[j] - 1.0) > settings_.clip;
      }
      stats.approx_kl += kl / static_cast<double>(rows);
      stats.clip_fraction += static_cast<double>(clipped) / static_cast<double>(rows);
      stats.policy_loss += -tape.Value(terms.surrogate)(0, 0);
      stats.value_loss += tape.Value(terms.value_loss)(0, 0);
      stats.entropy += tape.Value(terms.entropy)(0, 0);
      ++stats.minibatches;
    }
  }
}

void Ippo::SumGradients(float share, IterationStats& stats) {
  const auto start = Clock::now();
  if (all_parameters_.empty()) {
    all_parameters_ = networks_->actor.Parameters();
    for (nn::Parameter* p : networks_->critic.Parameters()) all_parameters_.push_back(p);
  }
  std::size_t total = 0;
  for (const nn::Parameter* p : all_parameters_) total += static_cast<std::size_t>(p->grad.size());
  if (gradient_buffer_.size() != total) gradient_buffer_.assign(total, 0.0f);
  std::size_t at = 0;
  for (const nn::Parameter* p : all_parameters_) {
    for (Eigen::Index k = 0; k < p->grad.size(); ++k) gradient_buffer_[at++] = share * p->grad.data()[k];
  }
  comm_->AllreduceSum(std::span<float>(gradient_buffer_));
  at = 0;
  for (nn::Parameter* p : all_parameters_) {
    std::copy_n(gradient_buffer_.begin() + static_cast<std::ptrdiff_t>(at), p->grad.size(), p->grad.data());
    at += static_cast<std::size_t>(p->grad.size());
  }
  stats.allreduce_s += Seconds(start);
}

void Ippo::ReduceStats(double share, IterationStats& stats) {
  const auto start = Clock::now();
  double values[] = {static_cast<double>(stats.episodes), static_cast<double>(stats.successes),
                     static_cast<double>(stats.length_sum), static_cast<double>(stats.samples), stats.return_sum,
                     share * stats.policy_loss, share * stats.value_loss, share * stats.entropy,
                     share * stats.approx_kl, share * stats.clip_fraction};
  comm_->AllreduceSum(values);
  stats.episodes = static_cast<int64_t>(values[0]);
  stats.successes = static_cast<int64_t>(values[1]);
  stats.length_sum = static_cast<int64_t>(values[2]);
  stats.samples = static_cast<int64_t>(values[3]);
  stats.return_sum = values[4];
  stats.policy_loss = values[5];
  stats.value_loss = values[6];
  stats.entropy = values[7];
  stats.approx_kl = values[8];
  stats.clip_fraction = values[9];
  stats.allreduce_s += Seconds(start);
}

void Ippo::CheckRanksAgree() {
  Fnv1a64 hash;
  for (nn::Mlp* network : {&networks_->actor, &networks_->critic}) {
    for (const nn::Parameter* p : network->Parameters()) {
      hash.Mix(p->value.data(), static_cast<std::size_t>(p->value.size()) * sizeof(float));
    }
  }
  uint64_t reference = hash.Value();
  comm_->Broadcast(std::as_writable_bytes(std::span<uint64_t>(&reference, 1)), 0);
  int64_t differing[1] = {hash.Value() != reference ? 1 : 0};
  comm_->AllreduceSum(differing);
  if (differing[0] > 0) {
    throw Error(fmt::format("algorithm 'ippo': ranks diverged after iteration {} ({} env steps): {} of {} ranks hold "
                            "parameters whose checksum differs from rank 0's ({:016x}, this rank {:016x}); every "
                            "rank must run the same build, config and checkpoint",
                            iteration_, env_steps_, differing[0], comm_->Size(), reference, hash.Value()));
  }
}

TrainSummary Ippo::Train(Environment& env, const TrainOptions& options) {
  const auto& spec = env.Spec();
  comm_ = options.communicator != nullptr ? options.communicator : &ThisProcessOnly();
  Communicator& comm = *comm_;
  EnsureNetworks(shape_.obs_size > 0 ? shape_.obs_size : spec.obs_size,
                 shape_.num_actions > 0 ? shape_.num_actions : spec.num_actions);
  if (spec.obs_size != networks_->shape.obs_size || spec.num_actions != networks_->shape.num_actions) {
    throw ConfigError("algorithm 'ippo': networks for observations of " + std::to_string(networks_->shape.obs_size) +
                      " and " + std::to_string(networks_->shape.num_actions) + " actions, environment '" +
                      env.ComponentName() + "' has " + std::to_string(spec.obs_size) + " and " +
                      std::to_string(spec.num_actions) + " (set obs_size / num_actions)");
  }
  // The games of every rank together: the batch and the steps per iteration are the job's.
  int64_t games[1] = {spec.num_envs};
  comm.AllreduceSum(games);
  if (settings_.minibatch_size < comm.Size()) {
    throw ConfigError("algorithm 'ippo': minibatch_size " + std::to_string(settings_.minibatch_size) + " is below the " +
                      std::to_string(comm.Size()) + " ranks; every rank needs rows of every minibatch");
  }
  const int64_t slots = games[0] * spec.num_learning;
  const int steps = static_cast<int>(std::max<int64_t>(1, settings_.batch_size / slots));
  EnsureBuffers(spec, steps);
  const int64_t env_steps_per_iteration = static_cast<int64_t>(steps) * games[0];
  const int64_t total_iterations = (options.total_env_steps + env_steps_per_iteration - 1) / env_steps_per_iteration;
  // Checkpoints fall on iteration boundaries where every game is reset from a seed derived from
  // the iteration, so a resumed run continues exactly as an uninterrupted one would.
  const int64_t checkpoint_every =
      options.checkpoint_interval > 0
          ? std::max<int64_t>(1, options.checkpoint_interval / env_steps_per_iteration)
          : total_iterations;

  if (!options.init_policy.empty()) LoadPolicyWeights(options.init_policy);
  std::unique_ptr<MetricsCsv> metrics;
  if (options.resume) {
    if (options.run_dir.empty()) throw ConfigError("algorithm 'ippo': resume needs a run folder");
    // Newest first; one that does not read (a writer killed before its rename reached the disk,
    // a damaged disk) is reported and the one before it is used.
    const std::vector<std::string> checkpoints = Checkpoints(options.run_dir);
    std::string loaded;
    for (auto it = checkpoints.rbegin(); it != checkpoints.rend() && loaded.empty(); ++it) {
      try {
        LoadCheckpoint(*it);
        loaded = *it;
      } catch (const FileError& e) {
        Log().warn("checkpoint {} does not read ({}); trying the one before it", *it, e.what());
      }
    }
    if (!checkpoints.empty() && loaded.empty()) {
      throw FileError(options.run_dir + ": none of its " + std::to_string(checkpoints.size()) +
                      " checkpoints reads; start a new run");
    }
    if (!loaded.empty()) Log().info("resumed from {} at {} env steps", loaded, env_steps_);
  }
  const bool writes = !options.run_dir.empty() && comm.Rank() == 0;
  if (writes) {
    metrics = std::make_unique<MetricsCsv>(options.run_dir + "/metrics.csv", kMetricColumns, options.resume, env_steps_);
  }

  const auto train_start = Clock::now();
  const int64_t start_steps = env_steps_;
  TrainSummary summary;
  IterationStats phases;  // the time columns summed over the iterations
  while (iteration_ < total_iterations) {
    if (iteration_ % checkpoint_every == 0) {
      env.Reset(RankSeed(DeriveSeed(options.seed, static_cast<uint64_t>(iteration_)), comm.Rank()));
      if (options.reward_hook) options.reward_hook->OnReset(env);
    }
    if (settings_.linear_lr) {
      const float frac = 1.0f - static_cast<float>(iteration_) / static_cast<float>(total_iterations);
      actor_adam_->SetLearningRate(0, settings_.actor_lr * frac);
      critic_adam_->SetLearningRate(0, settings_.critic_lr * frac);
    }
    IterationStats stats;
    const auto iteration_start = Clock::now();
    Rollout(env, steps, stats, options);
    ComputeGae({steps_, slots_, rewards_, values_, valid_, terminal_, truncated_, truncated_values_, bootstrap_},
               settings_.gamma, settings_.gae_lambda, advantages_, returns_);
    const auto update_start = Clock::now();
    const bool train_actor = env_steps_ >= settings_.freeze_actor_steps;
    Update(stats, DeriveSeed(DeriveSeed(options.seed, kShuffleStream), static_cast<uint64_t>(iteration_)), train_actor);
    stats.update_s = Seconds(update_start) - stats.allreduce_s;
    if (comm.Size() > 1) {
      ReduceStats(static_cast<double>(ShareOf(settings_.minibatch_size, comm.Rank(), comm.Size()).count) /
                      static_cast<double>(settings_.minibatch_size),
                  stats);
    }
    env_steps_ += env_steps_per_iteration;
    ++iteration_;
    if (comm.Size() > 1 && iteration_ % std::max<int64_t>(1, options.rank_check_interval) == 0) CheckRanksAgree();
    const double seconds = Seconds(iteration_start);
    phases.step_s += stats.step_s;
    phases.inference_s += stats.inference_s;
    phases.reward_hook_s += stats.reward_hook_s;
    phases.update_s += stats.update_s;
    phases.allreduce_s += stats.allreduce_s;

    const double mb = std::max<int64_t>(1, stats.minibatches);
    const double episodes = static_cast<double>(stats.episodes);
    const double success = episodes > 0 ? stats.successes / episodes : 0.0;
    summary.final_success_rate = success;
    const double steps_per_s = static_cast<double>(env_steps_per_iteration) / seconds;
    if (metrics) {
      metrics->Write({static_cast<double>(env_steps_), static_cast<double>(iteration_), steps_per_s, episodes,
                      episodes > 0 ? stats.return_sum / episodes : 0.0, success,
                      episodes > 0 ? static_cast<double>(stats.length_sum) / episodes : 0.0, stats.policy_loss / mb,
                      stats.value_loss / mb, stats.entropy / mb, stats.approx_kl / mb, stats.clip_fraction / mb,
                      actor_adam_->LearningRate(0), critic_adam_->LearningRate(0), static_cast<double>(stats.samples),
                      stats.step_s, stats.inference_s, stats.reward_hook_s, stats.update_s});
    }
    const double elapsed = Seconds(train_start);
    const double rate = static_cast<double>(env_steps_ - start_steps) / std::max(elapsed, 1e-9);
    const double left = static_cast<double>(total_iterations * env_steps_per_iteration - env_steps_) / std::max(rate, 1e-9);
    // Where the iteration's time went (this rank's; the rest is GAE and bookkeeping).
    std::string split = fmt::format("step {:.0f}% infer {:.0f}% update {:.0f}%", 100.0 * stats.step_s / seconds,
                                    100.0 * (stats.inference_s + stats.reward_hook_s) / seconds,
                                    100.0 * stats.update_s / seconds);
    if (comm.Size() > 1) split += fmt::format(" allreduce {:.0f}% ({} ranks)", 100.0 * stats.allreduce_s / seconds, comm.Size());
    Log().info("{:>11} env steps | {:6.0f} steps/s | success {:5.1f}% over {:4.0f} episodes | length {:5.1f} | "
               "entropy {:.3f} | kl {:.4f} | {} | {:.0f} s left",
               env_steps_, steps_per_s, 100.0 * success, episodes,
               episodes > 0 ? static_cast<double>(stats.length_sum) / episodes : 0.0, stats.entropy / mb,
               stats.approx_kl / mb, split, left);
    const bool at_boundary = iteration_ % checkpoint_every == 0 || iteration_ == total_iterations;
    if (at_boundary && writes) {
      SaveCheckpoint(CheckpointPath(options.run_dir, env_steps_));
      PruneCheckpoints(options.run_dir, options.keep_checkpoints);
    }
  }
  summary.env_steps = env_steps_;
  summary.trained_env_steps = env_steps_ - start_steps;
  summary.seconds = Seconds(train_start);
  summary.phase_seconds = {{"stepping", phases.step_s}, {"inference", phases.inference_s},
                           {"reward_hook", phases.reward_hook_s}, {"update", phases.update_s}};
  if (comm.Size() > 1) summary.phase_seconds.emplace_back("allreduce", phases.allreduce_s);
  return summary;
}

void Ippo::SaveCheckpoint(const std::string& path) const {
  auto file = h5::File::Create(path);
  h5::Group& root = file.Root();
  WriteComponentIdentity(root, *this);
  root.SetAttribute("env_steps", env_steps_);
  root.SetAttribute("iteration", iteration_);
  auto policy_group = root.CreateGroup("policy");
  WriteComponentIdentity(policy_group, *policy_);
  policy_->SaveState(policy_group);
  auto optimizer = root.CreateGroup("optimizer");
  auto actor = optimizer.CreateGroup("actor");
  actor_adam_->SaveState(actor);
  auto critic = optimizer.CreateGroup("critic");
  critic_adam_->SaveState(critic);
  file.Commit();
}

void Ippo::LoadCheckpoint(const std::string& path) {
  const h5::File file = h5::File::OpenReadOnly(path);
  const h5::Group& root = file.Root();
  if (!networks_) {
    const Params saved = Params::Resolve(NetworkParamSpecs(), ReadComponentIdentity(root.OpenGroup("policy")).params,
                                         path + ": policy parameters");
    EnsureNetworks(static_cast<int>(saved.GetInt("obs_size")), static_cast<int>(saved.GetInt("num_actions")));
  }
  policy_->LoadState(root.OpenGroup("policy"));
  const h5::Group optimizer = root.OpenGroup("optimizer");
  actor_adam_->LoadState(optimizer.OpenGroup("actor"));
  critic_adam_->LoadState(optimizer.OpenGroup("critic"));
  env_steps_ = root.GetIntAttribute("env_steps");
  iteration_ = root.GetIntAttribute("iteration");
}

}  // namespace prefmarl::ippo

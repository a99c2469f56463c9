#include "prefmarl/reward/reward_model.hpp"

#include <algorithm>
#include <cmath>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/nn/io.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"

namespace prefmarl {

RewardModel::~RewardModel() = default;

namespace {

std::string InputsText(const RewardModelInputs& in) {
  return "environment '" + in.environment + "' with " + std::to_string(in.num_learning) + " learning agents of " +
         std::to_string(in.num_agents) + ", observations of " + std::to_string(in.obs_size) + " and " +
         std::to_string(in.num_actions) + " actions";
}

constexpr const char* kRewardModelFormat = "prefmarl.reward_model";
// Version 2 is an ensemble's file (its members in groups member_<k>); a single model's stays 1,
// so that its file is what it was before ensembles, and older readers refuse an ensemble by version.
constexpr int64_t kRewardModelVersion = 1, kRewardEnsembleVersion = 2;

std::string MemberGroup(int k) { return "member_" + std::to_string(k); }

void SaveWeights(h5::Group& group, RewardModel& model) {
  auto network = group.CreateGroup("network");
  nn::SaveParameters(network, model.Network());
  auto statistics = group.CreateGroup("statistics");
  nn::SaveParameters(statistics, model.Statistics());
}

void LoadWeights(const h5::Group& group, RewardModel& model) {
  nn::LoadParameters(group.OpenGroup("network"), model.Network());
  nn::LoadParameters(group.OpenGroup("statistics"), model.Statistics());
}

RewardScale ReadScale(const h5::Group& group, const std::string& where) {
  const RewardScale scale{group.GetDoubleAttribute("reward_mean"), group.GetDoubleAttribute("reward_std")};
  if (!(scale.std > 0.0)) throw FileError(where + ": attribute reward_std must be > 0");
  return scale;
}

}  // namespace

ParamSpec FeedbackLevelSpec(const std::string& default_level) {
  return ParamSpec::String("feedback_level", default_level, "pairs it is trained on by default: agent or team")
      .Choices({"agent", "team"});
}

void RewardModel::RequireConfigured(const char* what) const {
  if (!configured_) {
    throw ConfigError("reward model '" + ComponentName() + "': " + what + " before Configure() (no inputs known yet)");
  }
}

void RewardModel::Configure(const RewardModelInputs& inputs, uint64_t seed) {
  if (configured_) throw ConfigError("reward model '" + ComponentName() + "' is configured already");
  if (inputs.num_learning <= 0 || inputs.num_agents < inputs.num_learning || inputs.num_actions <= 0 ||
      inputs.obs_size < 0) {
    throw ConfigError("reward model '" + ComponentName() + "': invalid inputs (" + InputsText(inputs) + ")");
  }
  DoConfigure(inputs, seed);
  inputs_ = inputs;
  configured_ = true;
}

FeedbackLevel RewardModel::DefaultLevel() const {
  return FeedbackLevelFromString(ResolvedParams().GetString("feedback_level"));
}

EncodedEpisode RewardModel::Encode(const EpisodeRecord& episode) const {
  RequireConfigured("Encode()");
  const std::string where = "episode " + std::to_string(episode.id);
  if (episode.num_learning != inputs_.num_learning || episode.num_agents != inputs_.num_agents) {
    throw FileError(where + " has " + std::to_string(episode.num_learning) + " learning agents of " +
                    std::to_string(episode.num_agents) + "; reward model '" + ComponentName() + "' is for " +
                    InputsText(inputs_));
  }
  if (ReadsObservations() && (episode.obs_size != inputs_.obs_size || episode.observation.empty())) {
    throw FileError(where + " has no observations of " + std::to_string(inputs_.obs_size) + " floats; reward model '" +
                    ComponentName() + "' reads them (collect the dataset with observations)");
  }
  EncodedEpisode out;
  out.id = episode.id;
  out.length = episode.length;
  out.num_learning = episode.num_learning;
  out.action.assign(episode.action.begin(), episode.action.end());
  out.last_step.assign(episode.num_learning, -1);
  for (int t = 0; t < episode.length; ++t) {
    for (int i = 0; i < episode.num_learning; ++i) {
      const int a = episode.action[episode.StepIndex(t, i)];
      if (a >= inputs_.num_actions) {
        throw FileError(where + ", step " + std::to_string(t) + ", agent " + std::to_string(i) + ": action " +
                        std::to_string(a) + " is outside [0, " + std::to_string(inputs_.num_actions) + ")");
      }
      if (a >= 0) out.last_step[i] = t;
    }
  }
  DoEncode(episode, out);
  return out;
}

void RewardModel::FitInputStatistics(std::span<const EncodedEpisode* const> training) {
  RequireConfigured("FitInputStatistics()");
  if (training.empty()) throw ConfigError("reward model '" + ComponentName() + "': no training episodes to fit inputs to");
  DoFitInputStatistics(training);
}

double RewardModel::LearningRateScale(const nn::Parameter& parameter, FeedbackLevel level) const {
  RequireConfigured("LearningRateScale()");
  const double scale = DoLearningRateScale(parameter, level);
  if (!(scale > 0.0 && std::isfinite(scale))) {
    throw Error("reward model '" + ComponentName() + "' gives parameter '" + parameter.name +
                "' a learning-rate scale of " + std::to_string(scale) + ", expected a finite value > 0");
  }
  return scale;
}

bool RewardModel::Augment(const EncodedEpisode& in, EncodedEpisode& out, Rng& rng) const {
  RequireConfigured("Augment()");
  if (!DoAugment(in, out, rng)) return false;
  if (out.features.size() != in.features.size()) {
    throw Error("reward model '" + ComponentName() + "' augmented episode " + std::to_string(in.id) + " into " +
                std::to_string(out.features.size()) + " features instead of " + std::to_string(in.features.size()));
  }
  out.id = in.id;
  out.length = in.length;
  out.num_learning = in.num_learning;
  out.action = in.action;
  out.last_step = in.last_step;
  return true;
}

nn::Var RewardModel::Score(nn::Tape& tape, std::span<const EncodedEpisode* const> batch) {
  RequireConfigured("Score()");
  if (batch.empty()) throw ConfigError("reward model '" + ComponentName() + "': Score() of an empty batch");
  for (const EncodedEpisode* e : batch) {
    if (e->num_learning != inputs_.num_learning || e->length <= 0 ||
        e->action.size() != static_cast<std::size_t>(e->length) * e->num_learning) {
      throw ConfigError("reward model '" + ComponentName() + "': episode " + std::to_string(e->id) +
                        " was not encoded for this model");
    }
  }
  const nn::Var scores = DoScore(tape, batch);
  if (scores.rows() != static_cast<int>(batch.size()) * inputs_.num_learning || scores.cols() != 1) {
    throw Error("reward model '" + ComponentName() + "' scored " + std::to_string(scores.rows()) + " x " +
                std::to_string(scores.cols()) + " for " + std::to_string(batch.size()) + " episodes of " +
                std::to_string(inputs_.num_learning) + " agents (expected one row per agent)");
  }
  return scores;
}

void RewardModel::CheckEnvironment(const Environment& env) const {
  RequireConfigured("CheckEnvironment()");
  const EnvironmentSpec& spec = env.Spec();
  const RewardModelInputs given{env.ComponentName(), spec.num_learning, spec.num_agents, spec.obs_size, spec.num_actions};
  if (!(given == inputs_)) {
    throw ConfigError("reward model '" + ComponentName() + "' was made for " + InputsText(inputs_) +
                      ", but the batch is " + InputsText(given));
  }
}

void RewardModel::Begin(const Environment& env, bool running_rewards) {
  CheckEnvironment(env);
  if (running_rewards && !GivesRunningRewards()) {
    throw ConfigError("reward model '" + ComponentName() +
                      "' gives no running rewards (R of a trajectory so far), which the potential-based "
                      "delivery of the learned reward needs; deliver it at the end of the trajectory instead");
  }
  const EnvironmentSpec& spec = env.Spec();
  const std::size_t slots = static_cast<std::size_t>(spec.num_envs) * spec.num_learning;
  terminal_rewards_.assign(slots, 0.0f);
  running_rewards_.assign(running_rewards ? slots : 0, 0.0f);
  DoBegin(env);
}

void RewardModel::Observe(const Environment& env, std::span<const int32_t> actions) {
  const std::size_t slots = static_cast<std::size_t>(env.Spec().num_envs) * env.Spec().num_learning;
  if (terminal_rewards_.size() != slots) {
    throw ConfigError("reward model '" + ComponentName() + "': Observe() before Begin() on this batch");
  }
  if (actions.size() != slots) {
    throw ConfigError("reward model '" + ComponentName() + "': Observe() got " + std::to_string(actions.size()) +
                      " actions for " + std::to_string(slots) + " agents");
  }
  std::fill(terminal_rewards_.begin(), terminal_rewards_.end(), 0.0f);
  std::fill(running_rewards_.begin(), running_rewards_.end(), 0.0f);
  DoObserve(env, actions, terminal_rewards_, running_rewards_);
}

void RewardModel::Save(const std::string& path, const std::vector<std::pair<std::string, std::string>>& attributes) const {
  RequireConfigured("Save()");
  auto& self = const_cast<RewardModel&>(*this);  // parameters are read, never changed
  auto* const ensemble = dynamic_cast<RewardEnsemble*>(&self);
  auto file = h5::File::Create(path);
  h5::Group& root = file.Root();
  root.SetAttribute("format", std::string(kRewardModelFormat));
  root.SetAttribute("version", ensemble ? kRewardEnsembleVersion : kRewardModelVersion);
  WriteComponentIdentity(root, *this);
  root.SetAttribute("input_environment", inputs_.environment);
  root.SetAttribute("input_num_learning", int64_t{inputs_.num_learning});
  root.SetAttribute("input_num_agents", int64_t{inputs_.num_agents});
  root.SetAttribute("input_obs_size", int64_t{inputs_.obs_size});
  root.SetAttribute("input_num_actions", int64_t{inputs_.num_actions});
  root.SetAttribute("reward_mean", scale_.mean);
  root.SetAttribute("reward_std", scale_.std);
  for (const auto& [key, value] : attributes) root.SetAttribute("meta_" + key, value);
  if (!ensemble) {
    SaveWeights(root, self);
  } else {
    root.SetAttribute("ensemble_size", int64_t{ensemble->Size()});
    for (int k = 0; k < ensemble->Size(); ++k) {
      auto member = root.CreateGroup(MemberGroup(k));
      member.SetAttribute("reward_mean", ensemble->Member(k).Scale().mean);
      member.SetAttribute("reward_std", ensemble->Member(k).Scale().std);
      SaveWeights(member, ensemble->Member(k));
    }
  }
  file.Commit();
}

std::shared_ptr<RewardModel> RewardModel::Load(const std::string& path, const Registry& registry) {
  const h5::File file = h5::File::OpenReadOnly(path);
  const h5::Group& root = file.Root();
  if (!root.HasAttribute("format") || root.GetStringAttribute("format") != kRewardModelFormat) {
    throw FileError(path + ": not a prefmarl reward model (no attribute format = " + kRewardModelFormat + ")");
  }
  const int64_t version = root.GetIntAttribute("version");
  if (version != kRewardModelVersion && version != kRewardEnsembleVersion) {
    throw FileError(path + ": reward model format version " + std::to_string(version) + ", this prefmarl reads versions " +
                    std::to_string(kRewardModelVersion) + " (one model) and " + std::to_string(kRewardEnsembleVersion) +
                    " (an ensemble)");
  }
  const int64_t size = version == kRewardEnsembleVersion ? root.GetIntAttribute("ensemble_size") : 0;
  if (version == kRewardEnsembleVersion && (size < 1 || size > 1000)) {
    throw FileError(path + ": attribute ensemble_size " + std::to_string(size) + " must lie in [1, 1000]");
  }
  const ComponentIdentity identity = ReadComponentIdentity(root);
  if (identity.interface_name != kInterfaceName) {
    throw FileError(path + ": holds a " + identity.interface_name + ", not a reward model");
  }
  std::shared_ptr<RewardModel> model;
  std::shared_ptr<RewardEnsemble> ensemble;
  try {
    const YAML::Node params = StoredParams(identity, registry);
    if (size > 0) {
      ensemble = std::make_shared<RewardEnsemble>(registry, identity.component, params, static_cast<int>(size));
      model = ensemble;
    } else {
      model = registry.Create<RewardModel>(identity.component, params);
    }
  } catch (const PluginError& e) {
    // A component that is not loaded: which file needs it is the first thing to know.
    if (registry.Contains(kInterfaceName, identity.component)) throw;
    throw PluginError(path + ": " + e.what());
  }
  RewardModelInputs inputs;
  inputs.environment = root.GetStringAttribute("input_environment");
  inputs.num_learning = static_cast<int>(root.GetIntAttribute("input_num_learning"));
  inputs.num_agents = static_cast<int>(root.GetIntAttribute("input_num_agents"));
  inputs.obs_size = static_cast<int>(root.GetIntAttribute("input_obs_size"));
  inputs.num_actions = static_cast<int>(root.GetIntAttribute("input_num_actions"));
  model->Configure(inputs, 0);
  if (!ensemble) {
    LoadWeights(root, *model);
  } else {
    for (int k = 0; k < ensemble->Size(); ++k) {
      const h5::Group member = root.OpenGroup(MemberGroup(k));
      LoadWeights(member, ensemble->Member(k));
      ensemble->Member(k).SetScale(ReadScale(member, path + ": group " + MemberGroup(k)));
    }
  }
  model->SetScale(ReadScale(root, path));
  return model;
}

std::string RewardModel::ReadAttribute(const std::string& path, const std::string& name) {
  const h5::File file = h5::File::OpenReadOnly(path);
  const std::string key = "meta_" + name;
  return file.Root().HasAttribute(key) ? file.Root().GetStringAttribute(key) : std::string();
}

}  // namespace prefmarl

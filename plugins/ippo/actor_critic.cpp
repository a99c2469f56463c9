#include "actor_critic.hpp"

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/io.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl::ippo {

ParamSpecs NetworkParamSpecs() {
  return {
      ParamSpec::Int("obs_size", 0, "floats per observation; 0 = the environment's (usv_pursuit: 54)").NonNegative(),
      ParamSpec::Int("num_actions", 0, "discrete actions; 0 = the environment's (usv_pursuit: 3)").NonNegative(),
      ParamSpec::IntList("hidden_sizes", {64, 64}, "hidden layer widths of the actor and of the critic").Min(1),
      ParamSpec::String("activation", "tanh", "activation between layers").Choices({"tanh", "relu"}),
  };
}

NetworkShape NetworkShapeFrom(const Params& params) {
  NetworkShape shape;
  shape.obs_size = static_cast<int>(params.GetInt("obs_size"));
  shape.num_actions = static_cast<int>(params.GetInt("num_actions"));
  shape.hidden.clear();
  for (int64_t h : params.GetInts("hidden_sizes")) shape.hidden.push_back(static_cast<int>(h));
  shape.activation = nn::ActivationFromString(params.GetString("activation"));
  return shape;
}

namespace {
std::vector<int> Sizes(const NetworkShape& shape, int out) {
  std::vector<int> sizes{shape.obs_size};
  sizes.insert(sizes.end(), shape.hidden.begin(), shape.hidden.end());
  sizes.push_back(out);
  return sizes;
}
}  // namespace

ActorCritic::ActorCritic(const NetworkShape& s)
    : shape(s), actor(Sizes(s, s.num_actions), s.activation), critic(Sizes(s, 1), s.activation) {}

namespace {
const NetworkShape& RequireSizes(const NetworkShape& shape) {
  if (shape.obs_size <= 0 || shape.num_actions <= 0) {
    throw ConfigError("policy 'ippo' needs obs_size and num_actions; load a trained one with --policy FILE.h5");
  }
  return shape;
}
}  // namespace

IppoPolicy::IppoPolicy(const Params& params)
    : networks_(std::make_shared<ActorCritic>(RequireSizes(NetworkShapeFrom(params)))) {}

IppoPolicy::IppoPolicy(std::shared_ptr<ActorCritic> networks) : networks_(std::move(networks)) {
  YAML::Node shape;
  shape["obs_size"] = networks_->shape.obs_size;
  shape["num_actions"] = networks_->shape.num_actions;
  shape["hidden_sizes"] = networks_->shape.hidden;
  shape["activation"] = nn::ToString(networks_->shape.activation);
  SetIdentity(kInterfaceName, "ippo", Params::Resolve(NetworkParamSpecs(), shape, "policy 'ippo'"));
}

void IppoPolicy::SaveState(h5::Group& group) const {
  auto actor = group.CreateGroup("actor");
  nn::SaveParameters(actor, networks_->actor);
  auto critic = group.CreateGroup("critic");
  nn::SaveParameters(critic, networks_->critic);
}

void IppoPolicy::LoadState(const h5::Group& group) {
  nn::LoadParameters(group.OpenGroup("actor"), networks_->actor);
  nn::LoadParameters(group.OpenGroup("critic"), networks_->critic);
}

void IppoPolicy::DoAct(Environment& env, bool greedy, std::span<int32_t> actions) {
  const auto& spec = env.Spec();
  if (spec.obs_size != networks_->shape.obs_size || spec.num_actions != networks_->shape.num_actions) {
    throw ConfigError("policy 'ippo' was built for observations of " + std::to_string(networks_->shape.obs_size) +
                      " floats and " + std::to_string(networks_->shape.num_actions) + " actions; environment '" +
                      env.ComponentName() + "' has " + std::to_string(spec.obs_size) + " and " +
                      std::to_string(spec.num_actions));
  }
  const int rows = spec.num_envs * spec.num_learning;
  tape_.Reset();
  const nn::Var obs = tape_.Constant(env.Observations().data(), rows, spec.obs_size);
  const nn::Var logits = networks_->actor.Forward(tape_, obs);
  const int agents = spec.num_learning;
  ChooseActions(tape_.Value(logits), env.Alive(), greedy, agents,
                [&](int row) -> Rng& { return env.ActionRng(row / agents); }, actions, {});
}

}  // namespace prefmarl::ippo

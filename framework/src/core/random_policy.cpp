// The built-in `random` policy: uniform actions for every alive agent of any environment.
#include <memory>

#include "prefmarl/core/plugin.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/policy.hpp"

namespace prefmarl {
namespace {

class RandomPolicy final : public Policy {
 protected:
  void DoAct(Environment& env, bool /*greedy*/, std::span<int32_t> actions) override {
    const auto& spec = env.Spec();
    const auto alive = env.Alive();
    for (int e = 0; e < spec.num_envs; ++e) {
      Rng& rng = env.ActionRng(e);
      for (int i = 0; i < spec.num_learning; ++i) {
        const std::size_t k = static_cast<std::size_t>(e) * spec.num_learning + i;
        // Draw for dead agents too, so one agent's death does not shift the others' streams.
        const int32_t draw = static_cast<int32_t>(rng.Below(static_cast<uint32_t>(spec.num_actions)));
        actions[k] = alive[k] ? draw : -1;
      }
    }
  }
};

}  // namespace

void RegisterBuiltinComponents(Registry& registry) {
  PluginRegistrar registrar("<built-in>");
  registrar.Add<Policy>("random", "Uniformly random action for every alive agent (greedy is ignored)", {},
                        [](const Params&) { return std::make_unique<RandomPolicy>(); });
  for (auto& info : registrar.Components()) {
    if (!registry.Contains(info.interface_name, info.name)) registry.Add(std::move(info));
  }
}

}  // namespace prefmarl

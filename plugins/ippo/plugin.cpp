// Registration of IPPO: the algorithm, and the policy its checkpoints recreate.
#include <memory>

#include "actor_critic.hpp"
#include "ippo.hpp"
#include "prefmarl/core/plugin.hpp"

PREFMARL_PLUGIN("ippo") {
  using namespace prefmarl;
  registrar.Add<Algorithm>("ippo", "Independent PPO with a shared actor and critic (paper Table I defaults)",
                           ippo::Ippo::Specs(), [](const Params& p) { return std::make_unique<ippo::Ippo>(p); });
  registrar.Add<Policy>("ippo", "The actor of an IPPO checkpoint (create it with --policy FILE.h5)",
                        ippo::NetworkParamSpecs(),
                        [](const Params& p) { return std::make_unique<ippo::IppoPolicy>(p); });
}

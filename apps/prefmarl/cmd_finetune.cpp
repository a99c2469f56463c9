// `prefmarl finetune --policy P.h5 --reward-model RM.h5 --lambda L [--member K] [--config FILE] [--set ...]
// --out DIR [--resume] [--json]`: fine-tunes a policy with a learned reward (eq. 6) and writes a
// run folder like train's, with the result scored beside the starting policy. The stage and its
// config are in prefmarl/stages/finetune.hpp; the flags fill the config's `finetune` section.
#include <iostream>

#include "commands.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/stages/finetune.hpp"
#include "prefmarl/stages/stage_commands.hpp"

namespace prefmarl::cli {
namespace {

struct FinetuneArgs {
  FinetuneFlags flags;
  std::string out;
  bool resume = false;
  bool json = false;
};

void Finetune(const FinetuneArgs& args) {
  FinetuneOptions options = FinetuneOptionsFrom(args.flags);
  options.run_dir = args.out;
  options.resume = args.resume;
  options.communicator = &WorldCommunicator();  // under mpirun / srun the ranks fine-tune together
  const FinetuneSummary summary = RunFinetuneStage(options);
  if (args.json && options.communicator->Rank() == 0) std::cout << summary.train.ToJson().dump(2) << "\n";
}

const CommandRegistration kFinetune("finetune", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("finetune", "Fine-tune a policy with a learned reward (writes a run folder)");
  auto args = std::make_shared<FinetuneArgs>();
  cmd->add_option("--policy", args->flags.policy, "Policy to fine-tune (default: the config's finetune.policy)");
  cmd->add_option("--reward-model", args->flags.reward_model, "Learned reward model (.h5 of fit-reward)");
  const ParamSpec lambda = LambdaSpec();
  cmd->add_option("--lambda", args->flags.lambda,
                  "Weight of the standardised learned reward, " + lambda.ConstraintText() +
                      " (default: the config's finetune.lambda)");
  cmd->add_option("--member", args->flags.member,
                  "With an ensemble's reward model: fine-tune on member k alone (cost 1x) instead of the members' "
                  "mean (cost K x one model)");
  cmd->add_option("--config", args->flags.config, "Fine-tuning config (default configs/finetune.yaml)");
  cmd->add_option("--set", args->flags.overrides, "key=value override of the config (repeatable)")
      ->check(OverrideValidator());
  cmd->add_option("--out", args->out, "Run folder (default: <runs_dir>/<name> of the config)");
  cmd->add_flag("--resume", args->resume, "Continue the run from its last checkpoint");
  cmd->add_flag("--json", args->json, "Print a JSON summary at the end");
  cmd->callback([args] { Finetune(*args); });
});

}  // namespace
}  // namespace prefmarl::cli

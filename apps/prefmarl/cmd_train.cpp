// `prefmarl train --config FILE.yaml [--set key=value ...] [--resume] [--json]`: trains a policy
// with an Algorithm component on an Environment component and writes runs/<name>/. The config
// keys and the run folder are those of the training stage (prefmarl/stages/train_stage.hpp). Under
// `mpirun -n K` the K ranks train one policy data-parallel.
#include <iostream>

#include "commands.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/stages/stage_commands.hpp"
#include "prefmarl/stages/train_stage.hpp"

namespace prefmarl::cli {
namespace {

struct TrainArgs {
  TrainFlags flags;
  bool resume = false;
  bool json = false;
};

void Train(const TrainArgs& args) {
  TrainStageOptions options = TrainStageOptionsFrom(args.flags);
  options.resume = args.resume;
  // Under mpirun / srun the ranks train together (docs/scale-out.md).
  options.communicator = &WorldCommunicator();
  const TrainStageSummary summary = RunTrainStage(options);
  if (args.json && options.communicator->Rank() == 0) std::cout << summary.ToJson().dump(2) << "\n";
}

const CommandRegistration kTrain("train", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("train", "Train a policy (writes runs/<name>/: config, log, metrics.csv, checkpoints)");
  auto args = std::make_shared<TrainArgs>();
  cmd->add_option("--config", args->flags.config, "Experiment YAML, e.g. configs/base.yaml")->required();
  cmd->add_option("--set", args->flags.overrides, "key=value override of the config (repeatable), e.g. seed=2")
      ->check(OverrideValidator());
  cmd->add_flag("--resume", args->resume, "Continue the run from its last checkpoint");
  cmd->add_flag("--json", args->json, "Print a JSON summary at the end");
  cmd->callback([args] { Train(*args); });
});

}  // namespace
}  // namespace prefmarl::cli

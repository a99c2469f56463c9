// `prefmarl reproduce --config configs/reproduce/paper.yaml --out DIR [--set key=value ...]`: the
// paper's whole pipeline as resumable stages (prefmarl/stages/reproduce.hpp); DIR/report.md holds every
// table and figure beside the paper's numbers. Run it again to continue or to re-run what a
// changed setting affects. Under `mpirun -n K` the ranks share the independent stages.
#include <iostream>

#include "commands.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/stages/reproduce.hpp"

namespace prefmarl::cli {
namespace {

struct ReproduceArgs {
  std::string config_path, out;
  std::vector<std::string> overrides;
};

const CommandRegistration kReproduce("reproduce", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("reproduce", "Run the paper's pipeline as resumable stages (DIR/report.md)");
  auto args = std::make_shared<ReproduceArgs>();
  cmd->add_option("--config", args->config_path, "Pipeline YAML, e.g. configs/reproduce/quick.yaml")->required();
  cmd->add_option("--out", args->out, "Output folder (run again with the same folder to continue)")->required();
  cmd->add_option("--set", args->overrides, "key=value override of the config (repeatable), e.g. finetune.lambda=2")
      ->check(OverrideValidator());
  cmd->callback([args] {
    ReproduceOptions options;
    options.config = LoadYamlFile(args->config_path);
    ApplyOverrides(options.config, args->overrides);
    options.source = args->config_path;
    options.out_dir = args->out;
    // Under mpirun / srun the ranks share the independent stages (docs/scale-out.md).
    options.communicator = &WorldCommunicator();
    const ReproduceSummary summary = RunReproduction(options);
    if (options.communicator->Rank() == 0) std::cout << "report: " << summary.report_path << " (" << static_cast<int>(summary.seconds) << " s)\n";
  });
});

}  // namespace
}  // namespace prefmarl::cli

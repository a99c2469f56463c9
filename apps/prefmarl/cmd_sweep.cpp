// `prefmarl sweep --config SWEEP.yaml --out DIR [--set key=value ...] [--list] [--json]`: many
// independent runs of `train`, `fit-reward` or `finetune` over a list or grid of their settings
// (prefmarl/stages/sweep.hpp), resumable; under `mpirun -n K` each run goes to whichever rank is free.
// Rank 0 writes DIR/summary.{md,csv,json}, one row per run.
#include <iostream>

#include <fmt/format.h>

#include "commands.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/stages/sweep.hpp"

namespace prefmarl::cli {
namespace {

struct SweepArgs {
  std::string config_path, out;
  std::vector<std::string> overrides;
  bool list = false;
  bool json = false;
};

constexpr const char* kSweepFileHelp = R"(The sweep file (YAML; docs/scale-out.md#sweeps):
  command: train | fit-reward | finetune
  base: {<flag>: value, ..., set: {<config key>: value, ...}}   every run's settings
  grid: {<flag>: [values], set: {<config key>: [values]}}        every combination is a run
  runs: [{name: NAME, <flag>: value, set: {...}}, ...]          listed runs, each x the grid
Flags (the command's, without --): train: config; finetune: config, policy, reward-model, lambda;
fit-reward: episodes, labels, model, level, noise, seed. Runs go to DIR/runs/<name> (name: the
entry's name, else the varied keys and values, e.g. lambda2_seed1). Finished runs are skipped on a
rerun, interrupted ones continue; a failed run is recorded, the others go on, and the exit status
is then 1.)";

void Sweep(const SweepArgs& args) {
  SweepOptions options;
  options.spec = LoadYamlFile(args.config_path);
  ApplyOverrides(options.spec, args.overrides);
  options.source = args.config_path;
  options.out_dir = args.out;
  options.communicator = &WorldCommunicator();
  const bool rank0 = options.communicator->Rank() == 0;
  if (args.list) {
    const SweepSummary plan = PlanSweep(options.spec, options.source, options.out_dir);
    if (!rank0) return;
    if (args.json) {
      std::cout << plan.ToJson().dump(2) << "\n";
    } else {
      for (const SweepRun& run : plan.runs) std::cout << run.name << ": " << run.command_line << "\n";
    }
    return;
  }
  const SweepSummary summary = RunSweep(options);
  if (!rank0) return;
  if (args.json) std::cout << summary.ToJson().dump(2) << "\n";
  std::cout << fmt::format("summary: {} ({} runs: {} ran, {} skipped, {} failed; {:.0f} s)\n", summary.summary_path,
                           summary.runs.size(), summary.ran, summary.skipped, summary.failed, summary.seconds);
  if (summary.failed > 0) {
    for (const SweepRun& run : summary.runs) {
      if (run.status != "failed") continue;
      throw Error(fmt::format("sweep: {} of {} runs failed, the first '{}': {} (all in {}; run the sweep again to retry them)",
                              summary.failed, summary.runs.size(), run.name, run.error, summary.summary_path));
    }
  }
}

const CommandRegistration kSweep("sweep", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand(
      "sweep", "Run train, fit-reward or finetune over a list or grid of settings, resumable (DIR/summary.md)");
  auto args = std::make_shared<SweepArgs>();
  cmd->add_option("--config", args->config_path, "Sweep YAML, e.g. configs/sweep/lambdas.yaml")->required();
  cmd->add_option("--out", args->out, "Sweep folder (run again with the same folder to continue)")->required();
  cmd->add_option("--set", args->overrides,
                  "key=value override of the sweep file (repeatable), e.g. base.set.total_env_steps=100000")
      ->check(OverrideValidator());
  cmd->add_flag("--list", args->list, "Print each run's name and command line, run nothing, write nothing");
  cmd->add_flag("--json", args->json, "Print the summary (with --list: the plan) as JSON");
  cmd->footer(kSweepFileHelp);
  cmd->callback([args] { Sweep(*args); });
});

}  // namespace
}  // namespace prefmarl::cli

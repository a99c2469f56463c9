// `prefmarl sweep`: many independent runs of one command (`train`, `fit-reward` or `finetune`)
// over a list or grid of its settings, as resumable stages (stages.hpp) that the ranks of an
// mpirun job share, each run going to whichever rank is free; alone, one after another.
//
// The sweep file (YAML; configs/sweep/*.yaml, docs/scale-out.md#sweeps):
//
//   command: finetune              # train | fit-reward | finetune
//   base:                          # the settings every run starts from:
//     policy: models/base/policy.h5    # the command's flags, without "--" (below)
//     reward-model: runs/rm/reward_model.h5
//     set:                         # its --set key=value overrides: a mapping (dotted keys or nested
//       total_env_steps: 400000    # mappings, flattened to dotted keys) or a list of "key=value"
//       algorithm.params.threads: 1
//   grid:                          # every combination of these values (the last key varies fastest)
//     lambda: [0, 1, 2, 5]
//     set: {seed: [1, 2]}
//   runs:                          # listed runs, each crossed with the grid (default: one, the base)
//     - {name: crossing, reward-model: runs/rm-crossing/reward_model.h5}
//
// Flags by command (the command's own flags; not --out, --resume, --json: the sweep gives each run
// its folder and resumes it itself):
//   train:      config (required)
//   finetune:   config (default configs/finetune.yaml), policy, reward-model, lambda
//   fit-reward: episodes, labels, model (required), level, noise, seed
// A run is the base, then its `runs` entry, then its grid point, later values replacing earlier
// ones; a key may be varied by `runs` or by `grid`, not both. A run's name (its folder
// DIR/runs/<name>) is the entry's `name`, else its varied keys and values ("lambda2_seed1"; a
// `set` key by its last part), followed by the grid's; names must differ.
//
// Everything is checked before anything is written: the file's keys and values (unknown ones,
// wrong types, empty lists are ConfigError naming the file, the key and the value), and each run's
// config file and overrides; a run's own config is checked by its stage when it runs (an error
// there fails that run only).
//
// DIR holds sweep.yaml (the file as run), runs/<name>/ (each run's folder, as the command writes
// it), stages/<name>.json (the records), and on rank 0, when every run is done: summary.json,
// summary.csv and summary.md, one row per run: its name, status (ran, skipped: finished earlier,
// failed), rank, seconds, the varied settings, and its headline figures (train and finetune:
// env_steps, env_steps_per_s, success_<greedy|sampled>, return_..., <criterion>_..., and the
// starting policy's as base_...; fit-reward: heldout_accuracy, heldout_nll, train_nll,
// validation_nll, epochs, best_epoch, train_seconds). A run's key covers its command line (without
// --out) and its config file's content: a finished run with the same key is skipped on the next
// start, a changed one runs again from scratch, an interrupted train or finetune run continues
// from its newest checkpoint and an interrupted fit-reward run starts over.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/registry.hpp"

namespace prefmarl {

// The commands a sweep runs.
const std::vector<std::string>& SweepCommands();

struct SweepOptions {
  YAML::Node spec;               // the sweep file, overrides applied
  std::string source = "sweep";  // names the file in messages
  std::string out_dir;           // DIR; every rank must see the same folder
  // The ranks that share the runs (not owned; null = this process alone). Each run is one
  // process on one rank (not data-parallel); rank 0 writes the summary.
  Communicator* communicator = nullptr;
  // Where every run's components come from (not owned; null = LoadedRegistry(), the built-in
  // components and every plugin found).
  Registry* registry = nullptr;
};

struct SweepRun {
  std::string name;
  std::string folder;        // DIR/runs/<name>
  std::string command_line;  // the equivalent `prefmarl <command> ...` (with --out)
  nlohmann::ordered_json settings = nlohmann::ordered_json::object();  // varied key -> value
  // After the sweep (rank 0):
  std::string status;  // "ran", "skipped" (finished earlier), "failed"
  int rank = -1;       // the rank that ran it (-1: skipped)
  double seconds = 0.0;
  std::string error;   // failed: what its stage threw
  nlohmann::ordered_json figures = nlohmann::ordered_json::object();
};

struct SweepSummary {
  std::string command;
  std::vector<SweepRun> runs;  // in the file's order (on a rank > 0, the plan without results)
  int ran = 0, skipped = 0, failed = 0;
  double seconds = 0.0;
  std::string summary_path;  // DIR/summary.md (rank 0)
  nlohmann::ordered_json ToJson() const;  // what summary.json holds
};

// The runs of a sweep file, checked (as above), without running or writing anything.
SweepSummary PlanSweep(const YAML::Node& spec, const std::string& source, const std::string& out_dir,
                       Registry* registry = nullptr);

// Plans, then runs every run that is not finished and (rank 0) writes the summary. A run that
// fails is recorded as failed and the others go on; the caller decides what that means (the CLI
// exits with 1). Throws ConfigError for a bad sweep file before anything is written.
SweepSummary RunSweep(const SweepOptions& options);

}  // namespace prefmarl

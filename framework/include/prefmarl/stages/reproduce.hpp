// The paper's pipeline as resumable stages: what `prefmarl reproduce` and bench_finetune run.
//
//   base         the committed base policy (`base_policy`), or a new one (`base_training`)
//   dataset      `dataset.episodes` episodes of the base policy (sampled actions, as the paper),
//                labelled by every criterion
//   finetune_dataset  (with `finetune_dataset.episodes` > 0) the same for the fine-tuning models
//   reward/...   one reward model per criterion x model x level (Table II) and, for the first
//                model at agent level, per noise level (Table V)
//   reference    the base policy trained on for the fine-tuning budget without a learned reward
//                (the control: what extra training alone does, and base-training steps/s measured
//                beside fine-tuning's)
//   finetune/... per criterion x seed: the base policy fine-tuned with that criterion's agent-level
//                reward model of the first model at `finetune.lambda` (Table III)
//   sweep/...    per sweep criterion x lambda x seed (Fig. 5)
//   correlation  evaluation episodes of the base policy; per criterion, Pearson's r between the
//                original return and the learned reward (Table IV)
//   report       DIR/report.md (every table and figure beside the paper's numbers, the wall time of
//                each stage), DIR/results.json, DIR/figures/*.svg; made anew every time
//
// Under mpirun (ReproduceOptions::communicator) the independent stages go to free ranks (stages.hpp).
// Each stage writes its own folder under DIR and a record DIR/stages/<stage>.json: a key (a hash of
// its settings and of the keys of the stages it reads) and whether it finished. A finished stage
// with the same key is skipped; one with another key (a setting of it, or of a stage it reads,
// changed) runs again from scratch; an interrupted one continues: training runs from their newest
// checkpoint, the other stages (minutes at most) start over.
//
// Config (configs/reproduce/paper.yaml; every key has a default, see ReproduceSpecs()):
//   base_policy: FILE.h5        base_training: {config: FILE, set: [key=value, ...]}  (optional)
//   criteria: [names]           environment: {name, params}  (collection and evaluation episodes;
//                               default: the only registered environment, a batch of 250 games
//                               on 2 threads unless params name another EnvironmentBatch)
//   dataset: {episodes, seed}
//   finetune_dataset: {episodes, seed}  (optional, with reward.finetune_training: the fine-tuning
//                               models train on a dataset of their own, e.g. larger than the tables')
//   reward: {models: [names], levels: [agent, team], noise_percent: [0, 1, 5, 10],
//            training: {fit-reward's training options}, params: {model: {its parameters}},
//            finetune_training: {options over training}}  (optional: the models fine-tuning
//            uses are then trained apart, one more per criterion, e.g. for more epochs)
//   finetune: {config: FILE, set: [key=value], lambda, criterion_lambdas: [criterion=lambda], seeds: [..]}
//   sweep: {criteria: [names], lambdas: [..], seeds: [..], set: [key=value]}
//   evaluation: {episodes, seed}           correlation: {episodes, seed, greedy}
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/stages/stages.hpp"

namespace prefmarl {

struct ReproduceOptions {
  YAML::Node config;              // overrides applied
  std::string source = "config";  // names the config in messages
  std::string out_dir;
  // The ranks that share the stages (not owned; null = this process alone). Independent stages
  // (the reward models; the reference, fine-tuning and sweep runs) go to whichever rank is free
  // (StageRunner::RunIndependent), each run on one rank as one process; the others run on rank 0.
  // Rank 0 writes the report. DIR must be one folder every rank sees.
  Communicator* communicator = nullptr;
  // Where every component comes from, every stage's (not owned; null = LoadedRegistry(), the
  // built-in components and every plugin found).
  Registry* registry = nullptr;
};

struct ReproduceSummary {
  std::vector<StageTiming> stages;  // on a rank > 0, only the stages it ran or found finished
  std::string report_path;
  double seconds = 0.0;
};

// Checks the whole config (every section, component and file it names) before any stage runs,
// then runs the stages that are not finished and writes the report.
ReproduceSummary RunReproduction(const ReproduceOptions& options);

}  // namespace prefmarl

// bench_finetune: fine-tuning the committed base policy with learned rewards, per criterion
// (paper Tables III and IV, Fig. 5): the pipeline of `prefmarl reproduce` with only the reward
// models fine-tuning needs (the first architecture at agent level, no noise study).
//
//   bench_finetune [--quick] [--out DIR] [--config FILE] [--set key=value ...]
//
// Default config: configs/reproduce/paper.yaml (--quick: configs/reproduce/quick.yaml). Stages
// already finished in DIR are skipped, so an interrupted run continues. Writes DIR/report.md and
// DIR/results.json and prints the report.
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/stages/reproduce.hpp"

int main(int argc, char** argv) {
  using namespace prefmarl;
  std::string config_path, out = "bench_finetune";
  bool quick = false;
  std::vector<std::string> overrides;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--quick") {
      quick = true;
    } else if (arg == "--out" && has_value) {
      out = argv[++i];
    } else if (arg == "--config" && has_value) {
      config_path = argv[++i];
    } else if (arg == "--set" && has_value) {
      overrides.push_back(argv[++i]);
    } else {
      std::cerr << "usage: bench_finetune [--quick] [--out DIR] [--config FILE] [--set key=value ...]\n";
      return 64;
    }
  }
  if (config_path.empty()) config_path = quick ? "configs/reproduce/quick.yaml" : "configs/reproduce/paper.yaml";
  try {
    ReproduceOptions options;
    options.config = LoadYamlFile(config_path);
    // Only what fine-tuning reads; bench_feedback_levels covers the reward-model study.
    const YAML::Node models = options.config["reward"]["models"];
    const std::string first = models.IsSequence() && models.size() > 0 ? models[0].as<std::string>() : "gnn_gru";
    ApplyOverrides(options.config, {"reward.models=[" + first + "]", "reward.levels=[agent]", "reward.noise_percent=[0]"});
    ApplyOverrides(options.config, overrides);
    options.source = config_path;
    options.out_dir = out;
    const ReproduceSummary summary = RunReproduction(options);
    std::ifstream report(summary.report_path);
    std::cout << report.rdbuf();
    return 0;
  } catch (const Error& e) {
    std::cerr << "bench_finetune: error: " << e.what() << "\n";
    return 1;
  }
}

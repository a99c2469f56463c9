// IPPO training throughput with the paper's Table I configuration (250 games, 250K-sample
// batches, 6.25K minibatches) and 4 update epochs: env steps per second end to end, the split of
// the time between stepping the games, network inference during rollouts and the PPO update, and
// the update's achieved FLOP/s beside the FLOP/s of Eigen's general matrix product for the same
// shapes measured in the same run (the NN core's own product kernels alone: bench_nn).
//
//   bench_ippo_train [--iterations N] [--threads T] [--init-from POLICY.h5] [--json]
// Prints one line per iteration and a summary with medians; --json for a machine-readable one.
// Fresh networks lose pursuers early, so their batches hold fewer agent samples than a trained
// policy's; --init-from models/base/policy.h5 measures the regime of most of a training run.
#include <Eigen/Core>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/core/plugin_loader.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Matrix-product FLOPs of one training sample through an MLP with these layer sizes
// (multiply-adds count 2): the forward product and the weight gradient of every layer, and the
// input gradient of every layer but the first (observations need none).
double MlpTrainFlops(const std::vector<int>& sizes) {
  double flops = 0.0;
  for (std::size_t i = 0; i + 1 < sizes.size(); ++i) flops += (i == 0 ? 2.0 : 3.0) * 2.0 * sizes[i] * sizes[i + 1];
  return flops;
}

// FLOP/s of Eigen's matrix product for the forward and backward products of one layer,
// rows x in times in x out (and the two backward products), repeated for about `seconds`.
double EigenProductFlops(int rows, const std::vector<int>& sizes, double seconds) {
  using M = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<M> x, w, y, gy, gx, gw;
  for (std::size_t i = 0; i + 1 < sizes.size(); ++i) {
    x.push_back(M::Random(rows, sizes[i]));
    w.push_back(M::Random(sizes[i + 1], sizes[i]));
    y.push_back(M::Zero(rows, sizes[i + 1]));
    gy.push_back(M::Random(rows, sizes[i + 1]));
    gx.push_back(M::Zero(rows, sizes[i]));
    gw.push_back(M::Zero(sizes[i + 1], sizes[i]));
  }
  double flops = 0.0;
  const auto start = Clock::now();
  double elapsed = 0.0;
  while (elapsed < seconds) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      y[i].noalias() = x[i] * w[i].transpose();
      gx[i].noalias() = gy[i] * w[i];
      gw[i].noalias() = gy[i].transpose() * x[i];
      flops += 3.0 * 2.0 * rows * sizes[i] * sizes[i + 1];
    }
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  }
  return flops / elapsed;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string c; std::getline(s, c, ',');) cells.push_back(c);
  return cells;
}

}  // namespace

int main(int argc, char** argv) {
  int iterations = 6;
  int threads = 2;
  bool json = false;
  std::string init_from;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--init-from") && i + 1 < argc) init_from = argv[++i];
    else if (!std::strcmp(argv[i], "--json")) json = true;
    else {
      std::fprintf(stderr, "usage: bench_ippo_train [--iterations N] [--threads T] [--init-from POLICY.h5] [--json]\n");
      return 2;
    }
  }
  using namespace prefmarl;
  try {
    Registry& registry = LoadedRegistry();
    auto env = CreateEnvironment(registry, "usv_pursuit", YAML::Node(), {250, threads});
    YAML::Node algo_params;
    algo_params["threads"] = threads;
    algo_params["epochs"] = 4;
    algo_params["init_from"] = init_from;
    auto algorithm = registry.Create<Algorithm>("ippo", algo_params);
    const std::string run_dir =
        (std::filesystem::temp_directory_path() / ("bench_ippo_" + std::to_string(::getpid()))).string();
    std::filesystem::create_directories(run_dir + "/checkpoints");

    TrainOptions options;
    options.total_env_steps = static_cast<int64_t>(iterations) * 50000;
    options.run_dir = run_dir;
    options.seed = 1;
    const TrainSummary summary = algorithm->Train(*env, options);

    std::ifstream in(run_dir + "/metrics.csv");
    std::string line;
    std::getline(in, line);
    const auto header = Split(line);
    auto col = [&](const char* name) {
      return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
    };
    std::vector<double> rate, step_s, inference_s, update_s, samples;
    int row = 0;
    while (std::getline(in, line)) {
      const auto c = Split(line);
      if (row++ == 0) continue;  // the first iteration warms up buffers
      rate.push_back(std::stod(c[col("steps_per_s")]));
      step_s.push_back(std::stod(c[col("step_s")]));
      inference_s.push_back(std::stod(c[col("inference_s")]));
      update_s.push_back(std::stod(c[col("update_s")]));
      samples.push_back(std::stod(c[col("samples")]));
    }
    std::filesystem::remove_all(run_dir);

    const std::vector<int> actor{54, 64, 64, 3}, critic{54, 64, 64, 1};
    // Over the whole minibatches of 4 epochs.
    const double update_flops =
        std::floor(Median(samples) / 6250.0) * 6250.0 * 4 * (MlpTrainFlops(actor) + MlpTrainFlops(critic));
    const double achieved = update_flops / Median(update_s);
    const double eigen = EigenProductFlops(6250, actor, 1.0) * 0.5 + EigenProductFlops(6250, critic, 1.0) * 0.5;
    const double total = Median(step_s) + Median(inference_s) + Median(update_s);
    if (json) {
      std::printf("{\"env_steps_per_s\": %.0f, \"step_s\": %.4f, \"inference_s\": %.4f, \"update_s\": %.4f, "
                  "\"update_gflops\": %.2f, \"eigen_gflops\": %.2f, \"threads\": %d}\n",
                  Median(rate), Median(step_s), Median(inference_s), Median(update_s), achieved / 1e9,
                  eigen / 1e9, threads);
    } else {
      std::printf("IPPO training, 250 games, 50,000 env steps (~%.0f agent samples) per iteration, 4 epochs, "
                  "%d threads, median of %zu iterations:\n", Median(samples), threads, rate.size());
      std::printf("  end to end       %8.0f env-steps/s\n", Median(rate));
      std::printf("  stepping games   %8.3f s per iteration (%4.1f %%)\n", Median(step_s), 100 * Median(step_s) / total);
      std::printf("  inference        %8.3f s per iteration (%4.1f %%)\n", Median(inference_s),
                  100 * Median(inference_s) / total);
      std::printf("  update           %8.3f s per iteration (%4.1f %%)\n", Median(update_s),
                  100 * Median(update_s) / total);
      std::printf("  update FLOP/s    %8.2f GFLOP/s\n", achieved / 1e9);
      std::printf("  Eigen products   %8.2f GFLOP/s, the same shapes alone, 1 thread (Eigen has no threads here)\n",
                  eigen / 1e9);
      std::printf("  (%.0f env steps in %.1f s including the warm-up iteration)\n",
                  static_cast<double>(summary.env_steps), summary.seconds);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_ippo_train: %s\n", e.what());
    return 1;
  }
  return 0;
}

// Template part of actor_critic.hpp.
#pragma once

#include <cmath>

namespace prefmarl::ippo {

template <typename RngOfRow>
void ChooseActions(const nn::MatrixMap& logits, std::span<const uint8_t> alive, bool greedy, int rows_per_stream,
                   RngOfRow&& rng_of_row, std::span<int32_t> actions, std::span<float> log_probs) {
  const int rows = static_cast<int>(logits.rows());
  const int num_actions = static_cast<int>(logits.cols());
  const int streams = (rows + rows_per_stream - 1) / rows_per_stream;
  auto choose = [&](int r) {
    if (!alive[r]) {
      actions[r] = -1;
      if (!log_probs.empty()) log_probs[r] = 0.0f;
      return;
    }
    const float* row = logits.data() + static_cast<std::size_t>(r) * num_actions;
    float top = row[0];
    int best = 0;
    for (int a = 1; a < num_actions; ++a) {
      if (row[a] > top) {
        top = row[a];
        best = a;
      }
    }
    double total = 0.0;
    for (int a = 0; a < num_actions; ++a) total += std::exp(static_cast<double>(row[a] - top));
    int chosen = best;
    if (!greedy) {
      const double u = rng_of_row(r).Uniform() * total;
      double cumulative = 0.0;
      chosen = num_actions - 1;
      for (int a = 0; a < num_actions; ++a) {
        cumulative += std::exp(static_cast<double>(row[a] - top));
        if (u < cumulative) {
          chosen = a;
          break;
        }
      }
    }
    actions[r] = chosen;
    if (!log_probs.empty()) log_probs[r] = static_cast<float>(row[chosen] - top - std::log(total));
  };
  // Whole streams per thread, each in row order: the draws do not depend on the split.
  nn::ParallelFor(streams, 40.0 * rows_per_stream * num_actions, [&](int64_t begin, int64_t end) {
    const int last = static_cast<int>(std::min<int64_t>(rows, end * rows_per_stream));
    for (int r = static_cast<int>(begin) * rows_per_stream; r < last; ++r) choose(r);
  });
}

}  // namespace prefmarl::ippo

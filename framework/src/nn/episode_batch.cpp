#include "prefmarl/nn/episode_batch.hpp"

#include <algorithm>
#include <bit>

#include "kernels.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl::nn {

using internal::ConstMap;
using internal::ParallelRows;
using internal::ShapeError;
using internal::ShapeText;
using internal::ValueOf;

void EpisodeBatch::Begin(int agents) {
  if (agents < 1) throw Error("nn::EpisodeBatch: agents must be >= 1, got " + std::to_string(agents));
  agents_ = agents;
  steps_ = 0;
  episodes_.clear();
}

void EpisodeBatch::Add(int length, std::span<const int8_t> actions) {
  if (length < 1 || actions.size() != static_cast<std::size_t>(length) * agents_) {
    throw Error("nn::EpisodeBatch: episode " + std::to_string(episodes_.size()) + " of length " +
                std::to_string(length) + " has " + std::to_string(actions.size()) + " actions, expected length x " +
                std::to_string(agents_) + " agents with length >= 1");
  }
  episodes_.push_back({length, actions});
  steps_ = std::max(steps_, length);
}

void EpisodeBatch::Finish() {
  if (episodes_.empty()) throw Error("nn::EpisodeBatch: no episodes");
  const int B = Episodes(), R = Sequences();
  state_offset_.resize(static_cast<std::size_t>(B) + 1);
  state_offset_[0] = 0;
  for (int b = 0; b < B; ++b) state_offset_[b + 1] = state_offset_[b] + episodes_[b].length + 1;
  const std::size_t rows = static_cast<std::size_t>(Rows());
  mask_.assign(rows, 0.0f);
  state_index_.assign(rows, -1);
  last_row_.resize(static_cast<std::size_t>(R));
  for (int s = 0; s < R; ++s) last_row_[s] = Row(steps_ - 1, 0, 0) + s;
  for (int b = 0; b < B; ++b) {
    const Episode& e = episodes_[b];
    for (int t = 0; t < e.length; ++t) {
      for (int i = 0; i < agents_; ++i) {
        if (e.actions[static_cast<std::size_t>(t) * agents_ + i] < 0) continue;
        const int row = Row(t, b, i);
        mask_[row] = 1.0f;
        state_index_[row] = StateRow(b, t) * agents_ + i;
        last_row_[b * agents_ + i] = row;  // steps ascend: the last write is the last valid step
      }
    }
  }
}

Var PackStates(Var states, const EpisodeBatch& layout, int shift) {
  if (shift != 0 && shift != 1) ShapeError("PackStates", "shift must be 0 or 1, got " + std::to_string(shift));
  const int expected = layout.States() * layout.Agents();
  if (states.rows() != expected) {
    ShapeError("PackStates", "states " + ShapeText(states) + " must have States() x agents = " +
                                 std::to_string(expected) + " rows");
  }
  return internal::GatherRowsOrZero(states, layout.StateIndex(), shift * layout.Agents());
}

Var LastRows(Var sequence, const EpisodeBatch& layout) {
  if (sequence.rows() != layout.Rows()) {
    ShapeError("LastRows", "sequence " + ShapeText(sequence) + " must have the layout's " +
                               std::to_string(layout.Rows()) + " rows");
  }
  return GatherRows(sequence, layout.LastRowIndex());
}

namespace {

// The node keeps, per output entry, the packed row its maximum came from (-1: a sequence with no
// valid row), as the bits of an int32 in its aux buffer.
void MaxOverStepsBackward(Tape& t, int32_t id) {
  Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  const ConstMatrixMap g = ConstMap(t.GradOf(id));
  MatrixMap dx = t.GradZeroed(x);
  const float* argmax = n.aux.data();
  for (int64_t s = 0; s < g.rows(); ++s) {
    for (int64_t c = 0; c < g.cols(); ++c) {
      const int32_t row = std::bit_cast<int32_t>(argmax[s * g.cols() + c]);
      if (row >= 0) dx(row, c) += g(s, c);
    }
  }
}

}  // namespace

Var MaxOverSteps(Var sequence, const EpisodeBatch& layout) {
  if (sequence.rows() != layout.Rows()) {
    ShapeError("MaxOverSteps", "sequence " + ShapeText(sequence) + " must have the layout's " +
                                   std::to_string(layout.Rows()) + " rows");
  }
  Tape& t = *sequence.tape;
  const int64_t sequences = layout.Sequences(), cols = sequence.cols();
  const Var out = t.NewNode(static_cast<int>(sequences), static_cast<int>(cols), &MaxOverStepsBackward, {sequence});
  float* argmax = t.Aux(out, static_cast<std::size_t>(sequences * cols));
  MatrixMap y = t.Value(out);
  const ConstMatrixMap x = ValueOf(t, sequence.id);
  const std::span<const int32_t> state_index = layout.StateIndex();  // -1 on invalid rows
  ParallelRows(sequences, static_cast<double>(layout.Steps() * cols), [&](int64_t begin, int64_t end) {
    for (int64_t s = begin; s < end; ++s) {
      float* arg = argmax + s * cols;
      std::fill_n(arg, cols, std::bit_cast<float>(int32_t{-1}));
      y.row(s).setZero();
      bool seen = false;
      for (int64_t step = 0; step < layout.Steps(); ++step) {
        const int64_t row = step * sequences + s;
        if (state_index[static_cast<std::size_t>(row)] < 0) continue;
        for (int64_t c = 0; c < cols; ++c) {
          if (!seen || x(row, c) > y(s, c)) {
            y(s, c) = x(row, c);
            arg[c] = std::bit_cast<float>(static_cast<int32_t>(row));
          }
        }
        seen = true;
      }
    }
  });
  return out;
}

}  // namespace prefmarl::nn

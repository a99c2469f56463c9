// Batches of variable-length multi-agent episodes for sequence models (the reward models): the
// time-major layout the recurrent cells read (nn/recurrent.hpp), its mask, and the operations that
// move rows between an episode-ordered concatenation and that layout.
//
// A batch holds B episodes of P agents each; episode b has length(b) steps and length(b) + 1
// states (the state before each step and the one after the last). Packed, step t of agent i of
// episode b is row (t, b, i) = t * B * P + b * P + i, for t < T, the longest episode's length:
// the recurrent cells' row t * batch + sequence with one sequence per (episode, agent). A row is
// valid (mask 1) where t < length(b) and the agent acted on step t; elsewhere the mask is 0 and a
// cell keeps the agent's state, so the last packed step holds every sequence's final state.
//
//   nn::EpisodeBatch layout;   // keep it: its buffers only grow, so a warmed-up pass allocates nothing
//   layout.Begin(P);
//   for (const auto* e : episodes) layout.Add(e->length, e->action);
//   layout.Finish();
//   const nn::Var x = nn::PackStates(per_state_rows, layout, 0);  // Rows() x C
//   const nn::Var h = gru.Sequence(tape, x, h0, layout.Mask(tape), layout.Steps());
//   const nn::Var final_states = nn::LastRows(h, layout);         // Sequences() x H
//   const nn::Var extremes = nn::MaxOverSteps(x, layout);         // Sequences() x C
//
// The layout refers to the action arrays given to Add() and the operations to the layout's own
// index arrays: both must stay alive and unchanged until the tape's Backward() has run.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {

class EpisodeBatch {
 public:
  // Starts a new layout of episodes with `agents` (>= 1) sequences each.
  void Begin(int agents);
  // Appends an episode of `length` (>= 1) steps. `actions` is [length][agents]: the action each
  // agent took on each step, negative where it did not act (not alive, not yet started). Throws
  // prefmarl::Error when its size is not length x agents.
  void Add(int length, std::span<const int8_t> actions);
  // Lays the episodes out (at least one). Only after it do the accessors below hold.
  void Finish();

  int Episodes() const { return static_cast<int>(episodes_.size()); }  // B
  int Agents() const { return agents_; }                                // P
  int Steps() const { return steps_; }                                  // T, the longest length
  int Sequences() const { return Episodes() * agents_; }                // B * P
  int Rows() const { return steps_ * Sequences(); }                     // T * B * P
  int Length(int episode) const { return episodes_[static_cast<std::size_t>(episode)].length; }
  // Row (t, b, i) of the packed layout.
  int Row(int step, int episode, int agent) const { return step * Sequences() + episode * agents_ + agent; }

  // Rows() x 1: 1 on valid rows, 0 elsewhere.
  std::span<const float> MaskValues() const { return mask_; }
  // The same as a constant of `tape` (the recurrent cells' mask).
  Var Mask(Tape& tape) const { return tape.Constant(mask_.data(), Rows(), 1); }

  // Per-step graph offsets: the states of episode b are rows StateRow(b, 0) .. StateRow(b, length)
  // of the concatenation of every episode's states in batch order; States() rows in all.
  int StateRow(int episode, int state) const { return state_offset_[static_cast<std::size_t>(episode)] + state; }
  int States() const { return state_offset_.back(); }

  // Sequences() entries: the packed row of each sequence's last valid step, or of step T - 1 for a
  // sequence with none (where a cell still holds its initial state).
  std::span<const int32_t> LastRowIndex() const { return last_row_; }
  // Rows() entries: for a valid row (t, b, i), the row StateRow(b, t) * P + i of agent i at the
  // state before step t in a per-state, per-agent concatenation; -1 for the other rows.
  std::span<const int32_t> StateIndex() const { return state_index_; }

  // Calls fn(row, episode, step, agent, action) for every valid row, split over the NN core's
  // threads by steps (ParallelFor; cost_per_row in flops): for writing per-row inputs into a
  // Rows()-row buffer, each row from one call.
  template <typename Fn>
  void ForEachValidRow(double cost_per_row, const Fn& fn) const {
    ParallelFor(steps_, cost_per_row * Sequences(), [&](int64_t begin, int64_t end) {
      for (int t = static_cast<int>(begin); t < static_cast<int>(end); ++t) {
        for (int b = 0; b < Episodes(); ++b) {
          const Episode& e = episodes_[static_cast<std::size_t>(b)];
          if (t >= e.length) continue;
          for (int i = 0; i < agents_; ++i) {
            const int action = e.actions[static_cast<std::size_t>(t) * agents_ + i];
            if (action >= 0) fn(Row(t, b, i), b, t, i, action);
          }
        }
      }
    });
  }

 private:
  struct Episode {
    int length = 0;
    std::span<const int8_t> actions;
  };
  int agents_ = 0, steps_ = 0;
  std::vector<Episode> episodes_;
  std::vector<float> mask_;
  std::vector<int32_t> state_offset_, last_row_, state_index_;
};

// Packs per-state rows into the time-major layout: `states` is (layout.States() * P) x C with
// agent i at state s of the concatenation in row s * P + i; the result is layout.Rows() x C with
// valid row (t, b, i) holding agent i at state t + shift of episode b (shift 0: the state before
// step t, 1: the state after it) and zero rows elsewhere. The gradient flows back to `states`.
Var PackStates(Var states, const EpisodeBatch& layout, int shift);

// Each sequence's row at its last valid step (layout.LastRowIndex()) of a packed Rows() x C
// sequence: Sequences() x C, row b * P + i for agent i of episode b.
Var LastRows(Var sequence, const EpisodeBatch& layout);

// Each sequence's elementwise maximum over its valid rows of a packed Rows() x C sequence:
// Sequences() x C (zero rows for a sequence with none), for a readout of what was most extreme
// over an episode. The gradient flows to the first row holding each maximum.
Var MaxOverSteps(Var sequence, const EpisodeBatch& layout);

}  // namespace prefmarl::nn

// Fused GRU and LSTM operations with back-propagation through time over masked sequences.
//
// Conventions follow PyTorch's nn.GRU / nn.LSTM so that weights move between the two:
//   GRU, gates (r, z, n) stacked in that order in w_ih (3H x I), w_hh (3H x H), b_ih, b_hh (1 x 3H):
//     r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//     z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//     n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//     h' = (1 - z) * n + z * h
//   LSTM, gates (i, f, g, o) in w_ih (4H x I), w_hh (4H x H), b_ih, b_hh (1 x 4H):
//     c' = f * c + i * g,  h' = o * tanh(c')
//
// Sequences are time-major: row t * B + b is sequence b at step t, for `steps` steps of B rows.
// `mask` (steps*B x 1, values 0 or 1; an invalid Var means all ones) marks the steps that happen:
// where it is 0 the state passes through unchanged and the step carries no gradient, so sequences
// of different lengths (episodes that end at different steps, agents that die) share one batch.
// One fused node runs the whole sequence: the input projection is one matrix product over all
// steps, the recurrence runs per row range on its own thread.
#pragma once

#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {

// Hidden state of every step (steps*B x H); h0 is B x H.
Var GruSequence(Var x, Var h0, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Var mask, int steps);
// One GRU step: B x H.
inline Var GruCell(Var x, Var h, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Var mask = {}) {
  return GruSequence(x, h, w_ih, w_hh, b_ih, b_hh, mask, 1);
}

// LSTM state [h | c] (B x 2H, hidden state then cell state) of every step: steps*B x 2H; state0
// is B x 2H.
Var LstmSequence(Var x, Var state0, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Var mask, int steps);
inline Var LstmCell(Var x, Var state, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Var mask = {}) {
  return LstmSequence(x, state, w_ih, w_hh, b_ih, b_hh, mask, 1);
}

}  // namespace prefmarl::nn

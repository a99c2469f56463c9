// Differentiable operations on tape variables (see nn/tape.hpp). Shapes are rows x cols with
// rows = samples; a shape mismatch throws prefmarl::Error naming the operation and both shapes.
// Index arguments (std::span) are the caller's memory and must stay alive and unchanged until
// Backward() has run.
#pragma once

#include <initializer_list>
#include <span>
#include <string>

#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {

// x (n x in) * w^T + b, with w (out x in) as in PyTorch's nn.Linear and b (1 x out); b may be an
// invalid Var (no bias).
Var Affine(Var x, Var w, Var b);

enum class Activation { kTanh, kRelu };
const char* ToString(Activation activation);  // "tanh", "relu"
Activation ActivationFromString(const std::string& text);  // throws ConfigError naming the valid ones

// activation(Affine(x, w, b)) as one operation: the same values and gradients as the two, in one
// pass over the rows while they are in cache (the hidden layers of an MLP).
Var AffineActivation(Var x, Var w, Var b, Activation activation);

// Elementwise activations.
Var Tanh(Var x);
Var Relu(Var x);
Var Sigmoid(Var x);
Var Exp(Var x);

// Elementwise arithmetic on equal shapes, and scaling by a constant.
Var Add(Var a, Var b);
Var Sub(Var a, Var b);
Var Mul(Var a, Var b);
Var Scale(Var x, float factor);
// Broadcast multiply: each row of x (n x c) times the matching entry of column (n x 1), e.g. a
// per-row mask or weight; the gradient reaches both.
Var MulColumn(Var x, Var column);
inline Var operator+(Var a, Var b) { return Add(a, b); }
inline Var operator-(Var a, Var b) { return Sub(a, b); }
inline Var operator*(Var a, Var b) { return Mul(a, b); }
inline Var operator*(float s, Var x) { return Scale(x, s); }
inline Var operator-(Var x) { return Scale(x, -1.0f); }

// Columns side by side (equal row counts; up to kMaxNodeInputs parts), and a column range.
Var ConcatCols(std::initializer_list<Var> parts);
Var SliceCols(Var x, int begin, int count);
// A range of rows (e.g. one time step of a time-major sequence).
Var SliceRows(Var x, int begin, int count);

// Message passing. GatherRows: out[i] = x[index[i]]. ScatterAddRows: out (num_rows x cols) with
// out[index[i]] += x[i]. ScatterMeanRows: the same divided by how many rows went to each target
// (rows that receive nothing stay zero). Indices must lie in range (checked).
Var GatherRows(Var x, std::span<const int32_t> index);
Var ScatterAddRows(Var x, std::span<const int32_t> index, int num_rows);
Var ScatterMeanRows(Var x, std::span<const int32_t> index, int num_rows);
// The first layer of a message function in one pass: out[k] = tanh(a[index_a[k]] + b[index_b[k]]
// + c[k]), e.g. the receiver's and the sender's node terms and the edge's own. Bitwise the value
// and gradients of Tanh(GatherRows(a, index_a) + GatherRows(b, index_b) + c), without its four
// intermediate matrices (per edge: most of a graph layer's memory traffic).
Var TanhOfGatheredSum(Var a, std::span<const int32_t> index_a, Var b, std::span<const int32_t> index_b, Var c);

// Reductions: all elements to 1 x 1, or each row to one column (n x 1).
Var Sum(Var x);
Var Mean(Var x);
Var RowSum(Var x);

// Row-wise log-softmax of logits (n x k).
Var LogSoftmax(Var logits);
// log pi(action[i] | logits row i) as n x 1; actions in [0, k).
Var CategoricalLogProb(Var logits, std::span<const int32_t> actions);
// Entropy of each row's categorical distribution, n x 1.
Var CategoricalEntropy(Var logits);

// Mean over all elements of (prediction - target)^2, 1 x 1.
Var MeanSquaredError(Var prediction, Var target);
// Bradley-Terry negative log-likelihood of preferences, 1 x 1: the mean over pairs k of
// -log sigmoid(m_k), m_k = score[good[k]] - score[poor[k]], scores n x 1. With label_smoothing
// eps in [0, 0.5) each preference counts as 1 - eps sure: -(1 - eps) log sigmoid(m) - eps log
// sigmoid(-m) = softplus(-m) + eps m, whose minimum is at the finite margin log((1 - eps) / eps).
// eps = 0 is the plain loss, bitwise.
Var BradleyTerryLoss(Var scores, std::span<const int32_t> good, std::span<const int32_t> poor,
                     float label_smoothing = 0.0f);

}  // namespace prefmarl::nn

// Modules: named parameters plus forward code on a tape. Parameter names follow PyTorch
// ("weight", "bias", "weight_ih", ...) and nest with dots ("layers.0.weight"), which is what
// nn/io.hpp writes to HDF5 and what a PyTorch state_dict can be mapped to (docs/nn.md).
//
// Initialisation is explicit (Init(rng)), so a run is reproducible from its seed: orthogonal
// weights with a gain and zero biases for feed-forward layers (as usual for PPO), PyTorch's
// uniform(-1/sqrt(H), 1/sqrt(H)) for recurrent cells.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "prefmarl/core/random.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {

class Bf16Weight;

// Fills `w` with a (semi-)orthogonal matrix times `gain` (as torch.nn.init.orthogonal_).
void OrthogonalInit(Matrix& w, float gain, Rng& rng);
// Fills `w` uniformly in [-bound, bound].
void UniformInit(Matrix& w, float bound, Rng& rng);

class Module {
 public:
  explicit Module(std::string kind) : kind_(std::move(kind)) {}
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;
  virtual ~Module();

  // What the module is ("mlp", "gru", ...) and its sizes ("54-64-64-3"): saved with the
  // parameters and checked on load.
  const std::string& Kind() const { return kind_; }
  virtual std::string ShapeText() const = 0;

  // Every parameter with its full dotted name, in a fixed order (own parameters, then children).
  std::vector<std::pair<std::string, Parameter*>> NamedParameters();
  std::vector<Parameter*> Parameters();
  int64_t NumParameters();

 protected:
  Parameter& AddParameter(const std::string& name, int rows, int cols);
  // A child's parameters appear under "name.". The child must outlive this module's use.
  void AddChild(const std::string& name, Module& child);

 private:
  std::string kind_;
  std::vector<std::unique_ptr<Parameter>> parameters_;
  std::vector<std::pair<std::string, Module*>> children_;
};

// y = x W^T + b (PyTorch nn.Linear layout: weight out x in, bias 1 x out).
class Linear : public Module {
 public:
  Linear(int in, int out);
  std::string ShapeText() const override;
  void Init(Rng& rng, float gain);
  Var Forward(Tape& tape, Var x);
  // activation(Forward(tape, x)), fused (AffineActivation).
  Var Forward(Tape& tape, Var x, Activation activation);
  int In() const { return in_; }
  int Out() const { return out_; }
  Parameter& Weight() { return *weight_; }
  Parameter& Bias() { return *bias_; }

 private:
  int in_, out_;
  Parameter* weight_;
  Parameter* bias_;
};


// Layers of sizes[0] -> sizes[1] -> ... with the activation between layers and none after the
// last ("layers.<i>.weight"). Shape text "54-64-64-3".
class Mlp : public Module {
 public:
  Mlp(std::vector<int> sizes, Activation activation);
  std::string ShapeText() const override;
  // Orthogonal init: `hidden_gain` for all but the last layer, `output_gain` for the last (PPO
  // uses sqrt(2) and 0.01 for a policy head, 1 for a value head).
  void Init(Rng& rng, float hidden_gain, float output_gain);
  Var Forward(Tape& tape, Var x);
  const std::vector<int>& Sizes() const { return sizes_; }

 private:
  std::vector<int> sizes_;
  Activation activation_;
  std::vector<std::unique_ptr<Linear>> layers_;
};

// What GRU and LSTM layers share: weight_ih (G*H x I), weight_hh (G*H x H), bias_ih and bias_hh
// (1 x G*H) for G stacked gates, as PyTorch's weight_ih_l0 etc.; PyTorch's uniform init. Shape
// text "57-64" (input-hidden).
class RecurrentLayer : public Module {
 public:
  std::string ShapeText() const override;
  void Init(Rng& rng);
  int Input() const { return input_; }
  int Hidden() const { return hidden_; }
  const Parameter& WeightIh() const { return *w_ih_; }
  const Parameter& WeightHh() const { return *w_hh_; }

 protected:
  RecurrentLayer(std::string kind, int gates, int input, int hidden);
  Parameter *w_ih_, *w_hh_, *b_ih_, *b_hh_;

 private:
  int input_, hidden_;
};

// GRU, gates r, z, n (see nn/recurrent.hpp).
class Gru : public RecurrentLayer {
 public:
  Gru(int input, int hidden) : RecurrentLayer("gru", 3, input, hidden) {}
  // After Init: a chrono initialisation (Tallec and Ollivier, 2018) of the update gate, biases
  // log(u) (b_hh's part 0), so that from the start each unit keeps its state for about 1 + u
  // steps, where the default (z near 1/2) halves it every step. u is log-uniform in
  // [1, max_steps] (Tallec and Ollivier's is uniform): the timescales spread evenly from a step to
  // max_steps, so fast units remain for short events beside the slow ones. max_steps >= 1.
  void InitMemory(Rng& rng, int max_steps);
  // x: steps*B x I time-major; h0: B x H; mask: steps*B x 1 or invalid. Returns steps*B x H.
  Var Sequence(Tape& tape, Var x, Var h0, Var mask, int steps);
  Var Step(Tape& tape, Var x, Var h, Var mask = {}) { return Sequence(tape, x, h, mask, 1); }
  // Step with both products in bfloat16 (nn/bf16.hpp), w_ih and w_hh packed from WeightIh() and
  // WeightHh(); inference tapes only.
  Var StepBf16(Tape& tape, Var x, Var h, Var mask, const Bf16Weight& w_ih, const Bf16Weight& w_hh);
};

// LSTM, gates i, f, g, o; the state is [h | c] (B x 2H).
class Lstm : public RecurrentLayer {
 public:
  Lstm(int input, int hidden) : RecurrentLayer("lstm", 4, input, hidden) {}
  Var Sequence(Tape& tape, Var x, Var state0, Var mask, int steps);
  Var Step(Tape& tape, Var x, Var state, Var mask = {}) { return Sequence(tape, x, state, mask, 1); }
};

// Per-column standardisation y = (x - mean) / std fitted to data (not trained): what reward models
// apply to their input features. Parameters "mean" and "std" (1 x columns) are saved with the
// model. A column with (near) zero spread keeps std 1, so it is only centred.
class Standardizer : public Module {
 public:
  explicit Standardizer(int columns);
  std::string ShapeText() const override { return std::to_string(columns_); }
  int Columns() const { return columns_; }
  // Fitting: Begin(), Add() every row (columns floats), then Finish().
  void Begin();
  void Add(const float* row);
  void Finish();
  // Standardises `count` rows in place.
  void Apply(float* rows, std::size_t count) const;

 private:
  int columns_;
  Parameter* mean_;
  Parameter* std_;
  std::vector<double> sum_, sum_sq_;
  double count_ = 0.0;
};

enum class Aggregation { kSum, kMean };

// One round of message passing over a graph of entities: for every edge (receiver i, sender j)
// the edge MLP ("edge.layers.<k>...") maps [h_i, h_j, e_ij] to a message, and each node's output
// is the sum or mean of the messages it receives. Shape text "node-edge-hidden...-out/sum".
class GraphLayer : public Module {
 public:
  // edge_dim may be 0 (no edge features). hidden: the edge MLP's hidden sizes.
  GraphLayer(int node_dim, int edge_dim, std::vector<int> hidden, int out, Activation activation,
             Aggregation aggregation);
  std::string ShapeText() const override;
  void Init(Rng& rng);
  // nodes: N x node_dim; edges: E x edge_dim (invalid when edge_dim is 0); receivers, senders:
  // E node indices each (caller-owned until Backward). Returns N x out.
  Var Forward(Tape& tape, Var nodes, Var edges, std::span<const int32_t> receivers,
              std::span<const int32_t> senders);
  Mlp& EdgeMlp() { return edge_mlp_; }

 private:
  int node_dim_, edge_dim_;
  Aggregation aggregation_;
  Mlp edge_mlp_;
};

}  // namespace prefmarl::nn

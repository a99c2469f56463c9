#include "prefmarl/nn/modules.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/bf16.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/recurrent.hpp"

namespace prefmarl::nn {

void OrthogonalInit(Matrix& w, float gain, Rng& rng) {
  // QR of a Gaussian matrix with the sign of R's diagonal folded in, so Q is uniformly
  // distributed; tall orientation, transposed back for wide matrices.
  const bool wide = w.rows() < w.cols();
  const Eigen::Index rows = wide ? w.cols() : w.rows(), cols = wide ? w.rows() : w.cols();
  Eigen::MatrixXd a(rows, cols);
  for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = rng.Normal();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, cols);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(cols).template triangularView<Eigen::Upper>();
  for (Eigen::Index j = 0; j < cols; ++j) {
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  }
  if (wide) {
    w = (gain * q.transpose()).cast<float>();
  } else {
    w = (gain * q).cast<float>();
  }
}

void UniformInit(Matrix& w, float bound, Rng& rng) {
  for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = static_cast<float>(rng.Uniform(-bound, bound));
}

Module::~Module() = default;

Parameter& Module::AddParameter(const std::string& name, int rows, int cols) {
  parameters_.push_back(std::make_unique<Parameter>());
  Parameter& p = *parameters_.back();
  p.name = name;
  p.Resize(rows, cols);
  return p;
}

void Module::AddChild(const std::string& name, Module& child) { children_.emplace_back(name, &child); }

std::vector<std::pair<std::string, Parameter*>> Module::NamedParameters() {
  std::vector<std::pair<std::string, Parameter*>> out;
  for (auto& p : parameters_) out.emplace_back(p->name, p.get());
  for (auto& [name, child] : children_) {
    for (auto& [sub, p] : child->NamedParameters()) out.emplace_back(name + "." + sub, p);
  }
  return out;
}

std::vector<Parameter*> Module::Parameters() {
  std::vector<Parameter*> out;
  for (auto& named : NamedParameters()) out.push_back(named.second);
  return out;
}

int64_t Module::NumParameters() {
  int64_t count = 0;
  for (Parameter* p : Parameters()) count += p->value.size();
  return count;
}

// ---- Standardizer ----

Standardizer::Standardizer(int columns) : Module("standardizer"), columns_(columns) {
  if (columns < 1) throw ConfigError("nn::Standardizer: columns must be >= 1, got " + std::to_string(columns));
  mean_ = &AddParameter("mean", 1, columns);
  std_ = &AddParameter("std", 1, columns);
  std_->value.setOnes();
}

void Standardizer::Begin() {
  sum_.assign(columns_, 0.0);
  sum_sq_.assign(columns_, 0.0);
  count_ = 0.0;
}

void Standardizer::Add(const float* row) {
  for (int c = 0; c < columns_; ++c) {
    sum_[c] += row[c];
    sum_sq_[c] += static_cast<double>(row[c]) * row[c];
  }
  count_ += 1.0;
}

void Standardizer::Finish() {
  if (count_ == 0.0) throw ConfigError("nn::Standardizer: no rows to fit");
  for (int c = 0; c < columns_; ++c) {
    const double mean = sum_[c] / count_;
    const double variance = std::max(0.0, sum_sq_[c] / count_ - mean * mean);
    const double sd = std::sqrt(variance);
    mean_->value(0, c) = static_cast<float>(mean);
    std_->value(0, c) = sd > 1e-6 ? static_cast<float>(sd) : 1.0f;
  }
}

void Standardizer::Apply(float* rows, std::size_t count) const {
  const float* mean = mean_->value.data();
  const float* sd = std_->value.data();
  for (std::size_t r = 0; r < count; ++r) {
    float* row = rows + r * columns_;
    for (int c = 0; c < columns_; ++c) row[c] = (row[c] - mean[c]) / sd[c];
  }
}

// ---- Linear ----

Linear::Linear(int in, int out) : Module("linear"), in_(in), out_(out) {
  if (in < 1 || out < 1) {
    throw ConfigError("nn::Linear: sizes must be >= 1, got " + std::to_string(in) + " -> " + std::to_string(out));
  }
  weight_ = &AddParameter("weight", out, in);
  bias_ = &AddParameter("bias", 1, out);
}

std::string Linear::ShapeText() const { return std::to_string(in_) + "-" + std::to_string(out_); }

void Linear::Init(Rng& rng, float gain) {
  OrthogonalInit(weight_->value, gain, rng);
  bias_->value.setZero();
}

Var Linear::Forward(Tape& tape, Var x) { return Affine(x, tape.Param(*weight_), tape.Param(*bias_)); }
Var Linear::Forward(Tape& tape, Var x, Activation activation) {
  return AffineActivation(x, tape.Param(*weight_), tape.Param(*bias_), activation);
}

// ---- Mlp ----

Mlp::Mlp(std::vector<int> sizes, Activation activation)
    : Module("mlp"), sizes_(std::move(sizes)), activation_(activation) {
  if (sizes_.size() < 2) throw ConfigError("nn::Mlp: needs at least an input and an output size");
  for (std::size_t i = 0; i + 1 < sizes_.size(); ++i) {
    layers_.push_back(std::make_unique<Linear>(sizes_[i], sizes_[i + 1]));
    AddChild("layers." + std::to_string(i), *layers_.back());
  }
}

std::string Mlp::ShapeText() const {
  std::string text;
  for (int s : sizes_) {
    if (!text.empty()) text += '-';
    text += std::to_string(s);
  }
  return text + "/" + ToString(activation_);
}

void Mlp::Init(Rng& rng, float hidden_gain, float output_gain) {
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    layers_[i]->Init(rng, i + 1 == layers_.size() ? output_gain : hidden_gain);
  }
}

Var Mlp::Forward(Tape& tape, Var x) {
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    x = i + 1 < layers_.size() ? layers_[i]->Forward(tape, x, activation_) : layers_[i]->Forward(tape, x);
  }
  return x;
}

// ---- recurrent ----

RecurrentLayer::RecurrentLayer(std::string kind, int gates, int input, int hidden)
    : Module(std::move(kind)), input_(input), hidden_(hidden) {
  if (input < 1 || hidden < 1) {
    throw ConfigError("nn: " + Kind() + " sizes must be >= 1, got input " + std::to_string(input) + ", hidden " +
                      std::to_string(hidden));
  }
  w_ih_ = &AddParameter("weight_ih", gates * hidden, input);
  w_hh_ = &AddParameter("weight_hh", gates * hidden, hidden);
  b_ih_ = &AddParameter("bias_ih", 1, gates * hidden);
  b_hh_ = &AddParameter("bias_hh", 1, gates * hidden);
}

std::string RecurrentLayer::ShapeText() const { return std::to_string(input_) + "-" + std::to_string(hidden_); }

void RecurrentLayer::Init(Rng& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(hidden_));
  for (Parameter* p : {w_ih_, w_hh_, b_ih_, b_hh_}) UniformInit(p->value, bound, rng);
}

void Gru::InitMemory(Rng& rng, int max_steps) {
  if (max_steps < 1) throw Error("nn::Gru::InitMemory: max_steps " + std::to_string(max_steps) + " must be >= 1");
  const int H = Hidden();
  for (int k = 0; k < H; ++k) {
    b_ih_->value(0, H + k) = static_cast<float>(rng.Uniform(0.0, std::log(static_cast<double>(max_steps))));
    b_hh_->value(0, H + k) = 0.0f;
  }
}

Var Gru::Sequence(Tape& tape, Var x, Var h0, Var mask, int steps) {
  return GruSequence(x, h0, tape.Param(*w_ih_), tape.Param(*w_hh_), tape.Param(*b_ih_), tape.Param(*b_hh_), mask,
                     steps);
}

Var Gru::StepBf16(Tape& tape, Var x, Var h, Var mask, const Bf16Weight& w_ih, const Bf16Weight& w_hh) {
  return GruSequenceBf16(x, h, w_ih, w_hh, tape.Param(*b_ih_), tape.Param(*b_hh_), mask, 1);
}

Var Lstm::Sequence(Tape& tape, Var x, Var state0, Var mask, int steps) {
  return LstmSequence(x, state0, tape.Param(*w_ih_), tape.Param(*w_hh_), tape.Param(*b_ih_), tape.Param(*b_hh_), mask,
                      steps);
}

// ---- GraphLayer ----

namespace {
std::vector<int> EdgeMlpSizes(int node_dim, int edge_dim, const std::vector<int>& hidden, int out) {
  std::vector<int> sizes{2 * node_dim + edge_dim};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(out);
  return sizes;
}
}  // namespace

GraphLayer::GraphLayer(int node_dim, int edge_dim, std::vector<int> hidden, int out, Activation activation,
                       Aggregation aggregation)
    : Module("graph_layer"),
      node_dim_(node_dim),
      edge_dim_(edge_dim),
      aggregation_(aggregation),
      edge_mlp_(EdgeMlpSizes(node_dim, edge_dim, hidden, out), activation) {
  if (node_dim < 1 || edge_dim < 0) {
    throw ConfigError("nn::GraphLayer: node_dim must be >= 1 and edge_dim >= 0, got " + std::to_string(node_dim) +
                      " and " + std::to_string(edge_dim));
  }
  AddChild("edge", edge_mlp_);
}

std::string GraphLayer::ShapeText() const {
  return std::to_string(node_dim_) + "-" + std::to_string(edge_dim_) + ":" + edge_mlp_.ShapeText() + "/" +
         (aggregation_ == Aggregation::kSum ? "sum" : "mean");
}

void GraphLayer::Init(Rng& rng) { edge_mlp_.Init(rng, std::sqrt(2.0f), 1.0f); }

Var GraphLayer::Forward(Tape& tape, Var nodes, Var edges, std::span<const int32_t> receivers,
                        std::span<const int32_t> senders) {
  if (receivers.size() != senders.size()) {
    throw Error("nn::GraphLayer: " + std::to_string(receivers.size()) + " receivers but " +
                std::to_string(senders.size()) + " senders");
  }
  const Var to = GatherRows(nodes, receivers), from = GatherRows(nodes, senders);
  const Var input = edge_dim_ > 0 ? ConcatCols({to, from, edges}) : ConcatCols({to, from});
  const Var messages = edge_mlp_.Forward(tape, input);
  return aggregation_ == Aggregation::kSum ? ScatterAddRows(messages, receivers, nodes.rows())
                                           : ScatterMeanRows(messages, receivers, nodes.rows());
}

}  // namespace prefmarl::nn

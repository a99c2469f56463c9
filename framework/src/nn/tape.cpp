#include "prefmarl/nn/tape.hpp"

#include "kernels.hpp"
#include "prefmarl/core/error.hpp"

namespace prefmarl::nn {

using internal::Grow;

void Parameter::Resize(int rows, int cols) {
  value = Matrix::Zero(rows, cols);
  grad = Matrix::Zero(rows, cols);
}

Node& Tape::Append() {
  if (size_ == static_cast<int32_t>(nodes_.size())) nodes_.emplace_back();
  Node& n = nodes_[size_++];
  n.backward = nullptr;
  n.needs_grad = false;
  n.grad_live = false;
  n.external_grad = false;
  n.num_inputs = 0;
  n.index_a = {};
  n.index_b = {};
  n.grad = nullptr;
  return n;
}

Var Tape::Constant(const float* data, int rows, int cols) {
  Node& n = Append();
  n.rows = rows;
  n.cols = cols;
  n.value = const_cast<float*>(data);  // never written: constants have no backward and no grad
  return Var{this, size_ - 1};
}

Var Tape::Input(int rows, int cols) {
  Node& n = Append();
  n.rows = rows;
  n.cols = cols;
  n.value = Grow(n.value_store, static_cast<std::size_t>(rows) * cols);
  return Var{this, size_ - 1};
}

Var Tape::Param(Parameter& p) {
  Node& n = Append();
  n.rows = static_cast<int32_t>(p.value.rows());
  n.cols = static_cast<int32_t>(p.value.cols());
  n.value = p.value.data();
  if (Recording()) {
    if (p.grad.rows() != p.value.rows() || p.grad.cols() != p.value.cols()) {
      p.grad = Matrix::Zero(p.value.rows(), p.value.cols());
    }
    n.grad = p.grad.data();
    n.needs_grad = true;
    n.grad_live = true;
    n.external_grad = true;
  }
  return Var{this, size_ - 1};
}

Var Tape::NewNode(int rows, int cols, BackwardFn backward, std::initializer_list<Var> inputs) {
  if (inputs.size() > static_cast<std::size_t>(kMaxNodeInputs)) {
    throw Error("nn::Tape: an operation has " + std::to_string(inputs.size()) + " inputs, at most " +
                std::to_string(kMaxNodeInputs) + " are supported");
  }
  bool needs_grad = false;
  std::array<int32_t, kMaxNodeInputs> ids{};
  int32_t count = 0;
  for (const Var& v : inputs) {
    const int32_t id = v.Valid() ? v.id : -1;
    ids[count++] = id;
    if (id >= 0) needs_grad = needs_grad || nodes_[id].needs_grad;
  }
  Node& n = Append();
  n.rows = rows;
  n.cols = cols;
  n.inputs = ids;
  n.num_inputs = count;
  const std::size_t size = static_cast<std::size_t>(rows) * cols;
  n.value = Grow(n.value_store, size);
  if (Recording() && needs_grad) {
    n.backward = backward;
    n.needs_grad = true;
    n.grad = Grow(n.grad_store, size);
  }
  return Var{this, size_ - 1};
}

float* Tape::Aux(Var v, std::size_t size) { return Grow(nodes_[v.id].aux, size); }

MatrixMap Tape::GradZeroed(int32_t id) {
  Node& n = nodes_[id];
  MatrixMap g(n.grad, n.rows, n.cols);
  if (!n.grad_live) {
    g.setZero();
    n.grad_live = true;
  }
  return g;
}

MatrixMap Tape::Grad(Var v) {
  const Node& n = nodes_[v.id];
  if (n.grad == nullptr) {
    throw Error("nn::Tape::Grad: node " + std::to_string(v.id) +
                " has no gradient (a constant, or an inference tape)");
  }
  return GradZeroed(v.id);
}

void Tape::Backward(Var loss) {
  if (!Recording()) throw Error("nn::Tape::Backward: this is an inference tape; it records nothing");
  Node& top = nodes_[loss.id];
  if (top.rows != 1 || top.cols != 1) {
    throw Error("nn::Tape::Backward: the loss must be 1 x 1, got " + std::to_string(top.rows) + " x " +
                std::to_string(top.cols));
  }
  if (!top.needs_grad) return;  // nothing trainable contributed
  AddGrad(loss.id, Matrix::Constant(1, 1, 1.0f));
  for (int32_t i = loss.id; i >= 0; --i) {
    Node& n = nodes_[i];
    if (n.backward != nullptr && n.grad_live) n.backward(*this, i);
  }
}

}  // namespace prefmarl::nn

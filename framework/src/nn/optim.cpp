#include "prefmarl/nn/optim.hpp"

#include <cmath>

#include "prefmarl/core/error.hpp"

namespace prefmarl::nn {

std::string AdamOptions::Validate() const {
  if (!(beta1 >= 0.0f && beta1 < 1.0f)) return "beta1 = " + std::to_string(beta1) + " must be in [0, 1)";
  if (!(beta2 >= 0.0f && beta2 < 1.0f)) return "beta2 = " + std::to_string(beta2) + " must be in [0, 1)";
  if (!(epsilon > 0.0f)) return "epsilon = " + std::to_string(epsilon) + " must be > 0";
  return "";
}

Adam::Adam(AdamOptions options) : options_(options) {
  if (const std::string error = options.Validate(); !error.empty()) throw ConfigError("Adam: " + error);
}

int Adam::AddGroup(std::span<Parameter* const> parameters, float learning_rate) {
  const int group = static_cast<int>(learning_rates_.size());
  learning_rates_.push_back(0.0f);
  SetLearningRate(group, learning_rate);
  for (Parameter* p : parameters) {
    if (p->grad.rows() != p->value.rows() || p->grad.cols() != p->value.cols()) {
      p->grad = Matrix::Zero(p->value.rows(), p->value.cols());
    }
    slots_.push_back({p, Matrix::Zero(p->value.rows(), p->value.cols()), Matrix::Zero(p->value.rows(), p->value.cols()),
                      group});
  }
  return group;
}

void Adam::SetLearningRate(int group, float learning_rate) {
  if (!(learning_rate > 0.0f)) {
    throw ConfigError("Adam: learning rate of group " + std::to_string(group) + " = " + std::to_string(learning_rate) +
                      " must be > 0");
  }
  learning_rates_.at(group) = learning_rate;
}

void Adam::Step() {
  ++steps_;
  const double t = static_cast<double>(steps_);
  const float correction1 = static_cast<float>(1.0 - std::pow(static_cast<double>(options_.beta1), t));
  const float sqrt_correction2 = static_cast<float>(std::sqrt(1.0 - std::pow(static_cast<double>(options_.beta2), t)));
  const float b1 = options_.beta1, b2 = options_.beta2, eps = options_.epsilon;
  for (Slot& s : slots_) {
    const auto g = s.parameter->grad.array();
    s.m.array() = b1 * s.m.array() + (1.0f - b1) * g;
    s.v.array() = b2 * s.v.array() + (1.0f - b2) * g.square();
    const float step = learning_rates_[s.group] / correction1;
    s.parameter->value.array() -= step * s.m.array() / (s.v.array().sqrt() / sqrt_correction2 + eps);
  }
}

void Adam::ZeroGrad() {
  for (Slot& s : slots_) s.parameter->grad.setZero();
}

namespace {

// Scales the gradients of the parameters get(item) of `range` to a joint L2 norm of at most
// max_norm; returns the norm before.
template <typename Range, typename Get>
float ClipRange(Range& range, const Get& get, float max_norm) {
  double total = 0.0;
  for (auto& item : range) total += static_cast<double>(get(item).grad.squaredNorm());
  const float norm = static_cast<float>(std::sqrt(total));
  const float scale = max_norm / (norm + 1e-6f);
  if (scale < 1.0f) {
    for (auto& item : range) get(item).grad *= scale;
  }
  return norm;
}

}  // namespace

float ClipGradNorm(std::span<Parameter* const> parameters, float max_norm) {
  return ClipRange(parameters, [](Parameter* p) -> Parameter& { return *p; }, max_norm);
}

float Adam::ClipGradNorm(float max_norm) {
  return ClipRange(slots_, [](Slot& s) -> Parameter& { return *s.parameter; }, max_norm);
}

}  // namespace prefmarl::nn

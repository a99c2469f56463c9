// The base of everything the registry makes: environments, policies, evaluators, reward models,
// algorithms and query selectors. A component knows the name it was created under and its
// resolved parameters, so a checkpoint or a run folder can record exactly what to recreate.
#pragma once

#include <string>

#include "prefmarl/core/params.hpp"

namespace prefmarl {

class Component {
 public:
  Component() = default;
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;
  // Out of line, in the framework library: the type information of every interface then lives
  // in one place, and dynamic_cast works across plugin libraries.
  virtual ~Component();

  // Name the component was registered and created under, e.g. "crossing".
  const std::string& ComponentName() const { return component_name_; }
  // Interface it implements, e.g. "evaluator".
  const std::string& InterfaceName() const { return interface_name_; }
  // The resolved parameters it was created with.
  const Params& ResolvedParams() const { return params_; }

 protected:
  // For a component made by another component rather than by the registry (an algorithm's
  // current policy), so that it can still be saved and recreated by name.
  void SetIdentity(std::string interface_name, std::string component_name, Params params) {
    interface_name_ = std::move(interface_name);
    component_name_ = std::move(component_name);
    params_ = std::move(params);
  }

 private:
  friend class Registry;
  std::string component_name_;
  std::string interface_name_;
  Params params_;
};

}  // namespace prefmarl

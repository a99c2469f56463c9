// Checkpoints: HDF5 groups that carry the identity of the component that wrote them (interface,
// registered name, resolved parameters as YAML) beside its named parameters, so that a checkpoint
// alone recreates the object. A trained policy lives in a group `/policy` of its file (an
// algorithm's checkpoint adds its own state beside it); see docs/formats.md.
#pragma once

#include <memory>
#include <string>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/core/policy.hpp"
#include "prefmarl/core/registry.hpp"

namespace prefmarl {

inline constexpr int kCheckpointFormatVersion = 1;

struct ComponentIdentity {
  std::string interface_name;
  std::string component;
  YAML::Node params;  // resolved parameters
};

// Writes the attributes `interface`, `component`, `params` (YAML text) and `format_version`.
void WriteComponentIdentity(h5::Group& group, const Component& component);
// Reads them back; FileError names the file and the missing attribute.
ComponentIdentity ReadComponentIdentity(const h5::Group& group);
// The parameters to rebuild a stored component with: those its file holds, and for a declared
// parameter the file lacks (added after the file was written) its ParamSpec::in_older_files where
// it declares one; the others take their defaults when the component is created.
YAML::Node StoredParams(const ComponentIdentity& identity, const Registry& registry);

// Creates the component a checkpoint group names, through `registry`, and returns it.
std::shared_ptr<Component> CreateFromIdentity(const ComponentIdentity& identity, const Registry& registry);

// A policy by registered name ("heuristic", "random") or from a checkpoint file (a path to an
// existing .h5 file): the policy component named in its `/policy` group, created with the saved
// parameters and then given its saved state. The error lists the registered policies when the
// text is neither.
std::shared_ptr<Policy> MakePolicy(const std::string& name_or_path, const Registry& registry,
                                   const YAML::Node& params = YAML::Node());

}  // namespace prefmarl

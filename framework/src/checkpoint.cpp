#include "prefmarl/checkpoint.hpp"

#include <filesystem>

#include "prefmarl/config.hpp"
#include "prefmarl/error.hpp"

namespace prefmarl {

void WriteComponentIdentity(h5::Group& group, const Component& component) {
  group.SetAttribute("interface", component.InterfaceName());
  group.SetAttribute("component", component.ComponentName());
  group.SetAttribute("params", component.ResolvedParams().ToYamlString());
  group.SetAttribute("format_version", int64_t{kCheckpointFormatVersion});
}

ComponentIdentity ReadComponentIdentity(const h5::Group& group) {
  ComponentIdentity identity;
  identity.interface_name = group.GetStringAttribute("interface");
  identity.component = group.GetStringAttribute("component");
  identity.params = ParseYamlText(group.GetStringAttribute("params"), group.Where() + " attribute 'params'");
  const int64_t version = group.GetIntAttribute("format_version");
  if (version != kCheckpointFormatVersion) {
    throw FileError(group.Where() + ": checkpoint format version " + std::to_string(version) +
                    ", this prefmarl reads version " + std::to_string(kCheckpointFormatVersion));
  }
  return identity;
}

YAML::Node StoredParams(const ComponentIdentity& identity, const Registry& registry) {
  YAML::Node params = identity.params.IsNull() ? YAML::Node(YAML::NodeType::Map) : YAML::Clone(identity.params);
  if (!params.IsMap()) return params;  // creating the component names what is wrong with it
  for (const ParamSpec& spec : registry.Find(identity.interface_name, identity.component).params) {
    if (spec.in_older_files && !static_cast<const YAML::Node&>(params)[spec.name]) params[spec.name] = *spec.in_older_files;
  }
  return params;
}

std::shared_ptr<Component> CreateFromIdentity(const ComponentIdentity& identity, const Registry& registry) {
  return registry.CreateComponent(identity.interface_name, identity.component, StoredParams(identity, registry));
}

std::shared_ptr<Policy> MakePolicy(const std::string& name_or_path, const Registry& registry,
                                   const YAML::Node& params) {
  if (registry.Contains(Policy::kInterfaceName, name_or_path)) {
    return registry.Create<Policy>(name_or_path, params);
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(name_or_path, ec)) {
    std::string names;
    for (const auto* info : registry.List(Policy::kInterfaceName)) names += (names.empty() ? "" : ", ") + info->name;
    throw ConfigError("--policy '" + name_or_path + "' is neither a registered policy (" + names +
                      ") nor a checkpoint file");
  }
  const h5::File file = h5::File::OpenReadOnly(name_or_path);
  if (!file.Root().Has("policy")) {
    throw FileError(name_or_path + ": not a policy checkpoint (no group '/policy')");
  }
  const h5::Group group = file.Root().OpenGroup("policy");
  const ComponentIdentity identity = ReadComponentIdentity(group);
  if (identity.interface_name != Policy::kInterfaceName) {
    throw FileError(group.Where() + ": holds a " + identity.interface_name + ", not a policy");
  }
  auto policy = registry.Create<Policy>(identity.component, StoredParams(identity, registry));
  policy->LoadState(group);
  return policy;
}

}  // namespace prefmarl

#include "prefmarl/core/checkpoint.hpp"

#include <filesystem>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hash.hpp"

namespace prefmarl {
namespace {

constexpr const char* kIdentityChecksum = "identity_fnv1a64";

// The checksum of what recreates the component (docs/formats.md, "Checksums"): each text followed
// by a zero byte, so that no two identities run together into the same bytes.
std::string IdentityChecksum(const std::string& interface_name, const std::string& component, const std::string& params) {
  Fnv1a64 hash;
  for (const std::string* text : {&interface_name, &component, &params}) hash.Mix(text->c_str(), text->size() + 1);
  return hash.Hex();
}

}  // namespace

void WriteComponentIdentity(h5::Group& group, const Component& component) {
  const std::string params = component.ResolvedParams().ToYamlString();
  group.SetAttribute("interface", component.InterfaceName());
  group.SetAttribute("component", component.ComponentName());
  group.SetAttribute("params", params);
  group.SetAttribute("format_version", int64_t{kCheckpointFormatVersion});
  group.SetAttribute(kIdentityChecksum, IdentityChecksum(component.InterfaceName(), component.ComponentName(), params));
}

ComponentIdentity ReadComponentIdentity(const h5::Group& group) {
  ComponentIdentity identity;
  identity.interface_name = group.GetStringAttribute("interface");
  identity.component = group.GetStringAttribute("component");
  const std::string params = group.GetStringAttribute("params");
  // Files from before identities carried a checksum have none; their arrays' checks still apply.
  if (group.HasAttribute(kIdentityChecksum)) {
    const std::string stored = group.GetStringAttribute(kIdentityChecksum);
    const std::string computed = IdentityChecksum(identity.interface_name, identity.component, params);
    if (stored != computed) {
      throw FileError(group.Where() + ": the component's identity (interface, component, params) does not match its "
                      "checksum (fnv1a64 " + stored + " stored, " + computed + " computed); the file is corrupt or was "
                      "changed");
    }
  }
  identity.params = ParseYamlText(params, group.Where() + " attribute 'params'");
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

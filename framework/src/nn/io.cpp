#include "prefmarl/nn/io.hpp"

#include <set>

#include "prefmarl/core/error.hpp"

namespace prefmarl::nn {
namespace {

constexpr const char* kFormat = "prefmarl.nn.parameters";
constexpr int64_t kVersion = 1;

std::string ShapeString(uint64_t rows, uint64_t cols) { return "[" + std::to_string(rows) + ", " + std::to_string(cols) + "]"; }

}  // namespace

void SaveParameters(h5::Group& group, Module& module) {
  group.SetAttribute("format", std::string(kFormat));
  group.SetAttribute("version", kVersion);
  group.SetAttribute("kind", module.Kind());
  group.SetAttribute("shape", module.ShapeText());
  for (const auto& [name, p] : module.NamedParameters()) {
    group.WriteChecked(name, {static_cast<uint64_t>(p->value.rows()), static_cast<uint64_t>(p->value.cols())},
                       p->value.data());
  }
}

void LoadParameters(const h5::Group& group, Module& module) {
  if (!group.HasAttribute("format") || group.GetStringAttribute("format") != kFormat) {
    throw FileError(group.Where() + ": not a prefmarl parameter group (attribute 'format' is not '" + kFormat + "')");
  }
  if (const int64_t version = group.GetIntAttribute("version"); version != kVersion) {
    throw FileError(group.Where() + ": parameter format version " + std::to_string(version) + ", this build reads " +
                    std::to_string(kVersion));
  }
  const std::string kind = group.GetStringAttribute("kind"), shape = group.GetStringAttribute("shape");
  if (kind != module.Kind() || shape != module.ShapeText()) {
    throw FileError(group.Where() + ": holds a '" + kind + "' of shape " + shape + ", expected a '" + module.Kind() +
                    "' of shape " + module.ShapeText());
  }
  const auto named = module.NamedParameters();
  std::set<std::string> expected;
  for (const auto& [name, p] : named) expected.insert(name);
  for (const std::string& child : group.Children()) {
    if (!expected.count(child)) {
      throw FileError(group.Where(child) + ": unexpected parameter '" + child + "'; the module has no such parameter");
    }
  }
  for (const auto& [name, p] : named) {
    if (!group.Has(name)) throw FileError(group.Where(name) + ": missing parameter '" + name + "'");
    const std::vector<uint64_t> dims = group.Shape(name);
    const uint64_t rows = static_cast<uint64_t>(p->value.rows()), cols = static_cast<uint64_t>(p->value.cols());
    if (dims.size() != 2 || dims[0] != rows || dims[1] != cols) {
      std::string found = "[";
      for (std::size_t i = 0; i < dims.size(); ++i) found += (i ? ", " : "") + std::to_string(dims[i]);
      throw FileError(group.Where(name) + ": parameter '" + name + "' has shape " + found + "] in the file, the module expects " +
                      ShapeString(rows, cols));
    }
  }
  // Every array read and checked before any is set, so a failed load leaves the module unchanged.
  std::vector<std::vector<float>> arrays;
  for (const auto& [name, p] : named) arrays.push_back(group.ReadChecked(name));
  for (std::size_t i = 0; i < named.size(); ++i) {
    Parameter& p = *named[i].second;
    p.value = ConstMatrixMap(arrays[i].data(), p.value.rows(), p.value.cols());
  }
}

void SaveParameters(const std::string& path, Module& module) {
  h5::File file = h5::File::Create(path);
  SaveParameters(file.Root(), module);
  file.Commit();
}

void LoadParameters(const std::string& path, Module& module) {
  const h5::File file = h5::File::OpenReadOnly(path);
  LoadParameters(file.Root(), module);
}

}  // namespace prefmarl::nn

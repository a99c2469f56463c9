// Parameters of a module to and from HDF5, by name (layout: docs/formats.md, "Network parameters").
//
// A module's group holds one float32 dataset [rows, cols] per parameter, named by its dotted
// name ("layers.0.weight"), and the attributes `format` ("prefmarl.nn.parameters"), `version`
// (1), `kind` and `shape` (Module::Kind() and ShapeText()). Several modules go in one file as
// sibling groups (a checkpoint's "actor" and "critic").
#pragma once

#include <string>

#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/nn/modules.hpp"

namespace prefmarl::nn {

void SaveParameters(h5::Group& group, Module& module);
// Throws FileError naming the file, the parameter and both shapes when the names, shapes or the
// module kind do not match.
void LoadParameters(const h5::Group& group, Module& module);

// Whole-file forms: the module in the root group; the file is written atomically.
void SaveParameters(const std::string& path, Module& module);
void LoadParameters(const std::string& path, Module& module);

}  // namespace prefmarl::nn

// The files `prefmarl new-plugin` writes, compiled in from apps/prefmarl/new_plugin/*.in
// (embed_templates.cmake). In them @NAME@ stands for the plugin's name, @CLASS@ for its class
// name, @KIND@ for the interface and @PLUGIN_LIBRARIES@ for the libraries it links besides the
// framework.
#pragma once

#include <map>
#include <string>

namespace prefmarl::cli {

// File name (e.g. "evaluator.cpp.in") -> text.
const std::map<std::string, std::string>& PluginTemplates();

}  // namespace prefmarl::cli

# Every folder here with a CMakeLists.txt is one plugin (see cmake/prefmarl.cmake).
prefmarl_add_subdirectories()

# One target that builds every in-tree plugin, so the CLI and the tests always find them built.
get_property(all_plugins GLOBAL PROPERTY PREFMARL_PLUGIN_TARGETS)
add_custom_target(prefmarl_all_plugins)
if(all_plugins)
  add_dependencies(prefmarl_all_plugins ${all_plugins})
endif()

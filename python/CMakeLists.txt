# The Python package `prefmarl` (docs/python.md): the compiled module _prefmarl (src/, pybind11)
# and the pure-Python adapters beside it (prefmarl/). Both land in <build>/python/prefmarl, so
# that PYTHONPATH=<build>/python imports the build tree's package, which finds the build tree's
# plugins as the CLI does (through the framework library: plugin_loader.hpp).
set(PREFMARL_PYTHON_BUILD_DIR "${CMAKE_BINARY_DIR}/python" CACHE INTERNAL "")
# Where Debian's python3 looks for packages of a prefix: /usr/lib/python3/dist-packages for /usr,
# <prefix>/lib/python3.X/dist-packages for any other (/usr/local's is on its path by default).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(default_python_install_dir "lib/python3/dist-packages")
else()
  set(default_python_install_dir "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
endif()
set(PREFMARL_PYTHON_INSTALL_DIR "${default_python_install_dir}" CACHE STRING
    "Folder (relative to the install prefix, or absolute) that the Python package is installed into")

file(GLOB python_module_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
# NO_EXTRAS: no link-time optimisation (minutes of linking on every change, for a module whose
# hot loops live in the framework and the plugins).
pybind11_add_module(prefmarl_python MODULE NO_EXTRAS ${python_module_sources})
target_link_libraries(prefmarl_python PRIVATE prefmarl::stages Python3::NumPy)
target_include_directories(prefmarl_python PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src" ${HDF5_INCLUDE_DIRS})
# Installed, the module finds the framework libraries in the prefix's library folder wherever
# the package itself is installed.
set_target_properties(prefmarl_python PROPERTIES
  OUTPUT_NAME _prefmarl
  LIBRARY_OUTPUT_DIRECTORY "${PREFMARL_PYTHON_BUILD_DIR}/prefmarl"
  INSTALL_RPATH "${CMAKE_INSTALL_FULL_LIBDIR}")
add_dependencies(prefmarl_python prefmarl_all_plugins)

# The pure-Python files, copied beside the module whenever they change.
file(GLOB python_package_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/*.py")
set(copied_python_files)
foreach(source IN LISTS python_package_files)
  get_filename_component(file_name "${source}" NAME)
  set(copied "${PREFMARL_PYTHON_BUILD_DIR}/prefmarl/${file_name}")
  add_custom_command(OUTPUT "${copied}" COMMAND "${CMAKE_COMMAND}" -E copy "${source}" "${copied}"
                     DEPENDS "${source}" COMMENT "Copying prefmarl/${file_name}" VERBATIM)
  list(APPEND copied_python_files "${copied}")
endforeach()
add_custom_target(prefmarl_python_files ALL DEPENDS ${copied_python_files})
add_dependencies(prefmarl_python prefmarl_python_files)

install(TARGETS prefmarl_python LIBRARY DESTINATION "${PREFMARL_PYTHON_INSTALL_DIR}/prefmarl")
install(FILES ${python_package_files} DESTINATION "${PREFMARL_PYTHON_INSTALL_DIR}/prefmarl")

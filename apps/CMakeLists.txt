# The prefmarl command-line program: one source file per command (cmd_*.cpp), each registering
# itself with the command table in commands.hpp.

# The labelling server of `prefmarl label-server` (cpp-httplib, Debian's libcpp-httplib-dev),
# a library of its own so that its tests and benchmark run it in-process. Its page is compiled in.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
set(label_server_dir "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/label_server")
set(label_page_files "${label_server_dir}/web/label.html" "${label_server_dir}/web/label.js"
                     "${label_server_dir}/web/label.css")
set(label_page_source "${CMAKE_CURRENT_BINARY_DIR}/label_page.cpp")
add_custom_command(
  OUTPUT "${label_page_source}"
  COMMAND "${CMAKE_COMMAND}" "-DOUT=${label_page_source}" "-DHTML=${label_server_dir}/web/label.html"
          "-DSCRIPT=${label_server_dir}/web/label.js" "-DSTYLE=${label_server_dir}/web/label.css"
          -P "${label_server_dir}/embed_page.cmake"
  DEPENDS ${label_page_files} "${label_server_dir}/embed_page.cmake"
  COMMENT "Embedding the labelling page")
add_library(prefmarl_label_server STATIC "${label_server_dir}/label_server.cpp" "${label_server_dir}/label_journal.cpp"
                                         "${label_page_source}")
target_include_directories(prefmarl_label_server PUBLIC "${label_server_dir}")
target_link_libraries(prefmarl_label_server PUBLIC prefmarl::stages PkgConfig::CPP_HTTPLIB)

# The files `prefmarl new-plugin` writes, compiled in (new_plugin/plugin_templates.hpp).
file(GLOB plugin_template_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/new_plugin/*.in")
set(plugin_templates_source "${CMAKE_CURRENT_BINARY_DIR}/plugin_templates.cpp")
add_custom_command(
  OUTPUT "${plugin_templates_source}"
  COMMAND "${CMAKE_COMMAND}" "-DOUT=${plugin_templates_source}" "-DTEMPLATE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/new_plugin"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/new_plugin/embed_templates.cmake"
  DEPENDS ${plugin_template_files} "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/new_plugin/embed_templates.cmake"
  COMMENT "Embedding the plugin templates")

file(GLOB PREFMARL_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/*.cpp")
add_executable(prefmarl_cli ${PREFMARL_CLI_SOURCES} "${plugin_templates_source}")
target_include_directories(prefmarl_cli PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl")
set_target_properties(prefmarl_cli PROPERTIES OUTPUT_NAME prefmarl)
target_link_libraries(prefmarl_cli PRIVATE prefmarl::stages prefmarl::testing prefmarl_label_server CLI11::CLI11)
# Every command instantiates and optimises the same CLI11 and JSON templates, most of its 10 s of
# compilation: built as a few unity sources, they are compiled once per batch instead.
set_target_properties(prefmarl_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
add_dependencies(prefmarl_cli prefmarl_all_plugins)
# Where `prefmarl new-plugin` finds prefmarlConfig.cmake, relative to the running executable: in
# the build tree, or in the installed package.
file(RELATIVE_PATH package_config_from_build_bin "${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" "${CMAKE_BINARY_DIR}")
file(RELATIVE_PATH package_config_from_install_bin "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}/cmake/prefmarl")
target_compile_definitions(prefmarl_cli PRIVATE PREFMARL_PACKAGE_CONFIG_FROM_BUILD_BIN="${package_config_from_build_bin}"
                                                PREFMARL_PACKAGE_CONFIG_FROM_INSTALL_BIN="${package_config_from_install_bin}")
install(TARGETS prefmarl_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

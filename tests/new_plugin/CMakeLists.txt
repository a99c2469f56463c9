# `prefmarl new-plugin` output for each kind, built out of tree against this build with the
# -Dprefmarl_DIR it prints (one configure for the four), loaded, passing its own test and
# `prefmarl check-plugin`. Builds with -j 2.
add_test(NAME new_plugin_output_builds_and_passes_check_plugin
  COMMAND ${CMAKE_COMMAND} -E env --unset=PREFMARL_PLUGIN_PATH
          bash "${CMAKE_CURRENT_SOURCE_DIR}/build_generated.sh" "${CMAKE_CURRENT_BINARY_DIR}/generated"
          "${CMAKE_CXX_COMPILER}" "$<TARGET_FILE:prefmarl_cli>")
set_tests_properties(new_plugin_output_builds_and_passes_check_plugin PROPERTIES
  TIMEOUT 600 PROCESSORS 2 LABELS out_of_tree)

# Builds docs/examples/survivor_evaluator against this build tree as a user would (a separate
# CMake project), then checks that the CLI lists it and that it is created and run by name.
set(example_build "${CMAKE_CURRENT_BINARY_DIR}/survivor_build")
add_test(NAME out_of_tree_plugin_builds
  COMMAND ${CMAKE_COMMAND} -E env --unset=PREFMARL_PLUGIN_PATH
          bash "${CMAKE_CURRENT_SOURCE_DIR}/build_example.sh"
          "${PROJECT_SOURCE_DIR}/docs/examples/survivor_evaluator" "${example_build}" "${PROJECT_BINARY_DIR}"
          "${CMAKE_CXX_COMPILER}" "$<TARGET_FILE:prefmarl_cli>")
set_tests_properties(out_of_tree_plugin_builds PROPERTIES FIXTURES_SETUP survivor_plugin TIMEOUT 300)

prefmarl_add_test(test_out_of_tree SOURCES survivor_test.cpp NO_DISCOVER)
gtest_discover_tests(test_out_of_tree DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED survivor_plugin ENVIRONMENT "PREFMARL_PLUGIN_PATH=${example_build}/plugins")

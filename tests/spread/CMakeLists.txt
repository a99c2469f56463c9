prefmarl_add_test(test_spread SOURCES rules_test.cpp pipeline_test.cpp LIBRARIES prefmarl::nn)
add_dependencies(test_spread prefmarl_plugin_spread prefmarl_plugin_keeps_distance)
target_compile_definitions(test_spread PRIVATE PREFMARL_SPREAD_PLUGIN_DIR="${PREFMARL_PLUGIN_BUILD_DIR}/spread"
                                               PREFMARL_SPREAD_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# The spread game and keeps_distance (plugins/spread, plugins/keeps_distance): their rules, their
# conformance suites and the pipeline through the CLI.
set(spread_plugin_dir "${PREFMARL_PLUGIN_BUILD_DIR}/spread")
prefmarl_add_test(test_spread SOURCES rules_test.cpp pipeline_test.cpp LIBRARIES prefmarl::reward)
add_dependencies(test_spread prefmarl_plugin_spread prefmarl_plugin_keeps_distance)
target_compile_definitions(test_spread PRIVATE PREFMARL_SPREAD_PLUGIN_DIR="${spread_plugin_dir}"
                                               PREFMARL_SPREAD_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# Its own program: it replaces malloc to count allocations, which must not disturb other tests.
# Not in a sanitizer build: AddressSanitizer owns malloc there (scripts/sanitize.sh).
if(NOT PREFMARL_SANITIZERS)
  prefmarl_add_test(test_spread_allocation SOURCES allocation_test.cpp LIBRARIES prefmarl::reward)
  add_dependencies(test_spread_allocation prefmarl_plugin_spread)
  target_compile_definitions(test_spread_allocation PRIVATE PREFMARL_SPREAD_PLUGIN_DIR="${spread_plugin_dir}")
endif()

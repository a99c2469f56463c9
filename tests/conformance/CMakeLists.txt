# The conformance suites (framework conformance.hpp) run over every registered component of each
# interface, the deliberately wrong evaluators and reward model of fixtures/, and `prefmarl
# check-plugin` on built-in, broken and wrong plugins. Every *_test.cpp here joins one program.
set(wrong_dir "${CMAKE_CURRENT_BINARY_DIR}/fixtures")
prefmarl_add_plugin(fixture_wrong_evaluators SOURCES fixtures/wrong_evaluators_plugin.cpp OUTPUT_DIRECTORY "${wrong_dir}")
prefmarl_add_plugin(fixture_current_observation SOURCES fixtures/current_observation_reward_plugin.cpp
                    LIBRARIES prefmarl::reward OUTPUT_DIRECTORY "${wrong_dir}")

file(GLOB conformance_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp")
prefmarl_add_test(test_conformance SOURCES ${conformance_sources} LIBRARIES prefmarl::testing prefmarl::usv_domain)
set(loader_fixtures "${PROJECT_BINARY_DIR}/tests/plugin_loader")
target_compile_definitions(test_conformance PRIVATE
  PREFMARL_WRONG_EVALUATORS="${wrong_dir}/prefmarl_fixture_wrong_evaluators.so"
  PREFMARL_CURRENT_OBSERVATION_REWARD="${wrong_dir}/prefmarl_fixture_current_observation.so"
  PREFMARL_LOADER_FIXTURES="${loader_fixtures}/fixtures"
  PREFMARL_CRASH_FIXTURE="${loader_fixtures}/fixtures_crash/prefmarl_fixture_crashing.so")
add_dependencies(test_conformance prefmarl_plugin_fixture_wrong_evaluators prefmarl_plugin_fixture_current_observation
                 prefmarl_plugin_fixture_crashing)
foreach(fixture good duplicate wrong_version old_version no_hook unresolved)
  add_dependencies(test_conformance prefmarl_plugin_fixture_${fixture})
endforeach()

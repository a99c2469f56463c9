# Plugin fixtures are built into their own folder (not the default plugin folder), so only the
# loader tests see them.
set(fixture_dir "${CMAKE_CURRENT_BINARY_DIR}/fixtures")
foreach(fixture good duplicate wrong_version old_version no_hook unresolved)
  prefmarl_add_plugin(fixture_${fixture} SOURCES fixtures/${fixture}_plugin.cpp OUTPUT_DIRECTORY "${fixture_dir}")
endforeach()

# One that crashes while loading, in a folder of its own: only the test that expects the crash
# puts it on the plugin path.
set(crash_dir "${CMAKE_CURRENT_BINARY_DIR}/fixtures_crash")
prefmarl_add_plugin(fixture_crashing SOURCES fixtures/crashing_plugin.cpp OUTPUT_DIRECTORY "${crash_dir}")

prefmarl_add_test(test_plugin_loader SOURCES loader_test.cpp registry_test.cpp)
target_compile_definitions(test_plugin_loader PRIVATE PREFMARL_FIXTURE_DIR="${fixture_dir}"
                           PREFMARL_CRASH_FIXTURE_DIR="${crash_dir}")
add_dependencies(test_plugin_loader prefmarl_plugin_fixture_crashing)
foreach(fixture good duplicate wrong_version old_version no_hook unresolved)
  add_dependencies(test_plugin_loader prefmarl_plugin_fixture_${fixture})
endforeach()

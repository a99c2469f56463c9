# Plugin fixtures are built into their own folder (not the default plugin folder), so only the
# loader tests see them.
set(fixture_dir "${CMAKE_CURRENT_BINARY_DIR}/fixtures")
foreach(fixture good duplicate wrong_version no_hook unresolved)
  prefmarl_add_plugin(fixture_${fixture} SOURCES fixtures/${fixture}_plugin.cpp OUTPUT_DIRECTORY "${fixture_dir}")
endforeach()

prefmarl_add_test(test_plugin_loader SOURCES loader_test.cpp registry_test.cpp)
target_compile_definitions(test_plugin_loader PRIVATE PREFMARL_FIXTURE_DIR="${fixture_dir}")
foreach(fixture good duplicate wrong_version no_hook unresolved)
  add_dependencies(test_plugin_loader prefmarl_plugin_fixture_${fixture})
endforeach()

# GoogleTest suites, one folder per module; every folder with a CMakeLists.txt is added.
find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test support (golden-episode reader, helpers), linked by every test program.
file(GLOB PREFMARL_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp")
add_library(prefmarl_test_support STATIC ${PREFMARL_TEST_SUPPORT_SOURCES})
target_include_directories(prefmarl_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(prefmarl_test_support PUBLIC prefmarl::stages prefmarl::testing prefmarl::usv_domain GTest::gtest)
target_compile_definitions(prefmarl_test_support PUBLIC
  PREFMARL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PREFMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PREFMARL_BINARY_DIR="${PROJECT_BINARY_DIR}"
  PREFMARL_CLI="$<TARGET_FILE:prefmarl_cli>")

# prefmarl_add_test(<name> SOURCES ... [LIBRARIES ...] [NO_DISCOVER]): one GoogleTest program,
# its tests registered with CTest (NO_DISCOVER: the caller registers them with its own options).
function(prefmarl_add_test name)
  cmake_parse_arguments(ARG "NO_DISCOVER" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE prefmarl_test_support GTest::gtest_main ${ARG_LIBRARIES})
  add_dependencies(${name} prefmarl_all_plugins prefmarl_cli)
  if(NOT ARG_NO_DISCOVER)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

prefmarl_add_subdirectories()

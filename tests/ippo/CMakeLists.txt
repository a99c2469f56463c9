prefmarl_add_test(test_ippo SOURCES ippo_test.cpp)
target_compile_definitions(test_ippo PRIVATE PREFMARL_IPPO_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

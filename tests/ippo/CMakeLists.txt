prefmarl_add_test(test_ippo SOURCES ippo_test.cpp ppo_objective_test.cpp LIBRARIES prefmarl_ippo_objective)
target_compile_definitions(test_ippo PRIVATE PREFMARL_IPPO_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# Its own program: it replaces malloc to count allocations, which must not disturb other tests.
# Not in a sanitizer build: AddressSanitizer owns malloc there (scripts/sanitize.sh).
if(NOT PREFMARL_SANITIZERS)
  prefmarl_add_test(test_ippo_allocation SOURCES ppo_allocation_test.cpp LIBRARIES prefmarl_ippo_objective)
endif()

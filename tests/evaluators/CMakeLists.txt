prefmarl_add_test(test_evaluators SOURCES
  matching_test.cpp)

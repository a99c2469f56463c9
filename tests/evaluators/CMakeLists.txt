prefmarl_add_test(test_evaluators SOURCES
  matching_test.cpp
  evaluators_test.cpp
  label_io_test.cpp
  feedback_test.cpp
  cli_test.cpp)

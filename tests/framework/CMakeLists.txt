prefmarl_add_test(test_framework SOURCES
  params_test.cpp)

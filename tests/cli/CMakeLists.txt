prefmarl_add_test(test_cli SOURCES cli_test.cpp)

prefmarl_add_test(test_sweep SOURCES sweep_test.cpp)

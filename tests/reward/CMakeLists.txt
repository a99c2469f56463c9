prefmarl_add_test(test_reward SOURCES reward_test.cpp reward_cli_test.cpp LIBRARIES prefmarl::nn)

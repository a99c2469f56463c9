prefmarl_add_test(test_reward SOURCES reward_test.cpp reward_cli_test.cpp ensemble_test.cpp ensemble_cli_test.cpp distill_test.cpp LIBRARIES prefmarl::reward)

prefmarl_add_test(test_usv SOURCES
  golden_replay_test.cpp
  rules_test.cpp
  heuristic_test.cpp
  episode_io_test.cpp
  render_test.cpp
  cli_test.cpp)

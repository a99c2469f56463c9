# Held-out accuracy against queries for criterion x level x selector x teacher x seed: the
# active-learning loop's curves (an experiment app, not a test).
add_executable(bench_feedback_efficiency feedback_efficiency_bench.cpp)
target_link_libraries(bench_feedback_efficiency PRIVATE prefmarl::stages CLI11::CLI11)
add_dependencies(bench_feedback_efficiency prefmarl_all_plugins)

# The paper's Table II, Table V and Fig. 3: team-level vs agent-level feedback, two architectures,
# label noise (an experiment app, not a test).
add_executable(bench_feedback_levels feedback_levels_bench.cpp)
target_link_libraries(bench_feedback_levels PRIVATE prefmarl::stages)
add_dependencies(bench_feedback_levels prefmarl_all_plugins)

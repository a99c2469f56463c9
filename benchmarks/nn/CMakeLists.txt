add_executable(bench_nn bench_nn.cpp)
# prefmarl_ippo_objective: the PPO step of (b) is IPPO's own objective.
target_link_libraries(bench_nn PRIVATE prefmarl::nn prefmarl_ippo_objective benchmark::benchmark)

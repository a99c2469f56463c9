# End-to-end IPPO training throughput on the paper's configuration (an app, not a test).
add_executable(bench_ippo_train ippo_train_bench.cpp)
target_link_libraries(bench_ippo_train PRIVATE prefmarl::framework)
add_dependencies(bench_ippo_train prefmarl_all_plugins)

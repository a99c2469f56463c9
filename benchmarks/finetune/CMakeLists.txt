# The paper's Tables III and IV and Figs. 4 and 5: fine-tuning the base policy with learned rewards
# (an experiment app, not a test).
add_executable(bench_finetune finetune_bench.cpp)
target_link_libraries(bench_finetune PRIVATE prefmarl::stages)
add_dependencies(bench_finetune prefmarl_all_plugins)

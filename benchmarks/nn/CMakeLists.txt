add_executable(bench_nn bench_nn.cpp)
target_link_libraries(bench_nn PRIVATE prefmarl::nn benchmark::benchmark)
target_include_directories(bench_nn PRIVATE "${PROJECT_SOURCE_DIR}/tests")

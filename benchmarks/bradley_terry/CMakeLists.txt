add_executable(bench_bradley_terry bench_bradley_terry.cpp)
target_link_libraries(bench_bradley_terry PRIVATE prefmarl::framework benchmark::benchmark)
target_include_directories(bench_bradley_terry PRIVATE "${PROJECT_SOURCE_DIR}/tests")

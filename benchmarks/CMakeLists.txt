# Every folder here with a CMakeLists.txt is one benchmark program or experiment app.
find_package(benchmark REQUIRED)
prefmarl_add_subdirectories()

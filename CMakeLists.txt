cmake_minimum_required(VERSION 3.25)
project(prefmarl VERSION 0.1.0 LANGUAGES C CXX)

# Options. Native CPU flags are on by default because the hot loops (environment step, matrix
# products) are meant to vectorise for the machine they run on; turn them off for a portable build.
option(PREFMARL_NATIVE "Compile with -march=native" ON)
option(PREFMARL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PREFMARL_BUILD_BENCHMARKS "Build the Google Benchmark programs and experiment apps" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
# Plugins land in one folder of the build tree, which the loader searches by default.
set(PREFMARL_PLUGIN_BUILD_DIR "${CMAKE_BINARY_DIR}/plugins")
set(PREFMARL_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_FULL_LIBDIR}/prefmarl/plugins")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Ceres REQUIRED)
# Open MPI (Debian's libopenmpi-dev) is optional: with it, `mpirun -n K prefmarl ...` trains
# data-parallel and spreads sweeps over ranks; without it prefmarl runs as one process.
find_package(MPI COMPONENTS C QUIET)
option(PREFMARL_WITH_MPI "Build with MPI (data-parallel training, distributed sweeps)" ${MPI_C_FOUND})
if(PREFMARL_WITH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "PREFMARL_WITH_MPI is ON but no MPI was found: install libopenmpi-dev, or pass -DPREFMARL_WITH_MPI=OFF")
endif()
message(STATUS "prefmarl: MPI ${PREFMARL_WITH_MPI}")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# -Wno-maybe-uninitialized: GCC 12 reports false positives inside its own AVX-512 intrinsics
# when inlining Eigen's matrix-product kernels, hundreds of lines per file.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized)
endif()
if(PREFMARL_NATIVE)
  add_compile_options(-march=native)
endif()

# Sanitizers for every target, plugins included (scripts/sanitize.sh builds the suite with
# address,undefined): undefined behaviour stops the process as a memory error does, so a test fails
# on it instead of printing a line nobody reads.
set(PREFMARL_SANITIZERS "" CACHE STRING "Comma-separated -fsanitize= list for every target (empty: none)")
if(PREFMARL_SANITIZERS)
  add_compile_options(-fsanitize=${PREFMARL_SANITIZERS} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PREFMARL_SANITIZERS})
  if(PREFMARL_SANITIZERS MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()
# The targets of tests/fuzz as libFuzzer programs (scripts/fuzz.sh); without it they replay their
# corpus only. libFuzzer comes with clang.
option(PREFMARL_BUILD_FUZZERS "Build the targets of tests/fuzz with libFuzzer (clang)" OFF)
if(PREFMARL_BUILD_FUZZERS AND NOT (CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND PREFMARL_BUILD_TESTS))
  message(FATAL_ERROR "PREFMARL_BUILD_FUZZERS needs clang and the tests: configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DPREFMARL_BUILD_TESTS=ON")
endif()

# The Python package (python/: the module _prefmarl and the adapters beside it) is optional too:
# built when pybind11 and Python's headers are found (Debian's pybind11-dev, python3-dev).
# Debian's own interpreter is preferred over one found first on PATH (pyenv, a virtualenv): the
# tests use its python3-numpy and python3-pytest, and `cmake --install` puts the package where it
# looks. Pass -DPython3_EXECUTABLE=... to build for another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(prefmarl_python_found ON)
else()
  set(prefmarl_python_found OFF)
endif()
# Off by default with the sanitizers: an instrumented module does not load into an uninstrumented
# python3.
if(prefmarl_python_found AND NOT PREFMARL_SANITIZERS)
  set(prefmarl_python_default ON)
else()
  set(prefmarl_python_default OFF)
endif()
option(PREFMARL_WITH_PYTHON "Build the Python package (python/)" ${prefmarl_python_default})
if(PREFMARL_WITH_PYTHON AND NOT prefmarl_python_found)
  message(FATAL_ERROR "PREFMARL_WITH_PYTHON is ON but pybind11 or Python's headers were not found: install pybind11-dev and python3-dev, or pass -DPREFMARL_WITH_PYTHON=OFF")
endif()
if(PREFMARL_WITH_PYTHON AND PREFMARL_SANITIZERS)
  message(FATAL_ERROR "PREFMARL_WITH_PYTHON does not go with PREFMARL_SANITIZERS: an instrumented module does not load into python3; pass -DPREFMARL_WITH_PYTHON=OFF")
endif()
message(STATUS "prefmarl: Python ${PREFMARL_WITH_PYTHON}")

# GCC, the compiler of the normal build, fuses a * b + c across statements by default; clang (the
# sanitizer and fuzzer build) does so only when asked, and its results would then differ from the
# tests' expectations in the last bits.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_compile_options(-ffp-contract=fast)
endif()

include(cmake/prefmarl.cmake)

add_subdirectory(framework)
add_subdirectory(plugins)
add_subdirectory(apps)
if(PREFMARL_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(PREFMARL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PREFMARL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# An evaluator plugin built outside the prefmarl source tree, the way a user writes one.
#   cmake -S . -B build -Dprefmarl_DIR=/path/to/prefmarl/build   (or an install prefix)
#   cmake --build build
#   PREFMARL_PLUGIN_PATH=$PWD/build/plugins prefmarl plugins
cmake_minimum_required(VERSION 3.25)
project(survivor_evaluator LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(prefmarl REQUIRED)
prefmarl_add_plugin(survivor SOURCES survivor.cpp)

# The framework's five libraries, one per source and header folder (docs/architecture.md):
#   prefmarl          src/core,    prefmarl/core/     interfaces, registry and plugin loader, parameters,
#                                                     logging, episodes and their files, labels, scenes
#                                                     and pictures, statistics (target prefmarl::framework)
#   prefmarl_nn       src/nn,      prefmarl/nn/       the tape, its modules and optimisers
#   prefmarl_reward   src/reward,  prefmarl/reward/   RewardModel, Bradley-Terry training, ensembles,
#                                                     the online reward hook
#   prefmarl_stages   src/stages,  prefmarl/stages/   rollout, label, train, fit-reward, finetune,
#                                                     active-learn, reproduce, sweep
#   prefmarl_testing  src/testing, prefmarl/testing/  the conformance suites, the plugin author's test
#                                                     kit, hand-built episodes, shared test problems
# Each links the ones above it that it needs; evaluators and games link prefmarl alone.

# Compiles the sources into one shared library of the framework, with its headers' folder on the
# include path and the HDF5 headers private.
function(prefmarl_framework_library target output export)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${target} SHARED ${ARG_SOURCES})
  add_library(prefmarl::${export} ALIAS ${target})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${output} EXPORT_NAME ${export}
                        VERSION ${PROJECT_VERSION} UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  target_include_directories(${target} PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  install(TARGETS ${target} EXPORT prefmarlTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

file(GLOB PREFMARL_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp")
prefmarl_framework_library(prefmarl_framework prefmarl framework SOURCES ${PREFMARL_CORE_SOURCES}
  PUBLIC Eigen3::Eigen yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE ${HDF5_C_LIBRARIES} Ceres::ceres ${CMAKE_DL_LIBS})
target_include_directories(prefmarl_framework PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen's alignment (and so how its containers are freed) follows the CPU flags: code that shares
# Eigen objects with the framework, an out-of-tree plugin included, must be built with the same.
if(PREFMARL_NATIVE)
  target_compile_options(prefmarl_framework INTERFACE -march=native)
endif()
target_compile_definitions(prefmarl_framework PRIVATE
  PREFMARL_PLUGIN_BUILD_DIR="${PREFMARL_PLUGIN_BUILD_DIR}"
  PREFMARL_PLUGIN_INSTALL_DIR="${PREFMARL_PLUGIN_INSTALL_DIR}"
  PREFMARL_VERSION="${PROJECT_VERSION}")
# The MPI communicator (src/core/mpi) only in a build with MPI; MPI stays private to the framework.
if(PREFMARL_WITH_MPI)
  target_sources(prefmarl_framework PRIVATE src/core/mpi/mpi_communicator.cpp)
  target_link_libraries(prefmarl_framework PRIVATE MPI::MPI_C)
  target_compile_definitions(prefmarl_framework PRIVATE PREFMARL_WITH_MPI)
endif()
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

file(GLOB PREFMARL_NN_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/nn/*.cpp")
prefmarl_framework_library(prefmarl_nn prefmarl_nn nn SOURCES ${PREFMARL_NN_SOURCES}
  PUBLIC prefmarl_framework PRIVATE ${HDF5_C_LIBRARIES})
# The product kernels rely on a += x * p becoming one fused multiply-add (src/nn/gemm.cpp); their
# 16-float vectors never cross a function boundary that is not inlined, so GCC's note that such
# vectors change the calling convention without AVX-512 does not apply.
set_source_files_properties(src/nn/gemm.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast;-Wno-psabi")

file(GLOB PREFMARL_REWARD_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/reward/*.cpp")
prefmarl_framework_library(prefmarl_reward prefmarl_reward reward SOURCES ${PREFMARL_REWARD_SOURCES}
  PUBLIC prefmarl_nn PRIVATE ${HDF5_C_LIBRARIES})

file(GLOB PREFMARL_STAGES_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/stages/*.cpp")
prefmarl_framework_library(prefmarl_stages prefmarl_stages stages SOURCES ${PREFMARL_STAGES_SOURCES}
  PUBLIC prefmarl_reward PRIVATE ${HDF5_C_LIBRARIES})

file(GLOB PREFMARL_TESTING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/testing/*.cpp")
prefmarl_framework_library(prefmarl_testing prefmarl_testing testing SOURCES ${PREFMARL_TESTING_SOURCES}
  PUBLIC prefmarl_reward PRIVATE ${HDF5_C_LIBRARIES})

# Package configuration, so out-of-tree plugins can build against the build tree
# (-Dprefmarl_DIR=<build>) or an installed prefmarl (find_package(prefmarl)).
include(CMakePackageConfigHelpers)
export(EXPORT prefmarlTargets NAMESPACE prefmarl:: FILE "${CMAKE_BINARY_DIR}/prefmarlTargets.cmake")
configure_file("${PROJECT_SOURCE_DIR}/cmake/prefmarlConfig.cmake.in" "${CMAKE_BINARY_DIR}/prefmarlConfig.cmake" @ONLY)
configure_file("${PROJECT_SOURCE_DIR}/cmake/prefmarl.cmake" "${CMAKE_BINARY_DIR}/prefmarl.cmake" COPYONLY)
install(EXPORT prefmarlTargets NAMESPACE prefmarl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/prefmarl)
install(FILES "${CMAKE_BINARY_DIR}/prefmarlConfig.cmake" "${PROJECT_SOURCE_DIR}/cmake/prefmarl.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/prefmarl)

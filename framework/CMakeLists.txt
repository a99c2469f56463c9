# The framework library every plugin and app links: interfaces, registry and plugin loader,
# parameters, logging, episode records and files, labels, the neural-network core, statistics.
# Every stage is in src/stages; those that need no network (rollout, label, train) are built into
# this library, the others into prefmarl_nn below.
set(PREFMARL_FRAMEWORK_STAGES "${CMAKE_CURRENT_SOURCE_DIR}/src/stages/rollout.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/src/stages/label_stage.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/src/stages/train_stage.cpp")
file(GLOB PREFMARL_FRAMEWORK_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(prefmarl_framework SHARED ${PREFMARL_FRAMEWORK_SOURCES} ${PREFMARL_FRAMEWORK_STAGES})
add_library(prefmarl::framework ALIAS prefmarl_framework)
set_target_properties(prefmarl_framework PROPERTIES OUTPUT_NAME prefmarl VERSION ${PROJECT_VERSION}
                      UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
target_include_directories(prefmarl_framework PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(prefmarl_framework PRIVATE ${HDF5_INCLUDE_DIRS})
# Eigen's alignment (and so how its containers are freed) follows the CPU flags: code that shares
# Eigen objects with the framework, an out-of-tree plugin included, must be built with the same.
if(PREFMARL_NATIVE)
  target_compile_options(prefmarl_framework INTERFACE -march=native)
endif()
target_link_libraries(prefmarl_framework
  PUBLIC Eigen3::Eigen yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE ${HDF5_C_LIBRARIES} Ceres::ceres ${CMAKE_DL_LIBS})
target_compile_definitions(prefmarl_framework PRIVATE
  PREFMARL_PLUGIN_BUILD_DIR="${PREFMARL_PLUGIN_BUILD_DIR}"
  PREFMARL_PLUGIN_INSTALL_DIR="${PREFMARL_PLUGIN_INSTALL_DIR}"
  PREFMARL_VERSION="${PROJECT_VERSION}")
# The MPI communicator (src/mpi) only in a build with MPI; MPI stays private to the framework.
if(PREFMARL_WITH_MPI)
  target_sources(prefmarl_framework PRIVATE src/mpi/mpi_communicator.cpp)
  target_link_libraries(prefmarl_framework PRIVATE MPI::MPI_C)
  target_compile_definitions(prefmarl_framework PRIVATE PREFMARL_WITH_MPI)
endif()
install(TARGETS prefmarl_framework EXPORT prefmarlTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The neural-network core (src/nn): its own library, so that code without networks (evaluators,
# the game) does not link it. Plugins with networks link prefmarl::nn as well.
# The reward-model framework (src/reward: encoding, Bradley-Terry training, the online hook) is
# built into it as well: it is written on the tape. So are the conformance suites (src/conformance,
# conformance.hpp), whose reward-model checks score on a tape. So are the stages of src/stages that
# train or run reward models (fit-reward, finetune, reproduce, active-learn), and those that call
# them (the stages of the commands from their flags, stage_commands.cpp, and `prefmarl sweep`).
file(GLOB PREFMARL_NN_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/nn/*.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/src/reward/*.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/src/conformance/*.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/src/stages/*.cpp")
list(REMOVE_ITEM PREFMARL_NN_SOURCES ${PREFMARL_FRAMEWORK_STAGES})
if(PREFMARL_NN_SOURCES)
  add_library(prefmarl_nn SHARED ${PREFMARL_NN_SOURCES})
  add_library(prefmarl::nn ALIAS prefmarl_nn)
  set_target_properties(prefmarl_nn PROPERTIES OUTPUT_NAME prefmarl_nn VERSION ${PROJECT_VERSION}
                        UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  target_link_libraries(prefmarl_nn PUBLIC prefmarl_framework PRIVATE ${HDF5_C_LIBRARIES})
  target_include_directories(prefmarl_nn PRIVATE ${HDF5_INCLUDE_DIRS})
  # The product kernels rely on a += x * p becoming one fused multiply-add (src/nn/gemm.cpp); their
  # 16-float vectors never cross a function boundary that is not inlined, so GCC's note that such
  # vectors change the calling convention without AVX-512 does not apply.
  set_source_files_properties(src/nn/gemm.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast;-Wno-psabi")
  set_target_properties(prefmarl_nn PROPERTIES EXPORT_NAME nn)
  install(TARGETS prefmarl_nn EXPORT prefmarlTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()

# Package configuration, so out-of-tree plugins can build against the build tree
# (-Dprefmarl_DIR=<build>) or an installed prefmarl (find_package(prefmarl)).
set_target_properties(prefmarl_framework PROPERTIES EXPORT_NAME framework)
include(CMakePackageConfigHelpers)
export(EXPORT prefmarlTargets NAMESPACE prefmarl:: FILE "${CMAKE_BINARY_DIR}/prefmarlTargets.cmake")
configure_file("${PROJECT_SOURCE_DIR}/cmake/prefmarlConfig.cmake.in" "${CMAKE_BINARY_DIR}/prefmarlConfig.cmake" @ONLY)
configure_file("${PROJECT_SOURCE_DIR}/cmake/prefmarl.cmake" "${CMAKE_BINARY_DIR}/prefmarl.cmake" COPYONLY)
install(EXPORT prefmarlTargets NAMESPACE prefmarl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/prefmarl)
install(FILES "${CMAKE_BINARY_DIR}/prefmarlConfig.cmake" "${PROJECT_SOURCE_DIR}/cmake/prefmarl.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/prefmarl)

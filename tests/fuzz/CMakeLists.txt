# Fuzz targets (docs/testing.md): one program per reader of outside input, each with a seed corpus
# in corpus/<name>/. With PREFMARL_BUILD_FUZZERS (clang) they are libFuzzer programs that
# scripts/fuzz.sh runs for a bounded time; in any other build each is linked with replay_main.cpp.
# Either way CTest runs every target once over its committed corpus (fuzz.<name>.corpus), so the
# targets keep building and the inputs that once found a bug keep passing.
set(fuzz_corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
add_library(prefmarl_fuzz_support STATIC fuzz_target.cpp)
target_include_directories(prefmarl_fuzz_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(prefmarl_fuzz_support PUBLIC prefmarl_test_support)
add_custom_target(prefmarl_fuzzers)

if(PREFMARL_BUILD_FUZZERS)
  # Coverage for what the targets read through, so libFuzzer is steered by the parsers' branches
  # (the rest of the build is not instrumented: the suite runs at full sanitizer speed).
  foreach(library prefmarl_framework prefmarl_label_server prefmarl_fuzz_support)
    target_compile_options(${library} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
endif()

# prefmarl_add_fuzz_target(<name> [LIBRARIES ...] [DEPENDS ...]): fuzz_<name> from <name>_fuzz.cpp.
function(prefmarl_add_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "LIBRARIES;DEPENDS" ${ARGN})
  set(target fuzz_${name})
  add_executable(${target} ${name}_fuzz.cpp)
  target_link_libraries(${target} PRIVATE prefmarl_fuzz_support ${ARG_LIBRARIES})
  if(ARG_DEPENDS)
    add_dependencies(${target} ${ARG_DEPENDS})
  endif()
  add_dependencies(prefmarl_fuzzers ${target})
  if(PREFMARL_BUILD_FUZZERS)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    # -runs=0: every corpus input once, then exit.
    add_test(NAME fuzz.${name}.corpus COMMAND ${target} -runs=0 "${fuzz_corpus}/${name}")
  else()
    target_sources(${target} PRIVATE replay_main.cpp)
    add_test(NAME fuzz.${name}.corpus COMMAND ${target} "${fuzz_corpus}/${name}")
  endif()
endfunction()

prefmarl_add_fuzz_target(label_records)
prefmarl_add_fuzz_target(config)
prefmarl_add_fuzz_target(bt_pairs)
prefmarl_add_fuzz_target(episode_file)
# The servers read the episode file of the episode_file corpus and need its environment's and
# criterion's plugins.
prefmarl_add_fuzz_target(label_server LIBRARIES prefmarl_label_server
                         DEPENDS prefmarl_plugin_in_circle prefmarl_plugin_usv_pursuit)
target_compile_definitions(fuzz_label_server PRIVATE PREFMARL_FUZZ_EPISODES="${fuzz_corpus}/episode_file/two_episodes.h5")

prefmarl_add_test(test_fuzz SOURCES label_server_answer_test.cpp findings_test.cpp LIBRARIES prefmarl_label_server)
target_compile_definitions(test_fuzz PRIVATE PREFMARL_FUZZ_CORPUS="${fuzz_corpus}")

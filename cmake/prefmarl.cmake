# prefmarl_add_plugin(<name> SOURCES ...): builds one plugin as a MODULE library named
# prefmarl_<name>.so in the build's plugin folder, linked against the framework only. Only the
# plugin hook is exported (hidden visibility), so two plugins never clash on a symbol.
function(prefmarl_add_plugin name)
  cmake_parse_arguments(ARG "" "OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  set(target prefmarl_plugin_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE prefmarl::framework ${ARG_LIBRARIES})
  if(NOT ARG_OUTPUT_DIRECTORY)
    set(ARG_OUTPUT_DIRECTORY "${PREFMARL_PLUGIN_BUILD_DIR}")
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    OUTPUT_NAME "prefmarl_${name}"
    LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(ARG_OUTPUT_DIRECTORY STREQUAL PREFMARL_PLUGIN_BUILD_DIR)
    install(TARGETS ${target} LIBRARY DESTINATION "${PREFMARL_PLUGIN_INSTALL_DIR}")
    set_property(GLOBAL APPEND PROPERTY PREFMARL_PLUGIN_TARGETS ${target})
  endif()
endfunction()

# Adds every immediate sub-folder of the current source folder that has a CMakeLists.txt, in
# name order, so a new plugin, test folder or benchmark needs no edit elsewhere.
function(prefmarl_add_subdirectories)
  file(GLOB children LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
  list(SORT children)
  foreach(dir IN LISTS children)
    if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
      add_subdirectory("${dir}")
    endif()
  endforeach()
endfunction()

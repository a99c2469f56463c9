# The USV game's vocabulary that more than one plugin speaks: its state fields, pair flag and event
# kinds, and the crash rule of its criteria. A static library of plain functions (no class with type information, so the
# framework keeps the only copy of every interface's), compiled with hidden visibility so that a
# plugin linking it still exports nothing but its hook. Not a plugin: nothing registers from here.
add_library(prefmarl_usv_domain STATIC crash_rule.cpp events.cpp schema.cpp style.cpp)
add_library(prefmarl::usv_domain ALIAS prefmarl_usv_domain)
target_include_directories(prefmarl_usv_domain PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(prefmarl_usv_domain PUBLIC prefmarl_framework)
set_target_properties(prefmarl_usv_domain PROPERTIES
  EXPORT_NAME usv_domain
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# Exported with the framework, so out-of-tree criteria of the game (`prefmarl new-plugin
# evaluator`) link prefmarl::usv_domain.
install(TARGETS prefmarl_usv_domain EXPORT prefmarlTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

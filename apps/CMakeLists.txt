# The prefmarl command-line program: one source file per command (cmd_*.cpp), each registering
# itself with the command table in commands.hpp.
file(GLOB PREFMARL_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/prefmarl/*.cpp")
add_executable(prefmarl_cli ${PREFMARL_CLI_SOURCES})
set_target_properties(prefmarl_cli PROPERTIES OUTPUT_NAME prefmarl)
target_link_libraries(prefmarl_cli PRIVATE prefmarl::framework prefmarl::nn CLI11::CLI11)
add_dependencies(prefmarl_cli prefmarl_all_plugins)
install(TARGETS prefmarl_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

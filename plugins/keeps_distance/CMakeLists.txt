# Beside the spread game (plugins/spread/CMakeLists.txt says why it is a folder of its own).
prefmarl_add_plugin(keeps_distance SOURCES keeps_distance.cpp OUTPUT_DIRECTORY "${PREFMARL_PLUGIN_BUILD_DIR}/spread")
install(TARGETS prefmarl_plugin_keeps_distance LIBRARY DESTINATION "${PREFMARL_PLUGIN_INSTALL_DIR}/spread")

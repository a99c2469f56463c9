# The spread game and its evaluator (plugins/keeps_distance) build into a folder of their own,
# not the default plugin folder: commands that play the only registered environment (rollout,
# evaluate without --env) would otherwise find two. Load them with
# PREFMARL_PLUGIN_PATH=<build>/plugins/spread.
prefmarl_add_plugin(spread SOURCES spread.cpp OUTPUT_DIRECTORY "${PREFMARL_PLUGIN_BUILD_DIR}/spread")
install(TARGETS prefmarl_plugin_spread LIBRARY DESTINATION "${PREFMARL_PLUGIN_INSTALL_DIR}/spread")

# The PPO objective (ppo_objective.hpp): an internal library of the plugin, so that its tests and
# bench_nn run the same code the plugin trains with. Hidden visibility, as the plugin's own code:
# linked into the plugin it exports nothing.
add_library(prefmarl_ippo_objective STATIC ppo_objective.cpp)
target_include_directories(prefmarl_ippo_objective PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(prefmarl_ippo_objective PUBLIC prefmarl::nn)
set_target_properties(prefmarl_ippo_objective PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

prefmarl_add_plugin(ippo SOURCES actor_critic.cpp ippo.cpp plugin.cpp LIBRARIES prefmarl_ippo_objective)

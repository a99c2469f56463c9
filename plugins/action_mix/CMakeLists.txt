prefmarl_add_plugin(action_mix SOURCES action_mix.cpp LIBRARIES prefmarl::reward)

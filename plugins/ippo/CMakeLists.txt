prefmarl_add_plugin(ippo SOURCES actor_critic.cpp ippo.cpp plugin.cpp LIBRARIES prefmarl::nn)

prefmarl_add_plugin(lstm SOURCES lstm.cpp LIBRARIES prefmarl::reward)

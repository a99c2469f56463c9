prefmarl_add_plugin(in_circle SOURCES in_circle.cpp LIBRARIES prefmarl::usv_domain)

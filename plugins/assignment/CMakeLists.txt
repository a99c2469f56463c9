prefmarl_add_plugin(assignment SOURCES assignment.cpp LIBRARIES prefmarl::usv_domain)

prefmarl_add_plugin(crossing SOURCES crossing.cpp LIBRARIES prefmarl::usv_domain)

prefmarl_add_plugin(assignment SOURCES assignment.cpp)

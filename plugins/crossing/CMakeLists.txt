prefmarl_add_plugin(crossing SOURCES crossing.cpp)

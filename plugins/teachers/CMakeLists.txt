prefmarl_add_plugin(teachers SOURCES teachers.cpp)

prefmarl_add_plugin(usv_pursuit SOURCES
  usv_pursuit.cpp
  evaders.cpp
  heuristic.cpp
  plugin.cpp
  LIBRARIES prefmarl::usv_domain)

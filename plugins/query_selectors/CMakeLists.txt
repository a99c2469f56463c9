prefmarl_add_plugin(query_selectors SOURCES query_selectors.cpp scoring.cpp)

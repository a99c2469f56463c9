prefmarl_add_plugin(gnn_gru SOURCES gnn_gru.cpp LIBRARIES prefmarl::reward prefmarl::usv_domain)

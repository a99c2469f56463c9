prefmarl_add_test(test_framework SOURCES
  params_test.cpp
  core_test.cpp
  hdf5_test.cpp
  gae_test.cpp
  plot_test.cpp
  statistics_test.cpp)

prefmarl_add_test(test_cli SOURCES cli_test.cpp)
prefmarl_add_test(test_model_files SOURCES model_file_test.cpp)

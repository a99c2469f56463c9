prefmarl_add_test(test_finetune SOURCES finetune_test.cpp)
target_compile_definitions(test_finetune PRIVATE PREFMARL_FINETUNE_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

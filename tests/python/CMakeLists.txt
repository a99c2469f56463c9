# The Python package's tests (pytest, Debian's python3-pytest), one CTest test per file. Without
# the package (PREFMARL_WITH_PYTHON off) or without pytest there is nothing to run.
if(NOT PREFMARL_WITH_PYTHON)
  return()
endif()
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pytest" RESULT_VARIABLE pytest_missing OUTPUT_QUIET ERROR_QUIET)
if(pytest_missing)
  message(STATUS "prefmarl: pytest not found for ${Python3_EXECUTABLE}: the Python tests are not registered (install python3-pytest)")
  return()
endif()
# For test_install: cmake, the build folder, and where the package and the libraries install.
cmake_path(ABSOLUTE_PATH PREFMARL_PYTHON_INSTALL_DIR BASE_DIRECTORY "${CMAKE_INSTALL_PREFIX}" OUTPUT_VARIABLE python_install_dir)
file(GLOB python_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
foreach(test_file IN LISTS python_tests)
  get_filename_component(test_name "${test_file}" NAME_WE)
  # -p no:cacheprovider: pytest writes no cache into the source tree.
  add_test(NAME python_${test_name}
           COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${test_file}"
           WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  # A file that skips itself whole (test_finetune_torch.py without PyTorch) collects no test, which
  # pytest exits 5 for: CTest reports it skipped.
  set_tests_properties(python_${test_name} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 5 ENVIRONMENT
    "PYTHONPATH=${PREFMARL_PYTHON_BUILD_DIR};PREFMARL_CLI=$<TARGET_FILE:prefmarl_cli>;PREFMARL_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1;PREFMARL_INSTALL=${CMAKE_COMMAND}|${CMAKE_BINARY_DIR}|${python_install_dir}|${CMAKE_INSTALL_FULL_LIBDIR}")
endforeach()

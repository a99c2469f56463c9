prefmarl_add_test(test_label_server SOURCES label_server_test.cpp team_label_io_test.cpp skip_records_test.cpp LIBRARIES prefmarl_label_server)

# The page in headless chromium through Playwright (playwright-core from package-lock.json).
add_test(NAME label_server.browser
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh" "$<TARGET_FILE:prefmarl_cli>"
                 "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(label_server.browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

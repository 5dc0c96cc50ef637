# End-to-end tests run the real `facecap` binary as a child process.
facecap_add_test(cli_test SOURCES cli_test.cpp DEPS facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 600)
add_dependencies(cli_test facecap)
target_compile_definitions(cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
facecap_add_test(acquisition_cli_test SOURCES acquisition_cli_test.cpp
                 DEPS facecap_sim facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 300)
add_dependencies(acquisition_cli_test facecap)
target_compile_definitions(acquisition_cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")

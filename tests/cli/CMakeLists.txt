pelton_add_test(cli_tests SOURCES cli_test.cpp LABELS cli)
target_link_libraries(cli_tests PRIVATE nlohmann_json::nlohmann_json)

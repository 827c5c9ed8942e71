pelton_add_test(cli_tests SOURCES cli_test.cpp LABELS cli)
target_link_libraries(cli_tests PRIVATE nlohmann_json::nlohmann_json)
# The install-tree test installs the build into a temporary prefix.
target_compile_definitions(cli_tests PRIVATE PELTON_CMAKE_COMMAND="${CMAKE_COMMAND}" PELTON_BUILD_DIR="${CMAKE_BINARY_DIR}"
                                             PELTON_DATA_INSTALL_DIR="${CMAKE_INSTALL_DATADIR}/pelton")
# `pelton reference` in 1D, 2D (lattice) and at a run's positions (--at).
pelton_add_test(reference_cli_test SOURCES reference_test.cpp LABELS cli)
target_link_libraries(reference_cli_test PRIVATE nlohmann_json::nlohmann_json)

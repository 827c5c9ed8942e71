# Fixture plugins, each in its own folder so that discovery of one is not disturbed by
# the others; most are broken on purpose.
set(fixture_root "${CMAKE_BINARY_DIR}/tests/fixtures/loading")
set(fixtures "")
function(pelton_loading_fixture name plugin component)
  pelton_add_plugin(pelton_fixture_${name} PLUGIN ${plugin} COMPONENTS ${component}
                    OUTPUT_DIRECTORY "${fixture_root}/${name}" NO_INSTALL
                    SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/fixtures/${name}.cpp")
  set(fixtures ${fixtures} pelton_fixture_${name} PARENT_SCOPE)
endfunction()

pelton_loading_fixture(good fixture-good riemann/fixture-good)
pelton_loading_fixture(duplicate_a fixture-dup-a riemann/fixture-dup)
pelton_loading_fixture(duplicate_b fixture-dup-b riemann/fixture-dup)
pelton_loading_fixture(throwing fixture-throwing riemann/fixture-throwing)
pelton_loading_fixture(mismatch fixture-mismatch riemann/fixture-mismatch)
pelton_loading_fixture(wrong_abi fixture-wrong-abi riemann/fixture-wrong-abi)
pelton_loading_fixture(wrong_fingerprint fixture-wrong-fingerprint riemann/fixture-wrong-fingerprint)
pelton_loading_fixture(wrong_version fixture-wrong-version riemann/fixture-wrong-version)
pelton_loading_fixture(no_entry fixture-no-entry riemann/fixture-no-entry)

pelton_add_test(plugin_loading_tests SOURCES loader_test.cpp lazy_loading_test.cpp)
add_dependencies(plugin_loading_tests ${fixtures})
target_compile_definitions(plugin_loading_tests PRIVATE LOADING_FIXTURES="${fixture_root}")
target_link_libraries(plugin_loading_tests PRIVATE nlohmann_json::nlohmann_json)

# No input may crash Pelton: the hostile scene corpus through the real `pelton check` and
# `pelton run`, the resource checks, and the refusal of plugin folders others can write.
pelton_add_test(hostile_tests
  SOURCES hostile_corpus_test.cpp resources_test.cpp plugin_path_test.cpp
  LABELS hostile)
add_dependencies(hostile_tests pelton_fixture_good)
target_compile_definitions(hostile_tests PRIVATE
  HOSTILE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  HOSTILE_GOOD_FIXTURE_DIR="${CMAKE_BINARY_DIR}/tests/fixtures/loading/good")
# Hostile use at run time (issue: hangs, silent wrong answers, lost results): the run loop
# and its outputs, the command line and its inputs, and the validator's cost and meaning
# checks, each through the real `pelton` binary.
pelton_add_test(hostile_run_tests
  SOURCES run_loop_test.cpp cli_input_test.cpp validation_test.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS hostile)
target_compile_definitions(hostile_run_tests PRIVATE HOSTILE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

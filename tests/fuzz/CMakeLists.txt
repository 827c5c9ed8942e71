# Fuzzing of the scene parser and validator.
#
# The replay test runs in every build: each input under regressions/ (every crash the
# fuzzer ever found, kept after its fix) goes through the same harness as the fuzzer.
pelton_add_test(fuzz_regression_tests SOURCES regression_test.cpp LABELS fuzz)
target_compile_definitions(fuzz_regression_tests PRIVATE
  FUZZ_REGRESSION_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regressions")

# The libFuzzer target itself: clang only, and only on request (.ci/fuzz configures such a
# build, with the core and the plugins instrumented through CMAKE_CXX_FLAGS).
option(PELTON_BUILD_FUZZERS "Build the libFuzzer targets (clang only; see .ci/fuzz)" OFF)
if(PELTON_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PELTON_BUILD_FUZZERS needs clang (libFuzzer); configure with CXX=clang++")
  endif()
  if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
    message(WARNING "PELTON_BUILD_FUZZERS: the core is not instrumented for coverage; "
                    "add -fsanitize=fuzzer-no-link,address,undefined to CMAKE_CXX_FLAGS (.ci/fuzz does)")
  endif()
  add_executable(scene_fuzzer scene_fuzzer.cpp)
  target_link_libraries(scene_fuzzer PRIVATE pelton_core)
  target_compile_options(scene_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(scene_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_compile_definitions(scene_fuzzer PRIVATE PELTON_FUZZ_PLUGIN_DIR="${PELTON_PLUGIN_OUTPUT_DIR}")
  pelton_target_warnings(scene_fuzzer)
  add_dependencies(scene_fuzzer pelton_all_plugins)
endif()

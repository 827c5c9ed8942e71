find_package(GTest REQUIRED)
include(GoogleTest)

# pelton_add_test(<name> SOURCES <files>... [LIBS <targets>...] [LABELS <labels>...])
# One GoogleTest executable; its tests are registered with ctest individually.
function(pelton_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "SOURCES;LIBS;LABELS")
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE pelton_core GTest::gtest GTest::gtest_main ${ARG_LIBS})
  target_include_directories(${name} PRIVATE "${CMAKE_SOURCE_DIR}/tests/support")
  target_compile_definitions(${name} PRIVATE
    PELTON_TEST_PLUGIN_DIR="${PELTON_PLUGIN_OUTPUT_DIR}"
    PELTON_TEST_FIXTURE_DIR="${CMAKE_BINARY_DIR}/tests/fixtures"
    PELTON_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    PELTON_BINARY="$<TARGET_FILE:pelton>")
  pelton_target_warnings(${name})
  # Tests see only the in-tree plugins, whatever the developer's PELTON_PLUGIN_PATH.
  set(props ENVIRONMENT "PELTON_PLUGIN_PATH=")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
  if(ARG_LABELS)
    # gtest_discover_tests passes PROPERTIES through unquoted, so a list of labels would
    # lose all but the first: set them from the discovered test list instead, in a script
    # ctest includes after the discovery's own.
    set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
    file(WRITE "${script}"
         "foreach(t IN LISTS ${name}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABELS}\")\nendforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
  endif()
  add_dependencies(${name} pelton pelton_all_plugins)
endfunction()

# Every tests/<area>/ folder with a CMakeLists.txt.
file(GLOB pelton_test_dirs LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*")
list(SORT pelton_test_dirs)
foreach(dir IN LISTS pelton_test_dirs)
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()

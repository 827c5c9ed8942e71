# Scene files and parameter validation (core/src/params*.cpp, core/src/scene*.cpp).
#
# The tests validate against a fixture plugin of their own (every ParamType, one Checker),
# built into a private folder so that it never appears among the real plugins.
set(config_fixture_dir "${CMAKE_BINARY_DIR}/tests/fixtures/config")
pelton_add_plugin(pelton_test_config_fixture PLUGIN config-fixture
  COMPONENTS solver/test-solver riemann/test-riemann riemann/test-hll kernel/test-kernel
             interpolator/test-interp
  OUTPUT_DIRECTORY "${config_fixture_dir}" NO_INSTALL
  SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/fixture/config_fixture.cpp")

# A block solver of any dimension without a check of its own (its own folder, so that the
# fixture above keeps its component list): the scene loader's region checks speak for it.
pelton_add_plugin(pelton_test_config_block PLUGIN config-block
  COMPONENTS solver/test-block
  OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests/fixtures/config-block" NO_INSTALL
  SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/fixture/block_fixture.cpp")

# A manifest whose library does not exist: loading its component is a PluginError, which
# the validator must turn into a positioned diagnostic.
file(WRITE "${CMAKE_BINARY_DIR}/tests/fixtures/config-broken/libpelton_test_config_missing.so.pelton.toml"
  "plugin = \"config-missing\"\nversion = \"0.1.0\"\nlibrary = \"libpelton_test_config_missing.so\"\n"
  "components = [\"riemann/test-missing\"]\n")

pelton_add_test(config_tests
  SOURCES override_test.cpp params_test.cpp scene_test.cpp scene_dimensions_test.cpp corpus_test.cpp
  LABELS config)
add_dependencies(config_tests pelton_test_config_fixture pelton_test_config_block)
target_compile_definitions(config_tests PRIVATE
  CONFIG_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/bad"
  CONFIG_BROKEN_FIXTURE_DIR="${CMAKE_BINARY_DIR}/tests/fixtures/config-broken"
  CONFIG_BLOCK_FIXTURE_DIR="${CMAKE_BINARY_DIR}/tests/fixtures/config-block")

# The framework's contract tests against every in-tree component, as plugin authors run them.
add_test(NAME pelton_selftest COMMAND pelton selftest)
set_tests_properties(pelton_selftest PROPERTIES ENVIRONMENT "PELTON_PLUGIN_PATH=" LABELS "conformance")

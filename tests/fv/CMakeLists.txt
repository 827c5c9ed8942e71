# Numerics tests compile the solver's sources in (the plugin is a MODULE library); the
# plugin tests go through the registry, scenes and the run loop.
pelton_add_test(fv_numerics_tests
  SOURCES fv_numerics_test.cpp fv_block_test.cpp ${CMAKE_SOURCE_DIR}/plugins/solvers/fv/fv_domain.cpp
  LABELS fv)
target_include_directories(fv_numerics_tests PRIVATE ${CMAKE_SOURCE_DIR}/plugins/solvers/fv)
pelton_add_test(fv_plugin_tests SOURCES fv_plugin_test.cpp LABELS fv)
# Gravity in the FV solver (docs/theory.md §3.7): hydrostatic rest, free fall.
pelton_add_test(fv_gravity_tests
  SOURCES fv_gravity_test.cpp ${CMAKE_SOURCE_DIR}/plugins/solvers/fv/fv_domain.cpp
  LABELS fv)
target_include_directories(fv_gravity_tests PRIVATE ${CMAKE_SOURCE_DIR}/plugins/solvers/fv)

# Exact reference solutions (core/src/exact.cpp: Riemann, simple waves, acoustic pulse,
# Taylor-Green), the Riemann solver plugins
# (plugins/riemann/*) through the registry, and the Riemann conformance checks
# (core/src/conformance_riemann.cpp) against deliberately broken solvers.
pelton_add_test(riemann_exact_tests SOURCES exact_solutions_test.cpp acoustic_pulse_test.cpp LABELS riemann exact)

pelton_add_test(riemann_solver_tests SOURCES riemann_plugins_test.cpp conformance_mutants_test.cpp
                LABELS riemann conformance)
# The broken solvers of the conformance tests are built on the plugins' inline headers.
target_include_directories(riemann_solver_tests PRIVATE "${CMAKE_SOURCE_DIR}/plugins/riemann")
add_dependencies(riemann_solver_tests pelton_riemann_linearized pelton_riemann_exact pelton_riemann_hll
                 pelton_riemann_rusanov pelton_riemann_roe)

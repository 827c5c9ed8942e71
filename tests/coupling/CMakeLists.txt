# Coupling manager (core/src/coupling.cpp) and overlap geometry (pelton/overlap.hpp).
pelton_add_test(coupling_overlap_test SOURCES overlap_test.cpp LABELS coupling unit)
pelton_add_test(coupling_manager_test SOURCES manager_test.cpp LABELS coupling unit)
# Whole stack: Scene -> Simulation -> CouplingManager with the sph-ale and fv plugins.
pelton_add_test(coupling_full_stack_test SOURCES full_stack_test.cpp LABELS coupling regression)

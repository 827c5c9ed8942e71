# Coupling manager (core/src/coupling.cpp) and overlap geometry (pelton/overlap.hpp).
pelton_add_test(coupling_overlap_test SOURCES overlap_test.cpp LABELS coupling unit)
pelton_add_test(coupling_manager_test SOURCES manager_test.cpp LABELS coupling unit)
# Whole stack: Scene -> Simulation -> CouplingManager with the sph-ale and fv plugins.
pelton_add_test(coupling_full_stack_test SOURCES full_stack_test.cpp LABELS coupling regression)
# 2D and 3D through the whole stack (free stream, strip shock tube, conservation); slow
# under the sanitizers, so only in the Release suite.
pelton_add_test(coupling_nd_test SOURCES coupled_nd_test.cpp LABELS coupling regression slow)
# 2D validation (docs/studies.md, "2D validation: Taylor-Green and acoustic pulse"): the
# Taylor-Green vortex at t = L/U at the study's two coarsest resolutions and the acoustic
# pulse's interface reflection; about a minute in Release, so slow.
pelton_add_test(coupling_validation_2d_test SOURCES validation_2d_test.cpp LABELS coupling regression slow)

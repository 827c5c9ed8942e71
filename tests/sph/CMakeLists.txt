# SPH-ALE solver tests. The property and convergence tests compile the solver header
# directly with small test-local kernel and Riemann classes (independent of the other
# plugins); the plugin tests go through the registry, the scene files and Simulation.
set(sph_dir "${CMAKE_SOURCE_DIR}/plugins/solvers/sph_ale")
pelton_add_test(sph_ale_tests SOURCES sph_ale_test.cpp LABELS sph)
target_include_directories(sph_ale_tests PRIVATE "${sph_dir}" "${CMAKE_CURRENT_SOURCE_DIR}")
pelton_add_test(sph_convergence_tests SOURCES sph_convergence_test.cpp LABELS sph)
target_include_directories(sph_convergence_tests PRIVATE "${sph_dir}" "${CMAKE_CURRENT_SOURCE_DIR}")
# Open-boundary buffers (docs/theory.md §2.9): particles created and removed at open faces.
pelton_add_test(sph_open_boundary_tests SOURCES sph_open_boundary_test.cpp LABELS sph)
target_include_directories(sph_open_boundary_tests PRIVATE "${sph_dir}" "${CMAKE_CURRENT_SOURCE_DIR}")
pelton_add_test(sph_plugin_tests SOURCES sph_plugin_test.cpp LABELS sph)
pelton_add_test(parallel_tests SOURCES parallel_test.cpp LABELS sph fv)
# Free surfaces: fluid blocks, walls under gravity, the shipped tanks and the dam break.
pelton_add_test(sph_free_surface_tests SOURCES sph_free_surface_test.cpp LABELS sph)
# Solid obstacles: wall points, tanks and a dam break with obstacles, bad obstacles.
pelton_add_test(sph_obstacle_tests SOURCES sph_obstacle_test.cpp LABELS sph)
# Particle shifting of Lagrangian particles (a transport field: conservation kept).
pelton_add_test(sph_shifting_tests SOURCES sph_shifting_test.cpp LABELS sph)

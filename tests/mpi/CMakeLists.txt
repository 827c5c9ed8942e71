# Distributed runs (docs/adr/0012-distributed-runs.md), built only with MPI: every test runs
# under mpirun with the flags the CI machine needs (root, 2 cores: --allow-run-as-root
# --oversubscribe). Labelled "mpi".
if(NOT PELTON_WITH_MPI)
  return()
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(pelton_mpiexec "${MPIEXEC_EXECUTABLE}")
set(pelton_mpiexec_flags "--allow-run-as-root --oversubscribe")
# OpenMPI in containers: no cross-memory attach (ptrace is often forbidden); OpenMPI's own
# allocations are not ours to leak-check under AddressSanitizer; ranks yield when idle, as
# more ranks than cores need.
set(pelton_mpi_env "PELTON_PLUGIN_PATH=" "OMPI_MCA_btl_vader_single_copy_mechanism=none" "OMPI_MCA_mpi_yield_when_idle=1"
                   "ASAN_OPTIONS=detect_leaks=0" "OMP_NUM_THREADS=1")

add_executable(communicator_mpi_test communicator_mpi_test.cpp)
target_link_libraries(communicator_mpi_test PRIVATE pelton_core)
pelton_target_warnings(communicator_mpi_test)
foreach(np 1 2 3 4)
  add_test(NAME mpi.communicator.np${np}
           COMMAND ${pelton_mpiexec} --allow-run-as-root --oversubscribe -np ${np} $<TARGET_FILE:communicator_mpi_test>)
  set_tests_properties(mpi.communicator.np${np} PROPERTIES LABELS mpi ENVIRONMENT "${pelton_mpi_env}" TIMEOUT 120
                       RUN_SERIAL TRUE)
endforeach()

set(driver "${CMAKE_CURRENT_SOURCE_DIR}/rank_independence.py")
function(pelton_mpi_test name)
  add_test(NAME mpi.${name}
           COMMAND ${Python3_EXECUTABLE} ${driver} --pelton $<TARGET_FILE:pelton> --mpiexec ${pelton_mpiexec}
                   --mpiexec-flags ${pelton_mpiexec_flags} ${ARGN})
  # Alone: ranks beyond the cores wait for each other at every collective, and with other
  # tests beside them each wait is a scheduler time slice.
  set_tests_properties(mpi.${name} PROPERTIES LABELS mpi ENVIRONMENT "${pelton_mpi_env}" TIMEOUT 600 RUN_SERIAL TRUE)
endfunction()

set(scenes "${PROJECT_SOURCE_DIR}/share/scenes")
set(own "${CMAKE_CURRENT_SOURCE_DIR}/scenes")
# The same bits as one rank, on 2, 3 and 4 ranks.
pelton_mpi_test(fv_1d_shock_tube_is_rank_independent --scene ${scenes}/shock_tube_fv.toml)
pelton_mpi_test(fv_2d_shock_tube_is_rank_independent --scene ${scenes}/shock_tube_2d_fv.toml)
pelton_mpi_test(fv_2d_taylor_green_periodic_cuts_are_rank_independent --scene ${scenes}/taylor_green_2d_fv.toml)
pelton_mpi_test(fv_2d_hydrostatic_tank_with_gravity_is_rank_independent --scene ${scenes}/hydrostatic_tank_fv_2d.toml)
pelton_mpi_test(fv_2d_region_graded_with_gravity_is_rank_independent --scene ${own}/fv_2d_region.toml)
pelton_mpi_test(fv_3d_graded_oblique_shock_is_rank_independent --scene ${own}/fv_3d_graded.toml)
# A numerical failure on one rank (the low-density right half sits on the upper ranks)
# stops every rank with the serial run's diagnostic, failed_state.csv and rolled-back final.csv.
pelton_mpi_test(fv_failure_on_one_rank_stops_every_rank_as_in_serial --scene ${scenes}/shock_tube_2d_fv.toml
                --set "initial.right={rho=5.0,u=0.0}")
# What a distributed run refuses, on every rank count, with exit 2 and the reason.
pelton_mpi_test(sph_ale_scene_is_refused_with_a_reason --scene ${scenes}/shock_tube_sph.toml --ranks 2,3
                --expect-exit 2 --expect-text "SPH-ALE particles on several ranks")
pelton_mpi_test(block_too_small_for_the_ranks_is_refused --scene ${scenes}/shock_tube_fv.toml --set domains.fv.cells=7
                --ranks 4 --expect-exit 2 --expect-text "cannot be cut into 4 pieces")
# Checkpoints hold the one-rank layout: written on 4 ranks, restarted on 1, 2 and 3.
pelton_mpi_test(checkpoint_on_4_ranks_restarts_on_1_2_3_bit_for_bit --scene ${scenes}/taylor_green_2d_fv.toml
                --checkpoint-every 0.1 --ranks 4,2,3)
# A stop (SIGTERM to mpirun) ends every rank at one step boundary with a checkpoint.
pelton_mpi_test(sigterm_stops_every_rank_with_a_checkpoint_that_restarts_anywhere
                --scene ${scenes}/taylor_green_2d_fv.toml --set run.end_time=5.0 --stop-after 1.0 --ranks 3,2)
pelton_mpi_test(vtk_output_is_refused_with_a_reason --scene ${scenes}/shock_tube_fv.toml
                --set output.vtk=true --ranks 2 --expect-exit 2 --expect-text "output.vtk")
# A one-rank checkpoint (the same layout) restarts on 3 ranks.
pelton_mpi_test(checkpoint_on_1_rank_restarts_on_3_bit_for_bit --scene ${scenes}/shock_tube_2d_fv.toml
                --checkpoint-every 4e-6 --ranks 1,3)
# --explain builds every rank's piece (the construction is collective) and rank 0 reports.
pelton_mpi_test(explain_reports_rank_0s_piece_without_leaving_a_rank_waiting --scene ${scenes}/shock_tube_2d_fv.toml
                --run-arg=--explain --ranks 3 --expect-exit 0 --expect-text "the points and memory below are rank 0's piece")

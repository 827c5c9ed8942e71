# The core's point layer (core/include/pelton/layer/) and the communicator: searches against
# brute force, the pair order, the ordered scatter on 1 to 4 threads, serial reductions.
pelton_add_test(layer_tests SOURCES cell_grid_test.cpp pair_loop_test.cpp point_set_test.cpp communicator_test.cpp
                cartesian_piece_test.cpp
                LABELS layer)

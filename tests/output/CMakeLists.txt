# Output files: the VTK XML writer byte by byte, and runs with [output] vtk = true whose
# files VTK's own Python readers (Debian python3-vtk9) read back and compare with the CSVs.
pelton_add_test(output_tests SOURCES vtk_writer_test.cpp vtk_run_test.cpp sample_pieces_test.cpp probes_test.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS output)
target_compile_definitions(output_tests PRIVATE OUTPUT_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

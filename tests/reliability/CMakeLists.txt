# Checkpoint/restart (bit-identical), interruption by signals, run.max_steps on FV sub-cycles.
pelton_add_test(checkpoint_tests SOURCES checkpoint_test.cpp LABELS reliability)
pelton_add_test(interrupt_tests SOURCES interrupt_test.cpp LABELS reliability)
target_link_libraries(interrupt_tests PRIVATE nlohmann_json::nlohmann_json)

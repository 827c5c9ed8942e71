pelton_add_test(study_test SOURCES study_test.cpp LABELS study)
pelton_add_test(study_outcomes_test SOURCES study_outcomes_test.cpp LABELS study)
# The whole stability suite (share/studies/stability.toml, ~350 runs, ~25 s): not under the
# sanitizers (`-LE slow`).
pelton_add_test(stability_study_test SOURCES stability_study_test.cpp LABELS stability slow)

pelton_add_test(study_test SOURCES study_test.cpp LABELS study)
pelton_add_test(study_outcomes_test SOURCES study_outcomes_test.cpp LABELS study stability)
# The whole stability suite (share/studies/stability.toml, ~340 runs): not in quick runs.
pelton_add_test(stability_study_test SOURCES stability_study_test.cpp LABELS stability slow)

pelton_add_test(study_test SOURCES study_test.cpp LABELS study)

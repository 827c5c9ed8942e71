# A few stability scenes through the `pelton` binary, in the default suite. The whole
# stability study (share/studies/stability.toml) is tests/study/stability_study_test.cpp,
# labelled stability and slow.
pelton_add_test(stability_test SOURCES stability_test.cpp LABELS stability)

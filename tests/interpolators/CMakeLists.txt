# Interpolator plugins (plugins/interpolators/*) through the registry, and the
# interpolator conformance checks (core/src/conformance_interpolator.cpp).
pelton_add_test(interpolator_tests SOURCES interpolator_test.cpp LABELS interpolators conformance)
add_dependencies(interpolator_tests pelton_interpolators_shepard pelton_interpolators_mls
                 pelton_kernels_splines pelton_kernels_wendland)

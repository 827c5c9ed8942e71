# Kernel plugins (plugins/kernels/*) through the registry, and the kernel conformance
# checks (core/src/conformance_kernel.cpp).
pelton_add_test(kernel_tests SOURCES kernel_test.cpp LABELS kernels conformance)
add_dependencies(kernel_tests pelton_kernels_splines pelton_kernels_wendland)

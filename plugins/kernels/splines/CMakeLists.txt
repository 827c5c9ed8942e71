pelton_add_plugin(pelton_kernels_splines PLUGIN splines
  COMPONENTS kernel/cubic-spline kernel/quintic-spline
  SOURCES splines_plugin.cpp)

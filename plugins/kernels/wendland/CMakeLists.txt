pelton_add_plugin(pelton_kernels_wendland PLUGIN wendland
  COMPONENTS kernel/wendland-c2 kernel/wendland-c4
  SOURCES wendland_plugin.cpp)

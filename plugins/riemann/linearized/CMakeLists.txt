pelton_add_plugin(pelton_riemann_linearized PLUGIN linearized SIMD
  COMPONENTS riemann/linearized
  SOURCES linearized_plugin.cpp)

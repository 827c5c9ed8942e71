pelton_add_plugin(pelton_riemann_rusanov PLUGIN rusanov
  COMPONENTS riemann/rusanov
  SOURCES rusanov_plugin.cpp)

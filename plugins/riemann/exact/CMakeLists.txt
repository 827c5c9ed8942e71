pelton_add_plugin(pelton_riemann_exact PLUGIN exact
  COMPONENTS riemann/exact
  SOURCES exact_plugin.cpp)

pelton_add_plugin(pelton_riemann_roe PLUGIN roe
  COMPONENTS riemann/roe
  SOURCES roe_plugin.cpp)

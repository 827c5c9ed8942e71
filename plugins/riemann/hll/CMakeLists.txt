pelton_add_plugin(pelton_riemann_hll PLUGIN hll
  COMPONENTS riemann/hll
  SOURCES hll_plugin.cpp)

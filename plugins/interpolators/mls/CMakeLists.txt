pelton_add_plugin(pelton_interpolators_mls PLUGIN mls
  COMPONENTS interpolator/mls
  SOURCES mls.cpp mls_plugin.cpp)

pelton_add_plugin(pelton_interpolators_shepard PLUGIN shepard
  COMPONENTS interpolator/shepard
  SOURCES shepard.cpp shepard_plugin.cpp)

# Shares the source cell list with the shepard plugin (header only).
pelton_add_plugin(pelton_interpolators_mls PLUGIN mls
  COMPONENTS interpolator/mls
  SOURCES mls.cpp mls_plugin.cpp)
target_include_directories(pelton_interpolators_mls PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../shepard")

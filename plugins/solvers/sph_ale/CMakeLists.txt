pelton_add_plugin(pelton_solver_sph_ale PLUGIN sph-ale SIMD COMPONENTS solver/sph-ale
                  SOURCES sph_ale_plugin.cpp)

pelton_add_plugin(pelton_solver_fv PLUGIN fv COMPONENTS solver/fv
                  SOURCES fv_domain.cpp fv_plugin.cpp)

add_executable(pelton main.cpp study_command.cpp explain.cpp)
target_link_libraries(pelton PRIVATE pelton_core CLI11::CLI11)
pelton_target_warnings(pelton)
install(TARGETS pelton RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_subdirectory(pelton)

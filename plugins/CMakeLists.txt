# Every plugins/<category>/<plugin>/ folder with a CMakeLists.txt is one plugin library.
file(GLOB pelton_plugin_dirs LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*/*")
list(SORT pelton_plugin_dirs)
foreach(dir IN LISTS pelton_plugin_dirs)
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()

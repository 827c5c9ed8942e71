# Installed CMake package: find_package(Pelton) gives Pelton::core and pelton_add_plugin().
include(CMakePackageConfigHelpers)
set(PELTON_DATA_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/pelton")
if(CMAKE_BUILD_TYPE)
  set(PELTON_PACKAGE_BUILD_TYPE "${CMAKE_BUILD_TYPE}")
else()
  set(PELTON_PACKAGE_BUILD_TYPE Release)
endif()
set(PELTON_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/Pelton")
install(EXPORT PeltonTargets NAMESPACE Pelton:: DESTINATION "${PELTON_CMAKE_INSTALL_DIR}")
configure_package_config_file("${CMAKE_CURRENT_LIST_DIR}/PeltonConfig.cmake.in"
  "${CMAKE_BINARY_DIR}/PeltonConfig.cmake" INSTALL_DESTINATION "${PELTON_CMAKE_INSTALL_DIR}"
  PATH_VARS PELTON_PLUGIN_INSTALL_DIR PELTON_DATA_INSTALL_DIR)
write_basic_package_version_file("${CMAKE_BINARY_DIR}/PeltonConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES "${CMAKE_BINARY_DIR}/PeltonConfig.cmake" "${CMAKE_BINARY_DIR}/PeltonConfigVersion.cmake"
              "${CMAKE_CURRENT_LIST_DIR}/PeltonPlugin.cmake"
        DESTINATION "${PELTON_CMAKE_INSTALL_DIR}")

# libpelton_core: registry, plugin loader, scene/schema, EOS, exact solutions, time
# integration, coupling manager, run loop, output. Shared, so that the host and every
# plugin use one spdlog registry and one copy of the core's state.
file(GLOB PELTON_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
list(APPEND PELTON_CORE_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/src/layer/cartesian_block.cpp")
add_library(pelton_core SHARED ${PELTON_CORE_SOURCES})
add_library(Pelton::core ALIAS pelton_core)
target_include_directories(pelton_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pelton_core
  PUBLIC Eigen3::Eigen spdlog::spdlog fmt::fmt OpenMP::OpenMP_CXX
  PRIVATE Boost::filesystem Boost::headers tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_compile_definitions(pelton_core PRIVATE PELTON_BUILDING_CORE PELTON_PLUGIN_INSTALL_DIR="${PELTON_PLUGIN_INSTALL_DIR}"
                                               PELTON_DATA_INSTALL_DIR="${CMAKE_INSTALL_DATADIR}/pelton")
set_target_properties(pelton_core PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                              EXPORT_NAME core OUTPUT_NAME pelton_core)
pelton_target_warnings(pelton_core)
if(PELTON_WITH_MPI)
  target_link_libraries(pelton_core PRIVATE MPI::MPI_CXX)
  set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/src/mpi.cpp" PROPERTIES COMPILE_DEFINITIONS PELTON_WITH_MPI)
endif()

install(TARGETS pelton_core EXPORT PeltonTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pelton DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The plot scripts in the build tree where an install puts them (<prefix>/share/pelton/plot),
# so that a built pelton finds them next to itself as an installed one does (core/src/study.cpp).
file(GLOB pelton_plot_scripts CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/share/plot/*.py")
foreach(script IN LISTS pelton_plot_scripts)
  get_filename_component(name "${script}" NAME)
  configure_file("${script}" "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/pelton/plot/${name}" COPYONLY)
endforeach()
# The reference data the plot scripts read beside them (../data, e.g. the dam-break fronts).
file(GLOB pelton_data_files CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/share/data/*")
foreach(data IN LISTS pelton_data_files)
  get_filename_component(name "${data}" NAME)
  configure_file("${data}" "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/pelton/data/${name}" COPYONLY)
endforeach()

cmake_minimum_required(VERSION 3.25)
project(Pelton VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Coupled SPH-ALE / finite-volume flow simulation framework")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PELTON_WERROR "Treat warnings as errors on Pelton's own code" ON)
option(PELTON_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PELTON_BUILD_TESTS "Build the test suite" ON)
option(PELTON_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
# Distributed runs (docs/adr/0012-distributed-runs.md): AUTO builds them when MPI is found,
# ON requires it, OFF leaves it out (a build without MPI runs every serial test).
set(PELTON_MPI AUTO CACHE STRING "Build distributed runs with MPI: AUTO, ON or OFF")
set_property(CACHE PELTON_MPI PROPERTY STRINGS AUTO ON OFF)

include(GNUInstallDirs)

# One version: project() above and PELTON_VERSION_STRING (compiled into pelton and stamped
# on summaries and checkpoints) must agree.
file(STRINGS core/include/pelton/version.hpp pelton_version_line REGEX "^#define PELTON_VERSION_STRING ")
if(NOT pelton_version_line STREQUAL "#define PELTON_VERSION_STRING \"${PROJECT_VERSION}\"")
  message(FATAL_ERROR "core/include/pelton/version.hpp says '${pelton_version_line}' but project() says "
                      "VERSION ${PROJECT_VERSION}: change both")
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 2 REQUIRED CONFIG)
set(PELTON_WITH_MPI OFF)
set(MPI_CXX_SKIP_MPICXX ON)  # the C API from C++: no deprecated C++ bindings
if(NOT PELTON_MPI STREQUAL "OFF")
  if(PELTON_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
  else()
    find_package(MPI COMPONENTS CXX)
  endif()
  if(MPI_CXX_FOUND)
    set(PELTON_WITH_MPI ON)
  endif()
endif()
message(STATUS "Pelton: distributed runs (MPI): ${PELTON_WITH_MPI}")

# Build tree mirrors the install tree, so the binary finds its plugins the same way in
# both: <prefix>/bin/pelton and <prefix>/lib/pelton/plugins/*.so
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(PELTON_PLUGIN_OUTPUT_DIR "${CMAKE_BINARY_DIR}/lib/pelton/plugins")
set(PELTON_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/pelton/plugins")
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

include(PeltonWarnings)
include(PeltonPlugin)

add_custom_target(pelton_all_plugins)
add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(apps)

if(PELTON_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PELTON_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

include(PeltonPackage)

# Scenes, studies and plotting scripts, so an installed pelton can run the seed cases; the
# plugin template and the vectorised Riemann batch that docs/plugin-guide.md points to.
install(DIRECTORY share/scenes share/studies share/plot share/templates share/data DESTINATION ${CMAKE_INSTALL_DATADIR}/pelton)
install(FILES plugins/riemann/linearized/linearized.hpp plugins/riemann/linearized/linearized_plugin.cpp
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pelton/examples/linearized)

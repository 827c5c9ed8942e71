# Copy this folder anywhere, then:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<pelton install prefix>
#   cmake --build build
#   PELTON_PLUGIN_PATH=$PWD/build/plugins pelton selftest two-rarefaction
cmake_minimum_required(VERSION 3.25)
project(two_rarefaction_plugin VERSION 1.0.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Pelton 0.1 REQUIRED)

# Builds libtwo_rarefaction.so and its manifest into ${CMAKE_BINARY_DIR}/plugins.
pelton_add_plugin(two_rarefaction
  PLUGIN two-rarefaction
  VERSION ${PROJECT_VERSION}
  COMPONENTS riemann/two-rarefaction
  SOURCES two_rarefaction.cpp)
target_compile_options(two_rarefaction PRIVATE -Wall -Wextra -Werror)

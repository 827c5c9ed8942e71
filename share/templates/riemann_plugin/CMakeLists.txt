# Copy this folder anywhere, then (see README.md here):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<pelton install prefix>
#   cmake --build build
#   PELTON_PLUGIN_PATH=$PWD/build/plugins pelton selftest two-rarefaction
# Without -DCMAKE_BUILD_TYPE the plugin is built with the build type Pelton was built with.
cmake_minimum_required(VERSION 3.25)
# The version here is the plugin's one version: pelton_add_plugin() writes it into the
# manifest and compiles it into the library (PELTON_PLUGIN reads it there).
project(two_rarefaction_plugin VERSION 1.0.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Pelton 0.1 REQUIRED)

# Builds libtwo_rarefaction.so and its manifest into ${CMAKE_BINARY_DIR}/plugins;
# `cmake --install build --prefix P` puts both in P/lib/pelton/plugins.
pelton_add_plugin(two_rarefaction
  PLUGIN two-rarefaction
  COMPONENTS riemann/two-rarefaction
  SOURCES two_rarefaction.cpp)
target_compile_options(two_rarefaction PRIVATE -Wall -Wextra -Werror)

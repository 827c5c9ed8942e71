# pelton_add_plugin(<target> PLUGIN <name> COMPONENTS <category>/<name>... SOURCES <files>...
#                   [OUTPUT_DIRECTORY <dir>] [NO_INSTALL] [SIMD])
#
# SIMD compiles the plugin with -fno-trapping-math, which vectorised batch loops need
# (see pelton/simd.hpp).
#
# Builds a plugin shared library and writes its discovery manifest
# `<library file>.pelton.toml` next to it. The core reads manifests to know which library
# provides which component, so it never has to dlopen a library it does not need. The
# loader checks that the library registers exactly the components listed here.
#
# Used in-tree and, through find_package(Pelton), by out-of-tree plugins.
#
# `cmake --install` puts the library and its manifest in PELTON_PLUGIN_INSTALL_DIR, a path
# relative to the install prefix (default lib/pelton/plugins, or the platform's libdir), so
# `--prefix` and DESTDIR apply. Installed into Pelton's own prefix, pelton finds the plugin
# by itself; anywhere else, add that folder to PELTON_PLUGIN_PATH.
include(GNUInstallDirs)
if(NOT DEFINED PELTON_PLUGIN_INSTALL_DIR)
  set(PELTON_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/pelton/plugins" CACHE STRING
      "Where cmake --install puts Pelton plugins, relative to the install prefix")
endif()
if(IS_ABSOLUTE "${PELTON_PLUGIN_INSTALL_DIR}")
  message(FATAL_ERROR "PELTON_PLUGIN_INSTALL_DIR (${PELTON_PLUGIN_INSTALL_DIR}) must be relative to the install "
                      "prefix, so that --prefix and DESTDIR apply; choose the prefix with cmake --install --prefix")
endif()

function(pelton_add_plugin target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "NO_INSTALL;SIMD" "PLUGIN;OUTPUT_DIRECTORY;VERSION" "COMPONENTS;SOURCES")
  if(NOT ARG_PLUGIN)
    set(ARG_PLUGIN ${target})
  endif()
  if(NOT ARG_VERSION)
    set(ARG_VERSION "${PROJECT_VERSION}")
  endif()
  # One source for the version: this string goes into the manifest and, as
  # PELTON_PLUGIN_VERSION, into the library (PELTON_PLUGIN(fn) reads it there).
  if(ARG_VERSION STREQUAL "")
    message(FATAL_ERROR "pelton_add_plugin(${target}): the plugin has no version: give the project one "
                        "(project(<name> VERSION 1.0.0 LANGUAGES CXX)) or pass VERSION 1.0.0 to pelton_add_plugin()")
  endif()
  if(NOT ARG_VERSION MATCHES "^[0-9]+(\\.[0-9]+)*([-+][0-9A-Za-z.-]+)?$")
    message(FATAL_ERROR "pelton_add_plugin(${target}): VERSION '${ARG_VERSION}' is not a version number "
                        "(valid: digits separated by dots, e.g. 1.0.0, optionally -suffix)")
  endif()
  if(NOT ARG_PLUGIN MATCHES "^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    message(FATAL_ERROR "pelton_add_plugin(${target}): PLUGIN '${ARG_PLUGIN}' must be letters, digits, '-', '_' or '.'")
  endif()
  if(NOT ARG_COMPONENTS)
    message(FATAL_ERROR "pelton_add_plugin(${target}): COMPONENTS is required")
  endif()
  if(NOT ARG_OUTPUT_DIRECTORY)
    if(DEFINED PELTON_PLUGIN_OUTPUT_DIR)
      set(ARG_OUTPUT_DIRECTORY "${PELTON_PLUGIN_OUTPUT_DIR}")
    else()
      set(ARG_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/plugins")
    endif()
  endif()

  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET pelton_core)
    target_link_libraries(${target} PRIVATE pelton_core)
    pelton_target_warnings(${target})
    set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
    if(TARGET pelton_all_plugins)
      add_dependencies(pelton_all_plugins ${target})
    endif()
  else()
    target_link_libraries(${target} PRIVATE Pelton::core)
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_compile_definitions(${target} PRIVATE PELTON_PLUGIN_NAME="${ARG_PLUGIN}" PELTON_PLUGIN_VERSION="${ARG_VERSION}")
  # SIMD: loops written to vectorise (pelton/simd.hpp) need GCC to speculate floating-point
  # operations out of branches, which it does only without trapping math. Results do not
  # change (no reassociation, no contraction); Pelton never unmasks FP traps.
  if(ARG_SIMD AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -fno-trapping-math)
  endif()

  set(list "")
  foreach(c IN LISTS ARG_COMPONENTS)
    if(NOT c MATCHES "^(solver|kernel|riemann|interpolator)/[a-z0-9][a-z0-9-]*$")
      message(FATAL_ERROR "pelton_add_plugin(${target}): component '${c}' must be <category>/<kebab-name> with category solver, kernel, riemann or interpolator")
    endif()
    string(APPEND list "  \"${c}\",\n")
  endforeach()
  file(GENERATE OUTPUT "${ARG_OUTPUT_DIRECTORY}/$<TARGET_FILE_NAME:${target}>.pelton.toml"
       CONTENT "# Written by pelton_add_plugin(); read by the Pelton plugin registry.\nplugin = \"${ARG_PLUGIN}\"\nversion = \"${ARG_VERSION}\"\nlibrary = \"$<TARGET_FILE_NAME:${target}>\"\ncomponents = [\n${list}]\n")
  if(NOT ARG_NO_INSTALL)
    # A relative destination: under CMAKE_INSTALL_PREFIX (--prefix) and DESTDIR.
    install(TARGETS ${target} LIBRARY DESTINATION "${PELTON_PLUGIN_INSTALL_DIR}")
    install(FILES "${ARG_OUTPUT_DIRECTORY}/$<TARGET_FILE_NAME:${target}>.pelton.toml"
            DESTINATION "${PELTON_PLUGIN_INSTALL_DIR}")
  endif()
endfunction()

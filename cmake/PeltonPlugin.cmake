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
function(pelton_add_plugin target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "NO_INSTALL;SIMD" "PLUGIN;OUTPUT_DIRECTORY;VERSION" "COMPONENTS;SOURCES")
  if(NOT ARG_PLUGIN)
    set(ARG_PLUGIN ${target})
  endif()
  if(NOT ARG_VERSION)
    set(ARG_VERSION "${PROJECT_VERSION}")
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
  target_compile_definitions(${target} PRIVATE PELTON_PLUGIN_NAME="${ARG_PLUGIN}")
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
    if(DEFINED PELTON_PLUGIN_INSTALL_DIR)
      set(dest "${PELTON_PLUGIN_INSTALL_DIR}")
    else()
      set(dest "${CMAKE_INSTALL_LIBDIR}/pelton/plugins")
    endif()
    install(TARGETS ${target} LIBRARY DESTINATION "${dest}")
    install(FILES "${ARG_OUTPUT_DIRECTORY}/$<TARGET_FILE_NAME:${target}>.pelton.toml" DESTINATION "${dest}")
  endif()
endfunction()

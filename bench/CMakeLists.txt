# Google Benchmark programs (PELTON_BUILD_BENCHMARKS=ON). They load the plugins of this
# build tree through pelton::Registry, so the plugin boundary is part of what they measure.
# Not registered with CTest: run them by hand (docs/performance.md), or `bench_smoke`,
# which runs each program once on its smallest sizes so that they keep compiling and running.
find_package(benchmark REQUIRED)

set(PELTON_BENCHMARKS bench_dispatch bench_solvers bench_memory)
foreach(b IN LISTS PELTON_BENCHMARKS)
  add_executable(${b} ${b}.cpp)
  target_link_libraries(${b} PRIVATE pelton_core benchmark::benchmark)
  target_compile_definitions(${b} PRIVATE
    PELTON_BENCH_PLUGIN_DIR="${PELTON_PLUGIN_OUTPUT_DIR}"
    PELTON_BENCH_SCENE_DIR="${CMAKE_SOURCE_DIR}/share/scenes")
  pelton_target_warnings(${b})
  add_dependencies(${b} pelton_all_plugins)
endforeach()
# bench_dispatch compiles the solvers' header-only fluxes inline, to compare with the plugins.
target_include_directories(bench_dispatch PRIVATE "${CMAKE_SOURCE_DIR}/plugins")

add_custom_target(bench_smoke
  COMMAND bench_dispatch --benchmark_min_time=0.01 "--benchmark_filter=/n:1000$"
  COMMAND bench_solvers --benchmark_min_time=0.01 "--benchmark_filter=:10000$|coupled"
  COMMAND bench_memory "--benchmark_filter=memory/sph(-run)?/particles:100000/"
  DEPENDS ${PELTON_BENCHMARKS} pelton_all_plugins
  WORKING_DIRECTORY "${CMAKE_BINARY_DIR}"
  COMMENT "Running each benchmark program once on its smallest sizes"
  USES_TERMINAL
  VERBATIM)

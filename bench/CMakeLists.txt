# Latency and throughput benchmarks (Google Benchmark). Each program ends its output with
# `figure <name> <value> <unit>` lines.
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)

# ehlc_bench(<name> <figure lines> LIBS ... [ARGS ...]): the program and a ctest that checks
# its figure lines.
function(ehlc_bench name figures)
  cmake_parse_arguments(B "" "" "LIBS;ARGS" ${ARGN})
  add_executable(ehlc_bench_${name} bench_${name}.cpp)
  target_link_libraries(ehlc_bench_${name} PRIVATE ${B_LIBS} ehlc::build_flags)
  if(EHLC_BUILD_TESTS)
    add_test(NAME bench.${name}.FigureLines
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_figures.sh $<TARGET_FILE:ehlc_bench_${name}> ${figures} ${B_ARGS})
  endif()
endfunction()

ehlc_bench(engine 5 LIBS ehlc::fuzzy benchmark::benchmark PkgConfig::FUZZYLITE)
ehlc_bench(plant 4 LIBS ehlc::plant ehlc::control benchmark::benchmark)
ehlc_bench(rt 5 LIBS ehlc::rt ehlc::training benchmark::benchmark)
ehlc_bench(loop_jitter 6 LIBS ehlc::io ARGS --seconds 0.3)
# The DDS round trip of three controller designs against `ehlc plant-node` processes, beside
# ddsperf (cyclonedds-tools); the heap and lock counts come from the test support's interposed
# allocator and mutex lock, linked into this program.
ehlc_bench(dds 12 LIBS ehlc::io ARGS --seconds 1)
target_sources(ehlc_bench_dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/alloc_guard.cpp)
target_include_directories(ehlc_bench_dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(ehlc_bench_dds PRIVATE EHLC_PROGRAM="$<TARGET_FILE:ehlc>")
add_dependencies(ehlc_bench_dds ehlc)

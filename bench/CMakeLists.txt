# Latency and throughput benchmarks (Google Benchmark). Each program ends its output with
# `figure <name> <value> <unit>` lines.
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)

# ehlc_bench(<name> <figure lines> LIBS ... [ARGS ...] [NO_TEST]): the program and a ctest that
# checks its figure lines (NO_TEST: a test of its own checks them, below).
function(ehlc_bench name figures)
  cmake_parse_arguments(B "NO_TEST" "" "LIBS;ARGS" ${ARGN})
  add_executable(ehlc_bench_${name} bench_${name}.cpp)
  target_link_libraries(ehlc_bench_${name} PRIVATE ${B_LIBS} ehlc::build_flags)
  if(EHLC_BUILD_TESTS AND NOT B_NO_TEST)
    add_test(NAME bench.${name}.FigureLines
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_figures.sh $<TARGET_FILE:ehlc_bench_${name}> ${figures} ${B_ARGS})
  endif()
endfunction()

ehlc_bench(engine 8 LIBS ehlc::fuzzy benchmark::benchmark PkgConfig::FUZZYLITE)
ehlc_bench(plant 5 LIBS ehlc::plant ehlc::control benchmark::benchmark)
ehlc_bench(rt 18 LIBS ehlc::rt ehlc::training ehlc::io benchmark::benchmark)
# The fast loop's wake-up latency beside cyclictest's, interleaved, quiet and under stress-ng
# (io/tools/latency_bench.h), the same command as `ehlc bench latency`. Its one test is the smoke run
# of `ehlc bench latency` (latency_smoke.py: the 12 figure lines, the block sizes, the JSON and
# the PNG; the figures themselves are not judged): 8 blocks of 10 s, the most CI affords, run
# alone (RUN_SERIAL: the timing is the point), release only (a sanitizer's timing is its own).
find_package(CLI11 REQUIRED)
ehlc_bench(latency 12 LIBS ehlc::io CLI11::CLI11 NO_TEST)
target_include_directories(ehlc_bench_latency PRIVATE ${PROJECT_SOURCE_DIR}/io/cli)  # cli/latency_bench_cli.h, with CLI11
target_compile_definitions(ehlc_bench_latency PRIVATE EHLC_PLOT_DIR="${PROJECT_SOURCE_DIR}/io/plots"
                                                   EHLC_PROGRAM="$<TARGET_FILE:ehlc>")
add_dependencies(ehlc_bench_latency ehlc)
if(EHLC_BUILD_TESTS AND EHLC_SANITIZE STREQUAL "")
  find_program(EHLC_BENCH_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
  add_test(NAME bench.latency.Smoke
           COMMAND ${EHLC_BENCH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/latency_smoke.py $<TARGET_FILE:ehlc>
                   $<TARGET_FILE:ehlc_bench_latency> 78)  # its DDS domain (tests/CMakeLists.txt's table)
  set_tests_properties(bench.latency.Smoke PROPERTIES RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
# The service for a simulated week in process (bench/bench_service.cpp, 13 to 25 minutes here:
# `build/release/bench/ehlc_bench_service`); its figure lines checked on a simulated 0.02 day.
ehlc_bench(service 11 LIBS ehlc::io ARGS --days 0.02 --out ${CMAKE_CURRENT_BINARY_DIR}/service-figure-lines)
target_compile_definitions(ehlc_bench_service PRIVATE EHLC_PLOT_DIR="${PROJECT_SOURCE_DIR}/io/plots")
# The DDS round trip of controller designs (ours on arrival and at the fixed phase, the designs it
# replaced, shared memory with RouDi, two references) against `ehlc plant-node` processes, beside
# ddsperf (cyclonedds-tools); the heap and lock counts come from the test support's interposed
# allocator and mutex lock, linked into this program.
ehlc_bench(dds 57 LIBS ehlc::io ARGS --seconds 1)
target_sources(ehlc_bench_dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/alloc_guard.cpp)
target_include_directories(ehlc_bench_dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(ehlc_bench_dds PRIVATE EHLC_PROGRAM="$<TARGET_FILE:ehlc>")
add_dependencies(ehlc_bench_dds ehlc)
# The soak (bench/soak.py, docs/reliability.md): the controller node in real time over DDS,
# its RSS, descriptors, threads, wake-up latency and lost commands watched; 60 s in CI, alone
# (the timing is the point), release only; `python3 bench/soak.py build/release/ehlc --seconds
# 3600` is the hour, at the product's defaults (the plant's command watchdog 50 periods, the
# sensor timeout 50 ms). CI's minute runs at twice them (100 periods, 0.1 s): this VM stalls a
# process 100-199 ms now and then (cyclictest beside it sees it), and a CI run that fails on the
# machine's stall does not land. Not root: skipped (77).
if(EHLC_BUILD_TESTS AND EHLC_SANITIZE STREQUAL "")
  add_test(NAME bench.soak.Short COMMAND ${EHLC_BENCH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/soak.py $<TARGET_FILE:ehlc>
                                         --seconds 60 --domain 86  # its DDS domain (tests/CMakeLists.txt's table)
                                         --watchdog-periods 100 --sensor-timeout 0.1)
  set_tests_properties(bench.soak.Short PROPERTIES RUN_SERIAL TRUE TIMEOUT 240 SKIP_RETURN_CODE 77
                       ENVIRONMENT "EHLC_DDS_TAG=soak" ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")
endif()

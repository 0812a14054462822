# Latency and throughput benchmarks (Google Benchmark). Each program ends its output with
# `figure <name> <value> <unit>` lines.
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)

add_executable(ehlc_bench_engine bench_engine.cpp)
target_link_libraries(ehlc_bench_engine PRIVATE ehlc::engine ehlc::build_flags benchmark::benchmark PkgConfig::FUZZYLITE)

add_executable(ehlc_bench_plant bench_plant.cpp)
target_link_libraries(ehlc_bench_plant PRIVATE ehlc::engine ehlc::build_flags benchmark::benchmark)

if(EHLC_BUILD_TESTS)
  add_test(NAME bench.EngineFigureLines COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_figures.sh $<TARGET_FILE:ehlc_bench_engine> 5)
  add_test(NAME bench.PlantFigureLines COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_figures.sh $<TARGET_FILE:ehlc_bench_plant> 4)
endif()

add_executable(ehlc_bench_rt bench_rt.cpp)
target_link_libraries(ehlc_bench_rt PRIVATE ehlc::rt ehlc::build_flags benchmark::benchmark)
if(EHLC_BUILD_TESTS)
  add_test(NAME bench.RuntimeFigureLines COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_figures.sh $<TARGET_FILE:ehlc_bench_rt> 5)
endif()

add_executable(ehlc_bench_loop_jitter bench_loop_jitter.cpp)
target_link_libraries(ehlc_bench_loop_jitter PRIVATE ehlc::rt ehlc::build_flags)
if(EHLC_BUILD_TESTS)
  add_test(NAME bench.LoopJitterFigureLines
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_figures.sh $<TARGET_FILE:ehlc_bench_loop_jitter> 6 --seconds 0.3)
endif()

# ehlc: electro-hydraulic learning control.
# Modules and their one-way dependencies: io -> rt -> engine (see docs/architecture.md).
cmake_minimum_required(VERSION 3.25)
project(ehlc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(EHLC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(EHLC_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(EHLC_BUILD_FUZZERS "Build libFuzzer programs of the fuzz targets (clang, EHLC_SANITIZE=fuzzer)" OFF)
option(EHLC_WERROR "Treat compiler warnings as errors" OFF)
set(EHLC_SANITIZE "" CACHE STRING
    "Sanitizers: empty, 'address' (ASan+UBSan), 'thread' (TSan) or 'fuzzer' (libFuzzer coverage + ASan+UBSan, clang)")
set_property(CACHE EHLC_SANITIZE PROPERTY STRINGS "" address thread fuzzer)

# Per-target flags, collected in one interface target that every ehlc target links privately.
add_library(ehlc_build_flags INTERFACE)
add_library(ehlc::build_flags ALIAS ehlc_build_flags)
target_compile_options(ehlc_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wold-style-cast
  -Wnon-virtual-dtor -Woverloaded-virtual -Wdouble-promotion)
if(EHLC_WERROR)
  target_compile_options(ehlc_build_flags INTERFACE -Werror)
endif()
if(EHLC_SANITIZE STREQUAL "address")
  target_compile_options(ehlc_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(ehlc_build_flags INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(ehlc_build_flags INTERFACE EHLC_SANITIZED=1)
elseif(EHLC_SANITIZE STREQUAL "thread")
  target_compile_options(ehlc_build_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(ehlc_build_flags INTERFACE -fsanitize=thread)
  target_compile_definitions(ehlc_build_flags INTERFACE EHLC_SANITIZED=1)
elseif(EHLC_SANITIZE STREQUAL "fuzzer")
  # Coverage instrumentation everywhere; the fuzz programs add the libFuzzer driver at link time.
  target_compile_options(ehlc_build_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  target_link_options(ehlc_build_flags INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(ehlc_build_flags INTERFACE EHLC_SANITIZED=1)
elseif(NOT EHLC_SANITIZE STREQUAL "")
  message(FATAL_ERROR "EHLC_SANITIZE must be empty, 'address', 'thread' or 'fuzzer', not '${EHLC_SANITIZE}'")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)

add_subdirectory(engine)
add_subdirectory(rt)
add_subdirectory(io)

if(EHLC_BUILD_TESTS OR EHLC_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EHLC_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ehlc: electro-hydraulic learning control.
# Modules and their one-way dependencies: io -> rt -> engine, and io's rooms among themselves
# (docs/architecture.md).
cmake_minimum_required(VERSION 3.25)
project(ehlc VERSION 0.1.0 LANGUAGES C CXX)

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

option(EHLC_LINT "Add the clang-format and clang-tidy checks to the tests (the lint preset)" OFF)
option(EHLC_HEADER_CHECKS "Compile every public header on its own, against its library's dependencies only" ON)

# Per-target flags, collected in one interface target that every ehlc target links privately.
# -ffp-contract=off: no fused multiply-add, so that the command stream is bit-identical
# whatever the optimisation level or target (tests/golden checks it in every preset).
# Never -ffast-math, -Ofast or -march=native (tests/lint/check_flags.py fails on them).
add_library(ehlc_build_flags INTERFACE)
add_library(ehlc::build_flags ALIAS ehlc_build_flags)
target_compile_options(ehlc_build_flags INTERFACE
  -ffp-contract=off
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


# ehlc_library(<name> [INTERFACE] [DIR <dir>] [HEADERS <folder>] [SOURCES <file>...]
#              [PUBLIC <dep>...] [PRIVATE <dep>...] [HOT])
# The library ehlc::<name>: public headers in <dir>/include/ehlc/<folder>/ (<folder> defaults to
# <name>; io's rooms use io/<room>), sources in <dir>/src/ (<dir> defaults to ./<name>, or .
# when that does not exist). It sees only the headers of the targets it links, and with
# EHLC_HEADER_CHECKS each public header is compiled on its own against exactly those, so a
# header that includes what its layer may not use fails the build.
# HOT: the maths the fast thread runs, built at -O3 in the optimised builds without sanitizers
# (sanitizer presets keep their own level).
function(ehlc_library name)
  cmake_parse_arguments(L "INTERFACE;HOT" "DIR;HEADERS" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  if(NOT L_HEADERS)
    set(L_HEADERS ${name})
  endif()
  if(NOT L_DIR)
    set(L_DIR ${CMAKE_CURRENT_SOURCE_DIR}/${name})
    if(NOT IS_DIRECTORY ${L_DIR})
      set(L_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    endif()
  endif()
  set(target ehlc_${name})
  if(L_INTERFACE)
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE $<BUILD_INTERFACE:${L_DIR}/include>)
    target_link_libraries(${target} INTERFACE ${L_PUBLIC})
  else()
    list(TRANSFORM L_SOURCES PREPEND ${L_DIR}/src/)
    add_library(${target} STATIC ${L_SOURCES})
    target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${L_DIR}/include> PRIVATE ${L_DIR}/src)
    target_link_libraries(${target} PUBLIC ${L_PUBLIC} PRIVATE ${L_PRIVATE} ehlc::build_flags)
    if(L_HOT AND EHLC_SANITIZE STREQUAL "")
      target_compile_options(${target} PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
    endif()
  endif()
  add_library(ehlc::${name} ALIAS ${target})
  if(EHLC_HEADER_CHECKS)
    file(GLOB_RECURSE headers CONFIGURE_DEPENDS RELATIVE ${L_DIR}/include ${L_DIR}/include/ehlc/${L_HEADERS}/*.h)
    set(checks)
    foreach(h IN LISTS headers)
      string(MAKE_C_IDENTIFIER ${h} id)
      set(check ${CMAKE_CURRENT_BINARY_DIR}/header_checks/${id}.cpp)
      file(CONFIGURE OUTPUT ${check} CONTENT "#include \"${h}\"  // compiles on its own\n")
      list(APPEND checks ${check})
    endforeach()
    if(checks)
      add_library(${target}_header_checks OBJECT ${checks})
      target_link_libraries(${target}_header_checks PRIVATE ${target} ehlc::build_flags)
    endif()
  endif()
endfunction()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)

add_subdirectory(engine)
add_subdirectory(rt)
add_subdirectory(idl)
add_subdirectory(io)

if(EHLC_BUILD_TESTS OR EHLC_BUILD_FUZZERS)
  enable_testing()
endif()
if(EHLC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(EHLC_BUILD_TESTS OR EHLC_BUILD_FUZZERS)
  add_subdirectory(tests)
endif()

# Static checks, as ctest tests labelled `lint`.
#   every build:  lint.Flags (this build's compiler flags), lint.RealTimeRegions (and its
#                 self-test), lint.Layers (which headers each layer and each of io's rooms
#                 includes; its self-test plants a wrong include of each kind), lint.FileSize
#                 (no file of rt/ or io/ over 600 lines; and its self-test)
#   EHLC_LINT:    lint.Packages (setup.sh installs everything found below), lint.Format
#                 (clang-format) and lint.Tidy (clang-tidy), once per CI run
find_program(EHLC_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(_lint ${CMAKE_CURRENT_SOURCE_DIR})

set(_sanitized "")
if(NOT EHLC_SANITIZE STREQUAL "")
  set(_sanitized --sanitized)
endif()
add_test(NAME lint.Flags COMMAND ${EHLC_PYTHON3} ${_lint}/check_flags.py ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${_sanitized})
add_test(NAME lint.RealTimeRegions COMMAND ${EHLC_PYTHON3} ${_lint}/check_rt_regions.py ${PROJECT_SOURCE_DIR})
add_test(NAME lint.RealTimeRegionsSelfTest COMMAND ${EHLC_PYTHON3} ${_lint}/check_rt_regions.py --self-test)
add_test(NAME lint.Layers COMMAND ${EHLC_PYTHON3} ${_lint}/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME lint.LayersSelfTest COMMAND ${EHLC_PYTHON3} ${_lint}/check_layers.py --self-test)
add_test(NAME lint.FileSize COMMAND ${EHLC_PYTHON3} ${_lint}/check_file_size.py ${PROJECT_SOURCE_DIR})
add_test(NAME lint.FileSizeSelfTest COMMAND ${EHLC_PYTHON3} ${_lint}/check_file_size.py --self-test)

# What the build, the tests and the lint use, for lint.Packages.
find_program(EHLC_CYCLICTEST cyclictest PATHS /usr/bin /usr/sbin REQUIRED)  # the latency benchmark's peer
find_program(EHLC_STRESS_NG stress-ng PATHS /usr/bin /usr/sbin REQUIRED)     # and its load (io/tools/latency_bench.h)
set(_required "")
if(EHLC_LINT)
  set(_required REQUIRED)
endif()
find_program(EHLC_CLANG_FORMAT clang-format ${_required})
find_program(EHLC_CLANG_TIDY clang-tidy ${_required})
find_program(EHLC_RUN_CLANG_TIDY run-clang-tidy ${_required})
find_program(EHLC_CLANGXX clang++)  # the fuzz preset
set(_found
  "compiler ${CMAKE_CXX_COMPILER}"
  "cmake ${CMAKE_COMMAND}"
  "ctest ${CMAKE_CTEST_COMMAND}"
  "generator ${CMAKE_MAKE_PROGRAM}"
  "pkg-config ${PKG_CONFIG_EXECUTABLE}"
  "python3 ${EHLC_PYTHON3}"
  "cyclictest ${EHLC_CYCLICTEST}"
  "stress-ng ${EHLC_STRESS_NG}"
  "systemd-analyze ${EHLC_SYSTEMD_ANALYZE}"
  "eigen ${Eigen3_DIR}/Eigen3Config.cmake"
  "zlib ${ZLIB_INCLUDE_DIR}/zlib.h"
  "gtest ${GTest_DIR}/GTestConfig.cmake"
  "fuzzylite ${FUZZYLITE_INCLUDEDIR}/fl/Headers.h"
  "cli11 ${CLI11_DIR}/CLI11Config.cmake"
  "tomlplusplus ${tomlplusplus_DIR}/tomlplusplusConfig.cmake"
  "nlohmann-json ${nlohmann_json_DIR}/nlohmann_jsonConfig.cmake")
if(EHLC_BUILD_BENCH)
  list(APPEND _found "benchmark ${benchmark_DIR}/benchmarkConfig.cmake")
endif()
foreach(_tool CLANG_FORMAT CLANG_TIDY RUN_CLANG_TIDY CLANGXX)
  if(EHLC_${_tool})
    string(TOLOWER ${_tool} _name)
    list(APPEND _found "${_name} ${EHLC_${_tool}}")
  endif()
endforeach()
if(EHLC_CLANGXX)
  execute_process(COMMAND ${EHLC_CLANGXX} -print-file-name=libclang_rt.fuzzer-x86_64.a
                  OUTPUT_VARIABLE _fuzzer_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND _found "libfuzzer ${_fuzzer_rt}")
endif()
list(JOIN _found "\n" _found_text)
file(WRITE ${CMAKE_BINARY_DIR}/found-dependencies.txt "${_found_text}\n")
if(EHLC_LINT)
  add_test(NAME lint.Packages COMMAND ${EHLC_PYTHON3} ${_lint}/check_packages.py ${PROJECT_SOURCE_DIR}/setup.sh ${CMAKE_BINARY_DIR})
  add_test(NAME lint.Format COMMAND ${_lint}/check_format.sh ${PROJECT_SOURCE_DIR})
  # The lint preset only configures; clang-tidy still needs the sources that the build
  # generates (the DDS types' header from idl/), so they are generated first.
  add_test(NAME lint.GeneratedSources COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target ehlc_idl_generated_generate)
  set_tests_properties(lint.GeneratedSources PROPERTIES FIXTURES_SETUP lint_generated)
  add_test(NAME lint.Tidy COMMAND ${EHLC_PYTHON3} ${_lint}/run_clang_tidy.py ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(lint.Tidy PROPERTIES TIMEOUT 1200 FIXTURES_REQUIRED lint_generated)
endif()
get_property(_lint_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${_lint_tests} PROPERTIES LABELS lint)

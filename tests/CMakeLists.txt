if(NOT EHLC_BUILD_TESTS)
  add_subdirectory(fuzz)  # fuzzers only
  return()
endif()
find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)
include(GoogleTest)

# Test support: the allocation-counting guard (replaces the allocator of the test executable).
add_library(ehlc_test_support STATIC support/alloc_guard.cpp)
target_link_libraries(ehlc_test_support PRIVATE ehlc::build_flags)

add_executable(ehlc_engine_tests
  engine/partition_test.cpp
  engine/rule_base_test.cpp
  engine/extraction_test.cpp
  engine/online_learner_test.cpp
  engine/persistence_test.cpp
  engine/fuzzylite_oracle_test.cpp
  engine/realtime_test.cpp
  engine/actuator_test.cpp
  engine/training_test.cpp)
# Whole archive: the allocator replacements must be linked even though nothing calls them by name.
target_link_libraries(ehlc_engine_tests PRIVATE
  ehlc::engine ehlc::build_flags PkgConfig::FUZZYLITE GTest::gtest_main
  "$<LINK_LIBRARY:WHOLE_ARCHIVE,ehlc_test_support>")
gtest_discover_tests(ehlc_engine_tests DISCOVERY_TIMEOUT 60)

add_executable(ehlc_io_tests io/config_test.cpp io/metrics_test.cpp)
target_link_libraries(ehlc_io_tests PRIVATE ehlc::io ehlc::build_flags GTest::gtest_main)
target_compile_definitions(ehlc_io_tests PRIVATE EHLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(ehlc_io_tests DISCOVERY_TIMEOUT 60)

# The paper's experiments at full length: release builds only (the sanitizer builds run every
# scenario in its quick version through cli.EndToEnd).
if(EHLC_SANITIZE STREQUAL "")
  add_executable(ehlc_experiment_tests io/experiment_test.cpp)
  target_link_libraries(ehlc_experiment_tests PRIVATE ehlc::io ehlc::build_flags GTest::gtest_main)
  target_compile_definitions(ehlc_experiment_tests PRIVATE EHLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(ehlc_experiment_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

add_test(NAME cli.EndToEnd COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR})

add_subdirectory(fuzz)

add_executable(ehlc_rt_tests rt/runtime_test.cpp rt/snapshot_stress_test.cpp)
target_link_libraries(ehlc_rt_tests PRIVATE ehlc::rt ehlc::build_flags GTest::gtest_main
                      "$<LINK_LIBRARY:WHOLE_ARCHIVE,ehlc_test_support>")
gtest_discover_tests(ehlc_rt_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

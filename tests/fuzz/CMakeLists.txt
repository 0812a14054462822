# Fuzz targets for everything that parses input. The replay runners (always, under ctest)
# feed them seeds and deterministic mutations; with EHLC_BUILD_FUZZERS (clang, preset `fuzz`)
# they are also built as libFuzzer programs for open-ended fuzzing.
set(_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)

# Every one of them runs one thread: ThreadSanitizer has nothing to race there, so the TSan
# preset builds and runs none of them (they took 13 s of its CI time); release and ASan+UBSan do.
if(EHLC_BUILD_TESTS AND NOT EHLC_SANITIZE STREQUAL "thread")
  add_executable(ehlc_fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(ehlc_fuzz_make_seeds PRIVATE ehlc::fuzzy ehlc::build_flags)

  add_executable(ehlc_rule_base_fuzz_replay rule_base_fuzz.cpp replay_main.cpp)
  target_link_libraries(ehlc_rule_base_fuzz_replay PRIVATE ehlc::fuzzy ehlc::build_flags ZLIB::ZLIB)
  add_executable(ehlc_scenario_fuzz_replay scenario_fuzz.cpp replay_main.cpp)
  target_link_libraries(ehlc_scenario_fuzz_replay PRIVATE ehlc::io ehlc::build_flags)

  add_test(NAME fuzz.MakeSeeds COMMAND ${CMAKE_COMMAND} -E make_directory ${_seeds})
  add_test(NAME fuzz.WriteRuleBaseSeeds COMMAND ehlc_fuzz_make_seeds ${_seeds})
  set_tests_properties(fuzz.MakeSeeds PROPERTIES FIXTURES_SETUP fuzz_dir)
  set_tests_properties(fuzz.WriteRuleBaseSeeds PROPERTIES FIXTURES_REQUIRED fuzz_dir FIXTURES_SETUP fuzz_seeds)
  add_test(NAME fuzz.RuleBaseReplay COMMAND ehlc_rule_base_fuzz_replay
           ${_seeds}/seed1.ehlc ${_seeds}/seed2.ehlc ${_seeds}/seed3.ehlc ${_seeds}/seed4.ehlc ${_seeds}/seed5.ehlc
           --mutations 50000)
  set_tests_properties(fuzz.RuleBaseReplay PROPERTIES FIXTURES_REQUIRED fuzz_seeds)
  file(GLOB _scenarios ${PROJECT_SOURCE_DIR}/scenarios/*.toml)
  add_test(NAME fuzz.ScenarioReplay COMMAND ehlc_scenario_fuzz_replay ${_scenarios} --mutations 50000)

  # Sensor frames through the plant boundary into the real tick and learner (frame_fuzz.h):
  # 10^6 frames in release; ASan+UBSan checks the same code on fewer (a sanitized tick is 5-20
  # times slower).
  add_executable(ehlc_frame_fuzz_seeded frame_fuzz_main.cpp)
  target_link_libraries(ehlc_frame_fuzz_seeded PRIVATE ehlc::io ehlc::build_flags)
  if(EHLC_SANITIZE STREQUAL "")
    set(_frames 1000000)
  else()
    set(_frames 100000)
  endif()
  add_test(NAME fuzz.SensorFrames COMMAND ehlc_frame_fuzz_seeded --frames ${_frames} --seed 1)
  set_tests_properties(fuzz.SensorFrames PROPERTIES TIMEOUT 120)
endif()

if(EHLC_BUILD_FUZZERS)
  foreach(_target rule_base scenario frame)
    add_executable(ehlc_${_target}_fuzz ${_target}_fuzz.cpp)
    target_link_libraries(ehlc_${_target}_fuzz PRIVATE ehlc::build_flags)
    target_link_options(ehlc_${_target}_fuzz PRIVATE -fsanitize=fuzzer)
  endforeach()
  target_link_libraries(ehlc_rule_base_fuzz PRIVATE ehlc::fuzzy ZLIB::ZLIB)
  target_link_libraries(ehlc_scenario_fuzz PRIVATE ehlc::io)
  target_link_libraries(ehlc_frame_fuzz PRIVATE ehlc::io)
endif()

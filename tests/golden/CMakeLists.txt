# The command stream of every shipped scenario, bit for bit (command_hashes.txt): the quick
# versions in release and ASan+UBSan (memory errors along every scenario's path), the
# full-length runs and the results table in release. Not under TSan: the scenarios run in
# lockstep, whose threads the runtime's own tests race-check, and there they took 50 s of the
# CI's 20 minutes.
if(NOT EHLC_SANITIZE STREQUAL "thread")
  add_test(NAME golden.QuickCommandHashes
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} quick)
  set_tests_properties(golden.QuickCommandHashes PROPERTIES TIMEOUT 900)
endif()
if(EHLC_SANITIZE STREQUAL "")
  add_test(NAME golden.FullCommandHashesAndResultsTable
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} full)
  set_tests_properties(golden.FullCommandHashesAndResultsTable PROPERTIES TIMEOUT 900)
endif()

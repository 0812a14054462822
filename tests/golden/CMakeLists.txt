# The command stream of every shipped scenario, bit for bit (command_hashes.txt): the quick
# versions in every preset, the full-length runs and the results table in the release build.
add_test(NAME golden.QuickCommandHashes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} quick)
set_tests_properties(golden.QuickCommandHashes PROPERTIES TIMEOUT 900)
if(EHLC_SANITIZE STREQUAL "")
  add_test(NAME golden.FullCommandHashesAndResultsTable
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} full)
  set_tests_properties(golden.FullCommandHashesAndResultsTable PROPERTIES TIMEOUT 900)
endif()

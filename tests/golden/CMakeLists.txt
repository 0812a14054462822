# The command stream of every shipped scenario, bit for bit (command_hashes.txt): the quick
# versions in every preset (release; ASan+UBSan: memory errors along every scenario's path;
# TSan: the same bits with its instrumented threads, about a minute), the full-length runs and
# the results table in release.
add_test(NAME golden.QuickCommandHashes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} quick)
set_tests_properties(golden.QuickCommandHashes PROPERTIES TIMEOUT 900)
if(EHLC_SANITIZE STREQUAL "")
  add_test(NAME golden.FullCommandHashesAndResultsTable
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} full)
  set_tests_properties(golden.FullCommandHashesAndResultsTable PROPERTIES TIMEOUT 900)
endif()

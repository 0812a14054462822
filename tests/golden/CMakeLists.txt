# The command stream of every shipped scenario, bit for bit (command_hashes.txt): the quick
# versions in every preset (release; ASan+UBSan: memory errors along every scenario's path;
# TSan: the same bits with its instrumented threads, about a minute), the full-length runs and
# the results table in release.
# The quick versions in two halves, side by side on the two cores: the paper profile's
# stability scenario (its cases are about 45 % of the quick runs' time; under TSan the whole was
# 128 s alone) and all the others. Each starts first (COST): the short tests fill the other core.
foreach(_half IN ITEMS stability:paper-stability others:!paper-stability)
  string(REPLACE ":" ";" _pair ${_half})
  list(GET _pair 0 _name)
  list(GET _pair 1 _only)
  add_test(NAME golden.QuickCommandHashes.${_name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} quick ${_only})
  set_tests_properties(golden.QuickCommandHashes.${_name} PROPERTIES TIMEOUT 900 COST 1000)
endforeach()
if(EHLC_SANITIZE STREQUAL "")
  add_test(NAME golden.FullCommandHashesAndResultsTable
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR} full)
  set_tests_properties(golden.FullCommandHashesAndResultsTable PROPERTIES TIMEOUT 900 COST 2000)
endif()

# The scripts in tools/ that other tests rely on.
add_test(NAME tools.compare_golden
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compare_golden.sh ${PROJECT_SOURCE_DIR}/tools/compare-golden)
set_tests_properties(tools.compare_golden PROPERTIES LABELS "unit;tools")

synthrl_add_test(test_random SOURCES test_legacy.cpp test_generator.cpp LABELS random)

# The committed golden file is exactly what numpy produces (Debian's python3 with numpy 1.24).
execute_process(COMMAND /usr/bin/python3 -c "import numpy; assert numpy.__version__.startswith('1.24')"
                RESULT_VARIABLE _synthrl_np_rc OUTPUT_QUIET ERROR_QUIET)
if(_synthrl_np_rc EQUAL 0)
  add_test(NAME random.golden_matches_numpy
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/gen_random_golden.py --check)
  set_tests_properties(random.golden_matches_numpy PROPERTIES LABELS "python")
endif()

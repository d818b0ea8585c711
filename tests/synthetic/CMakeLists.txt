set(_libs)
if(TARGET synthrl::hdf5)
  set(_libs synthrl::hdf5)
endif()
synthrl_add_test(test_synthetic SOURCES test_tokens.cpp test_transitions.cpp test_fast_io.cpp
                 LIBS ${_libs} LABELS synthetic)

# The `synthrl generate` program: reference bits, exit codes, no partial files.
if(SYNTHRL_BUILD_APPS)
  add_test(NAME synthetic.cli_generate
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_generate.sh $<TARGET_FILE:synthrl_app>
                   ${SYNTHRL_TEST_DATA_DIR}/synthetic)
  set_tests_properties(synthetic.cli_generate PROPERTIES LABELS "unit;app;synthetic")
endif()

# The committed golden files are what the oracle writes (needs Debian's python3 with numpy and
# torch; labelled python so CI may skip it). floors.txt is tools/floor_oracle.py's
# (tests/pretrain).
if(EXISTS /usr/bin/python3)
  add_test(NAME synthetic.oracle_reproducible
           COMMAND bash -c "d=$(mktemp -d) && /usr/bin/python3 '${PROJECT_SOURCE_DIR}/tools/gen_synthetic_golden.py' \"$d\" 2>/dev/null && '${PROJECT_SOURCE_DIR}/tools/compare-golden' --exclude floors.txt \"$d\" '${SYNTHRL_TEST_DATA_DIR}/synthetic'; s=$?; rm -rf \"$d\"; exit $s")
  set_tests_properties(synthetic.oracle_reproducible PROPERTIES LABELS "python;slow;synthetic")
endif()

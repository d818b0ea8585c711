# Decision Transformer, GPT pre-training: oracle + gradient checks, learning check, pieces,
# and (with HDF5) whole runs on files.
synthrl_add_test(test_dt_oracle SOURCES test_dt_oracle.cpp LABELS dt)
synthrl_add_test(test_dt_learning SOURCES test_dt_learning.cpp LABELS dt slow)  # minutes under ASan
# The return-conditioning check is hidden from the unit run (tag [.learning]).
add_test(NAME dt.learning COMMAND test_dt_learning "[learning]")
set_tests_properties(dt.learning PROPERTIES LABELS "learning;dt")
synthrl_add_test(test_dt_parts SOURCES test_dt_parts.cpp LABELS dt)
synthrl_add_test(test_dt_evaluate SOURCES test_dt_evaluate.cpp LABELS dt)
synthrl_add_test(test_dt_head SOURCES test_dt_head.cpp LABELS dt)
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_dt_run SOURCES test_dt_run.cpp LIBS synthrl::hdf5 LABELS dt)
endif()

# The oracle regenerates its golden files (needs Debian's python3 with numpy + torch), compared
# number by number within 1e-10 of each line's scale (tools/compare-golden): torch's float64
# results depend on the BLAS it calls, and after the oracle's training steps the reference BLAS
# and OpenBLAS differ by up to 2.2e-11 relative (measured).
if(EXISTS /usr/bin/python3)
  add_test(NAME dt.oracle_reproducible
           COMMAND ${CMAKE_COMMAND} -E env bash -c
                   "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/dt_oracle.py --out ${CMAKE_CURRENT_BINARY_DIR}/oracle && ${PROJECT_SOURCE_DIR}/tools/compare-golden --rtol 1e-10 ${CMAKE_CURRENT_BINARY_DIR}/oracle ${SYNTHRL_TEST_DATA_DIR}/dt")
  set_tests_properties(dt.oracle_reproducible PROPERTIES LABELS "python;dt")
endif()

# The program's `pretrain gpt` / `train dt` contract.
if(SYNTHRL_BUILD_APPS)
  add_test(NAME dt.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_dt.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(dt.cli PROPERTIES LABELS "unit;app;dt")
endif()

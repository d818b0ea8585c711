# The robustness suite (tests/robustness/robustness.py): corrupt-file corpus, bad flag values of
# every command, kill/resume, disk full on a small tmpfs, command injection and path safety.
# Needs the program and Debian's /usr/bin/python3 with h5py and numpy. The sanitizer build runs
# the same cases, fewer of them (--quick). fuzz.sh fuzzes the text readers with clang's
# libFuzzer (skipped, exit 77, where clang++ cannot build it; a failure when SYNTHRL_REQUIRE_FUZZ=1
# as in scripts/run-tests); it is itself a sanitizer build.
if(SYNTHRL_BUILD_APPS AND TARGET synthrl::hdf5 AND EXISTS /usr/bin/python3)
  if(SYNTHRL_SANITIZE)
    set(_quick --quick)
  endif()
  add_test(NAME robustness.suite
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/robustness.py ${_quick}
                   $<TARGET_FILE:synthrl_app>)
  set_tests_properties(robustness.suite PROPERTIES LABELS "robustness;app;python"
                       RUN_SERIAL TRUE TIMEOUT 1200)
endif()
if(NOT SYNTHRL_SANITIZE AND TARGET synthrl::hdf5)
  add_test(NAME robustness.fuzz COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz.sh 45)
  set_tests_properties(robustness.fuzz PROPERTIES LABELS "robustness" TIMEOUT 600
                       SKIP_RETURN_CODE 77)
endif()

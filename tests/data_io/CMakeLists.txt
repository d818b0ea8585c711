# HDF5 I/O and offline datasets.
synthrl_add_test(test_data SOURCES test_dataset.cpp LABELS data)
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_data_io SOURCES test_hdf5.cpp test_formats.cpp test_fuzz.cpp LIBS synthrl::hdf5 LABELS io)
  # Collected datasets: D4RL infos/metadata (the ARS case needs MuJoCo).
  set(_collect_libs synthrl::hdf5)
  if(TARGET synthrl::mujoco)
    list(APPEND _collect_libs synthrl::mujoco)
  endif()
  synthrl_add_test(test_collect_d4rl SOURCES test_collect_d4rl.cpp LIBS ${_collect_libs} LABELS io)

  # h5py/numpy cross-check (label `python`; needs Debian's /usr/bin/python3 with numpy + h5py).
  add_executable(crosscheck_dump crosscheck_dump.cpp)
  target_link_libraries(crosscheck_dump PRIVATE synthrl::hdf5 synthrl_dev_flags)
  if(SYNTHRL_BUILD_APPS)  # synthrl_app is defined later (apps/); generator expressions resolve it
    add_test(NAME data_io.h5py_crosscheck
             COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/h5py_crosscheck.py
                     $<TARGET_FILE:synthrl_app> $<TARGET_FILE:crosscheck_dump>
                     ${CMAKE_CURRENT_BINARY_DIR}/h5py_crosscheck)
    set_tests_properties(data_io.h5py_crosscheck PROPERTIES LABELS "python;io")
    # `synthrl dataset` command: exit codes, JSON, atomic outputs.
    add_test(NAME data_io.cmd_dataset
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cmd_dataset.sh $<TARGET_FILE:synthrl_app>
                     ${SYNTHRL_TEST_DATA_DIR}/datasets ${CMAKE_CURRENT_BINARY_DIR}/cmd_dataset)
    set_tests_properties(data_io.cmd_dataset PROPERTIES LABELS "unit;io;app")
  endif()
endif()

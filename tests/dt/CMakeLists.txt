# Decision Transformer, GPT pre-training: oracle + gradient checks, learning check, pieces,
# and (with HDF5) whole runs on files.
synthrl_add_test(test_dt_oracle SOURCES test_dt_oracle.cpp LABELS dt)
synthrl_add_test(test_dt_learning SOURCES test_dt_learning.cpp LABELS dt)
synthrl_add_test(test_dt_parts SOURCES test_dt_parts.cpp LABELS dt)
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_dt_run SOURCES test_dt_run.cpp LIBS synthrl::hdf5 LABELS dt)
endif()

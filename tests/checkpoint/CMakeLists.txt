# Checkpoints need the HDF5 component.
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_checkpoint SOURCES test_checkpoint.cpp test_run_loop.cpp LIBS synthrl::hdf5 LABELS io)
endif()

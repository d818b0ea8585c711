# HDF5 I/O and offline datasets.
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_data_io SOURCES test_hdf5.cpp LIBS synthrl::hdf5 LABELS io)
endif()

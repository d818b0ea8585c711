# HDF5 I/O and offline datasets.
synthrl_add_test(test_data SOURCES test_dataset.cpp LABELS data)
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_data_io SOURCES test_hdf5.cpp test_formats.cpp LIBS synthrl::hdf5 LABELS io)
endif()

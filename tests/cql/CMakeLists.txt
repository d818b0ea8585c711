synthrl_add_test(test_cql_update SOURCES test_cql_update.cpp LABELS cql)
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_cql_train SOURCES test_cql_train.cpp LIBS synthrl::hdf5 LABELS cql)
endif()

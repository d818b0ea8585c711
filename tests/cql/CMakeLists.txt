synthrl_add_test(test_cql_update SOURCES test_cql_update.cpp LABELS cql)

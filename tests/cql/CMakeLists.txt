synthrl_add_test(test_cql_update SOURCES test_cql_update.cpp LABELS cql)
synthrl_add_test(test_cql_alloc SOURCES test_cql_alloc.cpp LABELS cql)
synthrl_add_test(test_cql_safe_q SOURCES test_cql_safe_q.cpp LABELS cql)
synthrl_add_test(test_cql_policies SOURCES test_cql_policies.cpp LABELS cql)
if(TARGET synthrl::hdf5)
  synthrl_add_test(test_cql_train SOURCES test_cql_train.cpp LIBS synthrl::hdf5 LABELS cql)
  # The learning check is hidden from the unit run (tag [.learning]); ctest runs it as "learning".
  add_test(NAME cql.learning COMMAND test_cql_train "[learning]")
  set_tests_properties(cql.learning PROPERTIES LABELS "learning;cql")
endif()
if(SYNTHRL_BUILD_APPS AND TARGET synthrl::hdf5)
  add_test(NAME cql.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_cql.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(cql.cli PROPERTIES LABELS "unit;cql;app")
endif()

# Safe to embed: a CqlTrainer built from a temporary CqlData (which it would borrow) is a compile
# error naming the deleted constructor; the same code with the data in a variable compiles.
get_target_property(_eigen_dirs Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(_embed_cmd ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_SOURCE_DIR}/include)
foreach(d ${_eigen_dirs})
  list(APPEND _embed_cmd -isystem ${d})
endforeach()
add_test(NAME cql.embed_temporary_rejected
         COMMAND ${_embed_cmd} -DSYNTHRL_PASS_TEMPORARY ${CMAKE_CURRENT_SOURCE_DIR}/embed_temporary_data.cpp)
set_tests_properties(cql.embed_temporary_rejected PROPERTIES
                     PASS_REGULAR_EXPRESSION "use of deleted function" LABELS "unit;cql")
add_test(NAME cql.embed_variable_accepted
         COMMAND ${_embed_cmd} ${CMAKE_CURRENT_SOURCE_DIR}/embed_temporary_data.cpp)
set_tests_properties(cql.embed_variable_accepted PROPERTIES LABELS "unit;cql")

# The oracle regenerates its golden files (Debian's python3 with numpy + torch); --check compares
# every value within 1e-10 relative + 1e-12 (tools/cql_oracle.py), never as text.
if(EXISTS /usr/bin/python3)
  add_test(NAME cql.oracle_reproducible
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/cql_oracle.py --check
                   ${SYNTHRL_TEST_DATA_DIR}/cql)
  set_tests_properties(cql.oracle_reproducible PROPERTIES LABELS "python;cql")
endif()

# Loss floors of the two pre-training objectives: the numpy oracle, closed forms and bad input
# (unit), and the learning checks (a short pre-training run reaches its floor). The learning
# cases are hidden from the unit run (tag [.learning]); ctest runs them as "learning".
synthrl_add_test(test_pretrain_floors SOURCES test_floors.cpp test_floor_learning.cpp
                 LABELS pretrain synthetic)
add_test(NAME pretrain.floor_learning_next_token
         COMMAND test_pretrain_floors "[learning][next_token]")
add_test(NAME pretrain.floor_learning_forward_dynamics
         COMMAND test_pretrain_floors "[learning][forward_dynamics]")
set_tests_properties(pretrain.floor_learning_next_token pretrain.floor_learning_forward_dynamics
                     PROPERTIES LABELS "learning;pretrain")

# The committed golden file is what the oracle writes (Debian's python3 with numpy), number by
# number within 1e-12 relative (tools/compare-golden).
if(EXISTS /usr/bin/python3)
  add_test(NAME pretrain.floor_oracle_reproducible
           COMMAND bash -c "d=$(mktemp -d) &&
             /usr/bin/python3 '${PROJECT_SOURCE_DIR}/tools/floor_oracle.py' \"$d\" &&
             '${PROJECT_SOURCE_DIR}/tools/compare-golden' \"$d/floors.txt\" '${SYNTHRL_TEST_DATA_DIR}/synthetic/floors.txt';
             s=$?; rm -rf \"$d\"; exit $s")
  set_tests_properties(pretrain.floor_oracle_reproducible PROPERTIES LABELS "python;pretrain")
endif()

synthrl_add_test(test_synthetic SOURCES test_tokens.cpp test_transitions.cpp)

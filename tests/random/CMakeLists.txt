synthrl_add_test(test_random SOURCES test_legacy.cpp test_generator.cpp LABELS random)

synthrl_add_test(test_nn SOURCES test_layers.cpp test_modules.cpp test_gpt.cpp test_golden.cpp LABELS nn)

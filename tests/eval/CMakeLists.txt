synthrl_add_test(test_similarity SOURCES test_similarity.cpp LABELS eval)

synthrl_add_test(test_similarity SOURCES test_similarity.cpp LABELS eval)
synthrl_add_test(test_stats SOURCES test_stats.cpp LABELS eval)

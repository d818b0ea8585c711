synthrl_add_test(test_dt_oracle SOURCES test_dt_oracle.cpp LABELS dt)
synthrl_add_test(test_dt_learning SOURCES test_dt_learning.cpp LABELS dt)

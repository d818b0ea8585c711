synthrl_add_test(test_core SOURCES test_errors.cpp test_lanes.cpp test_rng.cpp)

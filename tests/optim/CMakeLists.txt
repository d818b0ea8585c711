synthrl_add_test(test_optim SOURCES test_optim_golden.cpp test_optim_api.cpp LABELS optim)
# Own program: it replaces the global operator new to count allocations.
synthrl_add_test(test_optim_alloc SOURCES test_optim_alloc.cpp LABELS optim)

synthrl_add_test(test_io SOURCES test_run_dir.cpp test_report.cpp test_json_reader.cpp)

# The `synthrl` program: a thin layer over the headers. Each sub-command lives in
# apps/synthrl/cmd_<name>.cpp and registers itself (see command.hpp).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

file(GLOB SYNTHRL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/synthrl/*.cpp)
add_executable(synthrl_app ${SYNTHRL_APP_SOURCES})
set_target_properties(synthrl_app PROPERTIES OUTPUT_NAME synthrl)
target_link_libraries(synthrl_app PRIVATE synthrl::synthrl synthrl_dev_flags CLI11::CLI11
                      nlohmann_json::nlohmann_json)
foreach(opt hdf5 mujoco)
  if(TARGET synthrl::${opt})
    target_link_libraries(synthrl_app PRIVATE synthrl::${opt})
  endif()
endforeach()
if(SYNTHRL_INSTALL)
  install(TARGETS synthrl_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(SYNTHRL_BUILD_TESTS)
  # Program-level tests: exit codes, --help, --version, error lines.
  add_test(NAME app.version COMMAND synthrl_app --version)
  set_tests_properties(app.version PROPERTIES PASS_REGULAR_EXPRESSION "^synthrl 0\\.1\\.0" LABELS "unit;app")
  add_test(NAME app.help COMMAND synthrl_app --help)
  set_tests_properties(app.help PROPERTIES PASS_REGULAR_EXPRESSION "Usage" LABELS "unit;app")
  add_test(NAME app.cli_contract
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_contract.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.cli_contract PROPERTIES LABELS "unit;app")
endif()
if(SYNTHRL_BUILD_TESTS)
  add_test(NAME app.report_plot
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/report_plot.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.report_plot PROPERTIES LABELS "unit;app")
endif()
if(SYNTHRL_BUILD_TESTS)
  add_test(NAME app.sweep_plan
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/sweep_plan.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.sweep_plan PROPERTIES LABELS "unit;app;python")
endif()
if(SYNTHRL_BUILD_TESTS)
  # A real Slurm job array on a one-node cluster started on localhost (needs root and slurm-wlm).
  add_test(NAME app.slurm_sweep
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/slurm_sweep.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.slurm_sweep PROPERTIES LABELS "app;slurm" RUN_SERIAL TRUE TIMEOUT 900)
endif()
if(SYNTHRL_BUILD_TESTS AND TARGET synthrl::hdf5)
  # `synthrl analyze` and `synthrl env rollout --policy CHECKPOINT` on tiny CQL and DT runs.
  add_test(NAME app.analyze
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/analyze.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.analyze PROPERTIES LABELS "unit;app")
  add_test(NAME app.rollout
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/rollout.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.rollout PROPERTIES LABELS "unit;app")
endif()
if(SYNTHRL_BUILD_TESTS AND TARGET synthrl::hdf5)
  # The paper's data-ratio study end to end: examples/sweeps/data_ratio.json on a tiny Pendulum
  # dataset (2 fractions x 2 seeds x 2 variants, seconds), `report --table ratio`, bad input.
  add_test(NAME app.data_ratio
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/data_ratio.sh $<TARGET_FILE:synthrl_app>
                   ${CMAKE_CURRENT_SOURCE_DIR}/../examples/sweeps/data_ratio.json)
  set_tests_properties(app.data_ratio PROPERTIES LABELS "unit;app")
endif()
if(SYNTHRL_BUILD_TESTS AND TARGET synthrl::hdf5)
  # The main job's --quick mode with tiny schedules: its steps, tables, CIs and verdicts.
  add_test(NAME app.demo COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/demo.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.demo PROPERTIES LABELS "unit;app")
endif()
if(SYNTHRL_BUILD_TESTS)
  # `report --stats`, `report --table speed` and `plot --iqm` on hand-made runs with known numbers.
  add_test(NAME app.report_stats
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/report_stats.sh $<TARGET_FILE:synthrl_app>)
  set_tests_properties(app.report_stats PROPERTIES LABELS "unit;app")
endif()

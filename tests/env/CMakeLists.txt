synthrl_add_test(test_env SOURCES test_classic.cpp test_scores.cpp test_collect.cpp LABELS env)
if(TARGET synthrl::mujoco)
  synthrl_add_test(test_env_mujoco SOURCES test_mujoco.cpp LIBS synthrl::mujoco LABELS env mujoco)
  # Return statistics over ~100 episodes and short ARS runs: seconds in Release, much longer
  # under sanitizers.
  synthrl_add_test(test_env_mujoco_slow SOURCES test_mujoco_returns.cpp test_ars.cpp
                   LIBS synthrl::mujoco LABELS env mujoco slow)
endif()
if(SYNTHRL_BUILD_APPS)
  if(TARGET synthrl::hdf5)
    set(_have_hdf5 1)
  else()
    set(_have_hdf5 0)
  endif()
  add_test(NAME env.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_env.sh $<TARGET_FILE:synthrl_app> ${_have_hdf5})
  set_tests_properties(env.cli PROPERTIES LABELS "unit;app;env")
endif()

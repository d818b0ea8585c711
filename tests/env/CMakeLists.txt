synthrl_add_test(test_env SOURCES test_classic.cpp test_scores.cpp LABELS env)
if(TARGET synthrl::mujoco)
  synthrl_add_test(test_env_mujoco SOURCES test_mujoco.cpp LIBS synthrl::mujoco LABELS env mujoco)
  # Return statistics over ~100 episodes: seconds in Release, much longer under sanitizers.
  synthrl_add_test(test_env_mujoco_returns SOURCES test_mujoco_returns.cpp LIBS synthrl::mujoco
                   LABELS env mujoco slow)
endif()

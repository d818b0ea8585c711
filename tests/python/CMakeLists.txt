# pytest of the Python module (ctest label `pytest`): Debian's python3-pytest on tests/python with
# the module's folder on PYTHONPATH; the CQL/DT comparisons run the `synthrl` program as well.
if(TARGET synthrl_python)
  set(_env "PYTHONPATH=${SYNTHRL_PYTHON_DIR}" "SYNTHRL_TEST_DATA_DIR=${SYNTHRL_TEST_DATA_DIR}"
           PYTHONDONTWRITEBYTECODE=1)
  if(SYNTHRL_BUILD_APPS)
    list(APPEND _env "SYNTHRL_PROGRAM=$<TARGET_FILE:synthrl_app>")
  endif()
  add_test(NAME python.pytest
           COMMAND ${SYNTHRL_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.pytest PROPERTIES LABELS "pytest;python" ENVIRONMENT "${_env}"
                       TIMEOUT 1200)
endif()

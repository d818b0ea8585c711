# The Python module `synthrl` (pybind11): a thin layer over the headers, like the program.
# The extension lands in <build>/python, so `PYTHONPATH=<build>/python python3 -c "import synthrl"`.
# Debian's /usr/bin/python3 is preferred: the tests need its numpy, pytest and torch.
if(SYNTHRL_SANITIZE)
  message(STATUS "synthrl: python=OFF (a sanitized module cannot load into python3)")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the module")
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "synthrl: python=OFF (needs the Python headers and pybind11)")
  return()
endif()

file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no LTO or stripping, so the module is compiled like synthrl's own programs.
pybind11_add_module(synthrl_python MODULE NO_EXTRAS ${_sources})
set_target_properties(synthrl_python PROPERTIES OUTPUT_NAME synthrl
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(synthrl_python PRIVATE synthrl::synthrl synthrl_dev_flags)
foreach(opt hdf5 mujoco)
  if(TARGET synthrl::${opt})
    target_link_libraries(synthrl_python PRIVATE synthrl::${opt})
  endif()
endforeach()
set(SYNTHRL_PYTHON_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
set(SYNTHRL_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
message(STATUS "synthrl: python=ON (${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION})")

# Examples: every examples/<name>.cpp becomes `example_<name>`, linked with the core and whichever
# optional components exist. Each example is also run by ctest (label `example`) with small sizes.
file(GLOB _examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${_examples})
  get_filename_component(name ${src} NAME_WE)
  add_executable(example_${name} ${src})
  target_link_libraries(example_${name} PRIVATE synthrl::synthrl synthrl_dev_flags)
  foreach(opt hdf5 mujoco openmp)
    if(TARGET synthrl::${opt})
      target_link_libraries(example_${name} PRIVATE synthrl::${opt})
    endif()
  endforeach()
  if(SYNTHRL_BUILD_TESTS)
    add_test(NAME example.${name} COMMAND example_${name} --smoke
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(example.${name} PROPERTIES LABELS example)
  endif()
endforeach()

# Google Benchmark programs: every benchmarks/bench_<name>.cpp becomes `bench_<name>`, linked with
# the core and whichever optional components exist (hdf5, mujoco, openmp).
# Run on 2 cores with --benchmark_repetitions=5 and compare against the baseline in the same run.
find_package(benchmark REQUIRED)
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE synthrl::synthrl synthrl_dev_flags benchmark::benchmark_main)
  foreach(opt hdf5 mujoco openmp)
    if(TARGET synthrl::${opt})
      target_link_libraries(${name} PRIVATE synthrl::${opt})
    endif()
  endforeach()
endforeach()

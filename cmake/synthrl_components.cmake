# Optional INTERFACE targets for the parts of synthrl that need more than Eigen.
#   synthrl::hdf5    HDF5 C library (datasets, checkpoints, HDF5 token/transition files)
#   synthrl::mujoco  Debian's libmujoco-dev (locomotion environments)
#   synthrl::openmp  OpenMP, for multi-threaded Eigen products (opt-in)
#   synthrl::native  the compile flags of synthrl's own programs and speed figures (opt-in)
# Each is created only when its dependency is found; SYNTHRL_HAVE_<X> tells which exist.

# HDF5: found directly (header + library) so neither synthrl nor its consumers need the C
# language enabled, which CMake's FindHDF5 requires. Debian puts it under hdf5/serial.
find_path(SYNTHRL_HDF5_INCLUDE_DIR hdf5.h PATH_SUFFIXES hdf5/serial)
find_library(SYNTHRL_HDF5_LIBRARY NAMES hdf5_serial hdf5 PATH_SUFFIXES hdf5/serial)
if(SYNTHRL_HDF5_INCLUDE_DIR AND SYNTHRL_HDF5_LIBRARY)
  add_library(synthrl_hdf5 INTERFACE)
  set_target_properties(synthrl_hdf5 PROPERTIES EXPORT_NAME hdf5)
  add_library(synthrl::hdf5 ALIAS synthrl_hdf5)
  target_link_libraries(synthrl_hdf5 INTERFACE synthrl ${SYNTHRL_HDF5_LIBRARY})
  target_include_directories(synthrl_hdf5 SYSTEM INTERFACE ${SYNTHRL_HDF5_INCLUDE_DIR})
  target_compile_definitions(synthrl_hdf5 INTERFACE SYNTHRL_HAVE_HDF5=1)
  list(APPEND SYNTHRL_EXPORTED synthrl_hdf5)
  set(SYNTHRL_HAVE_HDF5 ON)
else()
  set(SYNTHRL_HAVE_HDF5 OFF)
endif()

# MuJoCo: the Debian config needs libqhull-dev and OpenGL headers; find the header and the
# library directly so neither is required.
find_path(SYNTHRL_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(SYNTHRL_MUJOCO_LIBRARY mujoco)
if(SYNTHRL_MUJOCO_INCLUDE_DIR AND SYNTHRL_MUJOCO_LIBRARY)
  add_library(synthrl_mujoco INTERFACE)
  set_target_properties(synthrl_mujoco PROPERTIES EXPORT_NAME mujoco)
  add_library(synthrl::mujoco ALIAS synthrl_mujoco)
  target_link_libraries(synthrl_mujoco INTERFACE synthrl ${SYNTHRL_MUJOCO_LIBRARY})
  target_include_directories(synthrl_mujoco SYSTEM INTERFACE ${SYNTHRL_MUJOCO_INCLUDE_DIR})
  target_compile_definitions(synthrl_mujoco INTERFACE SYNTHRL_HAVE_MUJOCO=1)
  list(APPEND SYNTHRL_EXPORTED synthrl_mujoco)
  set(SYNTHRL_HAVE_MUJOCO ON)
else()
  set(SYNTHRL_HAVE_MUJOCO OFF)
endif()
# OpenMP (opt-in): link synthrl::openmp to let Eigen's matrix products use several threads
# (Eigen::setNbThreads). Not part of synthrl::synthrl.
find_package(OpenMP COMPONENTS CXX QUIET)
if(OpenMP_CXX_FOUND)
  add_library(synthrl_openmp INTERFACE)
  set_target_properties(synthrl_openmp PROPERTIES EXPORT_NAME openmp)
  add_library(synthrl::openmp ALIAS synthrl_openmp)
  target_link_libraries(synthrl_openmp INTERFACE synthrl OpenMP::OpenMP_CXX)
  list(APPEND SYNTHRL_EXPORTED synthrl_openmp)
  set(SYNTHRL_HAVE_OPENMP ON)
else()
  set(SYNTHRL_HAVE_OPENMP OFF)
endif()
# Native code (opt-in, GCC and Clang): -march=native gives Eigen's products AVX2/AVX-512 + FMA
# kernels (3-4x the SSE2 baseline; synthrl's own AVX-512 GEMM kernel runs on AVX-512 CPUs either
# way, chosen at run time: nn/detail/avx512.hpp); floating-point
# contraction stays off so scalar code (the bit-exact generators) rounds as in numpy. Binaries
# then run only on CPUs like the build machine's.
add_library(synthrl_native INTERFACE)
set_target_properties(synthrl_native PROPERTIES EXPORT_NAME native)
add_library(synthrl::native ALIAS synthrl_native)
target_link_libraries(synthrl_native INTERFACE synthrl)
target_compile_options(synthrl_native INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-march=native -ffp-contract=off>)
list(APPEND SYNTHRL_EXPORTED synthrl_native)

message(STATUS "synthrl: hdf5=${SYNTHRL_HAVE_HDF5} mujoco=${SYNTHRL_HAVE_MUJOCO} openmp=${SYNTHRL_HAVE_OPENMP}")

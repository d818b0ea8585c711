cmake_minimum_required(VERSION 3.20)
project(synthrl VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Synthetic pre-training for offline reinforcement learning")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(SYNTHRL_BUILD_TESTS "Build the unit tests" ${PROJECT_IS_TOP_LEVEL})
option(SYNTHRL_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
option(SYNTHRL_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(SYNTHRL_BUILD_APPS "Build the synthrl program" ${PROJECT_IS_TOP_LEVEL})
option(SYNTHRL_INSTALL "Generate install rules" ${PROJECT_IS_TOP_LEVEL})
option(SYNTHRL_WERROR "Treat warnings of project code as errors" OFF)
option(SYNTHRL_SANITIZE "Build project code with ASan + UBSan" OFF)
option(SYNTHRL_NATIVE "Compile synthrl's own programs (apps, tests, benchmarks, examples) for this CPU" ON)
option(SYNTHRL_BUILD_PYTHON "Build the Python module when Python headers and pybind11 are found"
       ${PROJECT_IS_TOP_LEVEL})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# ---- core: header-only, Eigen only -------------------------------------------------------
add_library(synthrl INTERFACE)
add_library(synthrl::synthrl ALIAS synthrl)
target_include_directories(synthrl INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(synthrl INTERFACE cxx_std_20)
target_link_libraries(synthrl INTERFACE Eigen3::Eigen Threads::Threads)
set(SYNTHRL_EXPORTED synthrl)

# ---- optional components ------------------------------------------------------------------
include(cmake/synthrl_components.cmake)

# ---- project-private warning/sanitizer flags (never propagated to consumers) --------------
add_library(synthrl_dev_flags INTERFACE)
# -Wno-restrict: GCC 12 false positive on std::string concatenation (GCC bug 105329).
target_compile_options(synthrl_dev_flags INTERFACE -Wall -Wextra -Wpedantic
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  $<$<BOOL:${SYNTHRL_WERROR}>:-Werror>)
# Native code for synthrl's own programs: synthrl::native (cmake/synthrl_components.cmake).
# GCC < 13 warns falsely inside its own AVX-512 headers (GCC bug 105593) and Eigen's packet code;
# the AVX-512 kernel is compiled in every build (nn/detail/avx512.hpp), native or not.
set(_old_gcc "$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>")
target_compile_options(synthrl_dev_flags INTERFACE
  $<${_old_gcc}:-Wno-uninitialized -Wno-maybe-uninitialized>)
if(SYNTHRL_NATIVE)
  target_link_libraries(synthrl_dev_flags INTERFACE synthrl_native)
endif()
if(SYNTHRL_SANITIZE)
  target_compile_options(synthrl_dev_flags INTERFACE -fsanitize=address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(synthrl_dev_flags INTERFACE -fsanitize=address,undefined)
endif()

# The Python module (python/, before tests/ so that tests/python sees its target).
if(SYNTHRL_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(SYNTHRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SYNTHRL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(SYNTHRL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(SYNTHRL_BUILD_APPS)
  add_subdirectory(apps)
endif()

# ---- install / export ------------------------------------------------------------------------
if(SYNTHRL_INSTALL)
  set(SYNTHRL_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/synthrl)
  install(TARGETS ${SYNTHRL_EXPORTED} EXPORT synthrlTargets)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT synthrlTargets NAMESPACE synthrl:: DESTINATION ${SYNTHRL_CMAKE_DIR})
  export(EXPORT synthrlTargets NAMESPACE synthrl::
         FILE ${PROJECT_BINARY_DIR}/synthrlTargets.cmake)
  configure_package_config_file(cmake/synthrlConfig.cmake.in
    ${PROJECT_BINARY_DIR}/synthrlConfig.cmake INSTALL_DESTINATION ${SYNTHRL_CMAKE_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/synthrlConfigVersion.cmake
    COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/synthrlConfig.cmake
                ${PROJECT_BINARY_DIR}/synthrlConfigVersion.cmake
          DESTINATION ${SYNTHRL_CMAKE_DIR})
endif()

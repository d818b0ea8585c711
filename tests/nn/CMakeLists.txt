synthrl_add_test(test_nn SOURCES test_layers.cpp test_mlp.cpp test_modules.cpp test_gpt.cpp test_golden.cpp test_instantiate.cpp
                 test_gemm.cpp LABELS nn)
# Own executable: it replaces the global operator new and compiles Eigen with
# EIGEN_RUNTIME_NO_MALLOC, which must not leak into other translation units.
synthrl_add_test(test_nn_alloc SOURCES test_no_alloc.cpp LABELS nn)
synthrl_add_test(test_nn_alloc_large SOURCES test_no_alloc_large.cpp LABELS nn slow)
if(TARGET synthrl::openmp)
  synthrl_add_test(test_nn_threads SOURCES test_threads.cpp LIBS synthrl::openmp LABELS nn)
endif()
# One program from a translation unit with the build's flags and one without AVX-512
# (nn/detail/avx512.hpp: no inline function or layout may depend on them).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  synthrl_add_test(test_nn_isa_mix SOURCES test_isa_mix.cpp isa_mix_generic.cpp LABELS nn)
  set_source_files_properties(isa_mix_generic.cpp PROPERTIES COMPILE_OPTIONS "-mno-avx512f")
endif()

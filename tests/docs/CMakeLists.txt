# The documents the code cites exist, with the cited section numbers (tools/check-doc-refs).
add_test(NAME docs.refs COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check-doc-refs ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.refs PROPERTIES LABELS "unit;docs")

# The folders of include/synthrl/ are layers (docs/style.md 1): no header includes a higher one
# (tools/check-layers, standard library only).
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME docs.layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check-layers)
  set_tests_properties(docs.layers PROPERTIES LABELS "unit;docs")
else()
  message(STATUS "synthrl: docs.layers skipped (no python3 to run tools/check-layers)")
endif()

# Every C++ file is formatted as .clang-format says (tools/check-format, clang-format-14).
add_test(NAME docs.format COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check-format ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.format PROPERTIES LABELS "unit;docs")

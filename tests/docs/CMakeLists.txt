# The documents the code cites exist, with the cited section numbers (tools/check-doc-refs).
add_test(NAME docs.refs COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check-doc-refs ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.refs PROPERTIES LABELS "unit;docs")

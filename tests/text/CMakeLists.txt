# GPT-2 byte-level BPE: UTF-8, Unicode classes, the pre-tokenisation pattern, the vocab.json
# reader, and ids token for token against tools/bpe_oracle.py.
synthrl_add_test(test_text SOURCES test_bpe.cpp LABELS text)

# The oracle regenerates vocab, merges and expected ids bit for bit (needs Debian's python3
# with the `regex` module).
if(EXISTS /usr/bin/python3)
  add_test(NAME text.oracle_reproducible
           COMMAND ${CMAKE_COMMAND} -E env bash -c
                   "rm -rf ${CMAKE_CURRENT_BINARY_DIR}/oracle && /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/bpe_oracle.py --sample ${SYNTHRL_TEST_DATA_DIR}/text/sample.txt --out ${CMAKE_CURRENT_BINARY_DIR}/oracle && diff -r ${CMAKE_CURRENT_BINARY_DIR}/oracle ${SYNTHRL_TEST_DATA_DIR}/text")
  set_tests_properties(text.oracle_reproducible PROPERTIES LABELS "python;text")
  add_test(NAME text.unicode_tables_reproducible
           COMMAND ${CMAKE_COMMAND} -E env bash -c
                   "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/gen_unicode_tables.py --out ${CMAKE_CURRENT_BINARY_DIR}/unicode_tables.hpp && diff ${CMAKE_CURRENT_BINARY_DIR}/unicode_tables.hpp ${PROJECT_SOURCE_DIR}/include/synthrl/text/detail/unicode_tables.hpp")
  set_tests_properties(text.unicode_tables_reproducible PROPERTIES LABELS "python;text")
endif()

# The bad-input corpus (README.md here): one ctest per case of cases.txt, label `corpus`.
add_executable(tx_corpus corpus_runner.cpp)
target_link_libraries(tx_corpus PRIVATE tx_warnings)
add_executable(tx_corpus_gen corpus_gen.cpp)
target_link_libraries(tx_corpus_gen PRIVATE HDF5::HDF5 tx_warnings)

set(TX_CORPUS_TABLE ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${TX_CORPUS_TABLE})
file(READ ${TX_CORPUS_TABLE} _table)
# Only the ids are needed: ';' (in setups) and '[' ']' (in patterns) would confuse CMake lists.
string(REGEX REPLACE "[][;]" "_" _table "${_table}")
string(REPLACE "\n" ";" _lines "${_table}")
foreach(_line IN LISTS _lines)
  if(NOT _line MATCHES "^([a-z0-9_]+) [|] ")
    continue()
  endif()
  set(_id ${CMAKE_MATCH_1})
  add_test(NAME corpus.${_id}
           COMMAND tx_corpus ${TX_CORPUS_TABLE} $<TARGET_FILE:triaxkit> $<TARGET_FILE:tx_corpus_gen>
                   ${CMAKE_BINARY_DIR}/corpus_work ${_id})
  # The runner kills a case after 30 s (a hang); ctest's limit only backs it up.
  set_tests_properties(corpus.${_id} PROPERTIES LABELS corpus TIMEOUT 90 SKIP_RETURN_CODE 77)
endforeach()

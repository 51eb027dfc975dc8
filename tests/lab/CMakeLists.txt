# tests for lab (owned by its area)
tx_add_test_exe(tx_lab_tests
  formulas_test.cpp
  eq7_fit_test.cpp
  lab_corrections_test.cpp
  lab_data_test.cpp
  compare_test.cpp
  lab_dem_test.cpp
  correction_table_test.cpp)
target_link_libraries(tx_lab_tests PRIVATE tx::lab GTest::gmock)
gtest_discover_tests(tx_lab_tests PROPERTIES LABELS unit)

# Not a test: prints the numbers of sample_data/lab/lab_results.md.
add_executable(tx_lab_findings lab_findings.cpp)
target_link_libraries(tx_lab_findings PRIVATE tx::lab tx_warnings)
target_compile_definitions(tx_lab_findings PRIVATE TX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# tests for bonded (owned by its area)
tx_add_test_exe(tx_bonded_tests
  bonded_lattice_test.cpp
  bond_model_test.cpp
  membrane_bonded_test.cpp)
target_link_libraries(tx_bonded_tests PRIVATE tx::sim GTest::gmock)
gtest_discover_tests(tx_bonded_tests PROPERTIES LABELS unit)

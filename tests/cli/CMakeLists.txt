# One executable, one file per command area (the shared helpers in cli_support.hpp).
tx_add_test_exe(tx_cli_tests cli_basic_test.cpp cli_lab_test.cpp cli_simulate_test.cpp cli_study_test.cpp
                cli_reanalysis_test.cpp analyze_test.cpp)
target_link_libraries(tx_cli_tests PRIVATE tx_cli tx::corrections tx::lab HDF5::HDF5 GTest::gmock)
target_compile_definitions(tx_cli_tests PRIVATE TX_CLI_BINARY="$<TARGET_FILE:triaxkit>")
add_dependencies(tx_cli_tests triaxkit)
gtest_discover_tests(tx_cli_tests PROPERTIES LABELS unit)

tx_add_test_exe(tx_core_tests run_io_test.cpp units_test.cpp table_test.cpp sample_run_test.cpp output_path_test.cpp)
target_link_libraries(tx_core_tests PRIVATE tx::core HDF5::HDF5 tx_sample_run)
gtest_discover_tests(tx_core_tests PROPERTIES LABELS unit)

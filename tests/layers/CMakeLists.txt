# the layer check: includes of every library and model folder checked against an allowed list
tx_add_test_exe(tx_layers_tests layers_test.cpp)
target_link_libraries(tx_layers_tests PRIVATE GTest::gmock)
gtest_discover_tests(tx_layers_tests PROPERTIES LABELS unit)

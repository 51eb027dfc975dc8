# Love-Weber decomposition benchmark (owned by the decomposition area): timed CLI run,
# prints ms per frame and frames/s over a 100-frame HDF5 run. Not a test.
add_executable(tx_bench_decomposition ${CMAKE_CURRENT_SOURCE_DIR}/decomposition_bench.cpp)
target_link_libraries(tx_bench_decomposition PRIVATE tx::corrections tx::core tx_warnings)

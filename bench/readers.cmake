# Reader throughput (timed CLI run, not a unit test): see bench/readers_throughput.cpp.
add_executable(tx_bench_readers ${CMAKE_CURRENT_SOURCE_DIR}/readers_throughput.cpp)
target_link_libraries(tx_bench_readers PRIVATE tx::readers tx::core tx_warnings)

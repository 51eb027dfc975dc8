# DEM driver benchmark (owned by the sim area): tx_sim_bench on the peer scene; see
# bench/sim_vs_peers.sh for the side-by-side run against LIGGGHTS / LAMMPS.
add_executable(tx_sim_bench ${CMAKE_CURRENT_SOURCE_DIR}/sim_bench.cpp)
target_link_libraries(tx_sim_bench PRIVATE tx::sim tx_warnings)
target_compile_definitions(tx_sim_bench PRIVATE TX_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

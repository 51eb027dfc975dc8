target_sources(tx_sim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/bonded/bonded_lattice.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bonded/bond_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bonded/membrane_bonded.cpp)

# tx::exporters: scenes and states of our runs written for other codes (issue 21: LAMMPS).
add_library(tx_exporters lammps_contact.cpp lammps_state.cpp lammps_deck.cpp lammps_export.cpp)
add_library(tx::exporters ALIAS tx_exporters)
target_include_directories(tx_exporters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_exporters PUBLIC tx::sim tx::core PRIVATE tx_warnings)

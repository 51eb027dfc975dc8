add_library(tx_core units.cpp run.cpp run_io.cpp table.cpp output_path.cpp)
add_library(tx::core ALIAS tx_core)
target_include_directories(tx_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_core PUBLIC Eigen3::Eigen PRIVATE HDF5::HDF5 tx_warnings)

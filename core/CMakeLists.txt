add_library(tx_core units.cpp run.cpp hdf5_io.cpp run_writer.cpp run_reader.cpp table.cpp output_path.cpp line_reader.cpp)
add_library(tx::core ALIAS tx_core)
target_include_directories(tx_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_core PUBLIC Eigen3::Eigen PRIVATE HDF5::HDF5 Boost::iostreams tx_warnings)

# tx::readers: LAMMPS / LIGGGHTS dumps, YADE exports, generic CSV, triaxkit HDF5 runs -> tx::FrameSource.
add_library(tx_readers
  csv_table.cpp
  unit_system.cpp
  dump_frame.cpp
  lammps_dump_reader.cpp
  lammps_export_reader.cpp
  yade_csv_reader.cpp
  generic_csv_reader.cpp
  mesh_file.cpp
  triaxkit_run_reader.cpp
  registry.cpp)
add_library(tx::readers ALIAS tx_readers)
target_include_directories(tx_readers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_readers PUBLIC tx::core PRIVATE tx_warnings Boost::iostreams tomlplusplus::tomlplusplus)

# libFuzzer targets (clang only): cmake -DTX_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...
if(TX_FUZZ)
  add_subdirectory(${PROJECT_SOURCE_DIR}/fuzz ${CMAKE_BINARY_DIR}/fuzz)
endif()

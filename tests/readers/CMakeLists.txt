# tests for readers (owned by its area)
tx_add_test_exe(tx_readers_tests
  line_reader_test.cpp
  lammps_dump_reader_test.cpp
  liggghts_dump_reader_test.cpp
  yade_csv_reader_test.cpp
  generic_csv_reader_test.cpp
  registry_test.cpp
  mesh_file_test.cpp)
target_link_libraries(tx_readers_tests PRIVATE tx::readers tx::core)
gtest_discover_tests(tx_readers_tests PROPERTIES LABELS unit)

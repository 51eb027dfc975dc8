# tests for decomposition (owned by its area): Love-Weber sums, geometry, Eqs. 4-6, YADE
# reference frames (sample_data/decomposition/yade), per-run analysis.
find_package(ZLIB REQUIRED)  # the YADE fixtures are .csv.gz (zlib comes with libhdf5-dev)
tx_add_test_exe(tx_decomposition_tests
  love_weber_test.cpp
  geometry_test.cpp
  decomp_frame_test.cpp
  yade_reference_test.cpp
  analysis_test.cpp)
target_link_libraries(tx_decomposition_tests PRIVATE tx::corrections tx::core ZLIB::ZLIB)
gtest_discover_tests(tx_decomposition_tests PROPERTIES LABELS unit)
